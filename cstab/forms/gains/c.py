"""The C header of a gains table (templates/gains.h.in): cstab_<name>_gains(q, K), K row-major
n × 2n, looked up with the grids' own axes and multilinear interpolation (templates/grid.c.in,
bracket.c.in, lookup_linear.c.in, multiply_add.c.in) under its own prefix cstab_<name>_gains, so
that it may be included in the same file as the robot's dynamics header."""

from __future__ import annotations

import numpy as np

from ...cgen.header import REALS, c_list, check_name, fast_literal
from ...errors import GainsError
from ...resources import render
from .table import GainTable, nodes


def generate(t: GainTable, name: str, real: str = "float", filename: str | None = None) -> str:
    """The whole header of `t` in `real` (float or double), prefixed cstab_<name>_gains."""
    if real not in ("float", "double"):
        raise GainsError(f"a gains header is float or double, not {real}")
    name = check_name(name)
    p, P = f"cstab_{name}_gains", f"CSTAB_{name.upper()}_GAINS"
    n, axes = t.dof, t.grid.axes
    entries = n * 2 * n
    kind, fmt, suffix = REALS[real]
    rows = np.asarray(t.data, dtype=float).reshape(t.grid.size, entries).astype(kind)
    table = "\n".join("    {" + ", ".join(fast_literal(x, fmt, suffix) for x in row.tolist()) + "}," for row in rows)
    if axes:
        grid = render("grid.c.in", p=p, P=P, axes=len(axes), names=", ".join(t.joints[a.joint].name for a in axes),
                      nodes=t.grid.size, coeffs=entries, axis_joint=c_list([a.joint for a in axes]),
                      axis_nodes=c_list([a.nodes for a in axes]), axis_stride=c_list(t.grid.strides.tolist()),
                      axis_periodic=c_list([int(a.periodic) for a in axes]),
                      axis_lower=c_list([a.lower for a in axes], real),
                      axis_scale=c_list([1.0 / a.step for a in axes], real)) + render("bracket.c.in", p=p)
        corners = f"(1u << {P}_AXES)"
        body = (render("lookup_linear.c.in", p=p, P=P, corners=corners)
                + render("multiply_add.c.in", p=p, P=P, corners=corners, lo=0, hi=f"{P}_COEFFS")
                + f"    for (j = 0; j < {P}_COEFFS; ++j)\n        K[j] = c[j];\n")
        count, width = f"{P}_NODES", f"{P}_COEFFS"
    else:  # no joint changes K: one node
        grid = ""
        body = f"    int j;\n    (void)q;\n    for (j = 0; j < {entries}; ++j)\n        K[j] = {p}_table[0][j];\n"
        count, width = "1", str(entries)
    return render("gains.h.in", file=filename or f"{name}_gains.h", robot=t.robot, version=t.cstab_version,
                  about=about(t), NAME=name.upper(), name=name, dof=n, cols=2 * n, real=kind_name(real), grid=grid,
                  nodes=count, entries=width, table=table, body=body)


def kind_name(real: str) -> str:
    return {"float": "float", "double": "double"}[real]


def about(t: GainTable) -> str:
    """The header's opening comment rows: the robot, weights, grid and what the build measured."""
    w, m = t.weights, t.measured
    grid = " x ".join(f"{t.joints[a.joint].name}:{a.nodes}" for a in t.grid.axes) or "none"
    rows = [f"robot:        {t.robot} ({t.source}), sha256 {t.sha256[:16]}",
            (f"weights:      Bryson: position error {w.position_error[0]:g}, velocity error "
             f"{w.velocity_error[0]:g}, torque {w.torque_share:g} of each effort limit"),
            f"grid:         {grid} = {nodes(t.grid.size)}"]
    for d in t.dropped:
        rows.append(f"not read:     {d.name} ({d.reason}), at {t.reference[d.joint]:g}")
    if m:
        rows.append(f"measured:     at {m['states']} held-out states (not certified): each row of K within "
                    f"{100 * max(m['row_error']):.3g}% of its largest entry")
        rows.append(f"              of the exact LQR gain; closed loop stable, slowest eigenvalue's real part "
                    f"{m['margin']:.3g} 1/s")
    return "\n".join(f" * {row}" for row in rows)

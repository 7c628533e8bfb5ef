"""C for grid tables: the table itself, its axes, and nearest, multilinear or Catmull-Rom look-up."""

from __future__ import annotations

import numpy as np

from ...cgen import sums
from ...cgen.header import REALS, c_list, fast_literal, provenance_rows, skeleton
from ...cgen.sums import bound_rows, reduction_rows, rounding_bound
from ...errors import InputError, UnsupportedReal
from ...reduce.economies import TABULATED
from ...resources import render
from .. import parts as registry
from ..native import NativeHeader
from ..reals import REALS as REAL_TYPES
from ..wrap import wrap_of
from .axes import INTERPOLATIONS
from .table import Table

HOW = {"linear": "multilinear interpolation between grid nodes",
       "cubic": "tensor-product Catmull-Rom (cubic) interpolation over 4 nodes per axis",
       "nearest": "nearest grid node, the memo's quantized look-up"}


def generate(t: Table, name: str, real: str, interp: str, filename: str | None, parts=None) -> str:
    """The header of a grid table, evaluated by `interp`, with a function for each of `parts`."""
    parts = registry.names() if parts is None else parts
    if not REAL_TYPES[real].supports(t.kind):
        raise UnsupportedReal(f" {real} is emitted for computed forms only (--method compute, or --max-error's "
                              "choice, which then compiles only those)", "real")
    if interp not in INTERPOLATIONS:
        raise InputError(f" {interp!r}: choose one of {', '.join(INTERPOLATIONS)}", "interp")
    p, P = f"cstab_{name}", f"CSTAB_{name.upper()}"
    kept, axes = t.counts["kept"], t.grid.axes
    evaluation = (" * tau_i = G_i(q) + sum_j I_ij(q) qdd_j + sum_{j<=k} C_ijk(q) qd_j qd_k, with the\n"
                  f" * coefficients looked up in the table ({HOW[interp]}).\n"
                  " * Out of range: a bounded joint outside the table's range is clamped to its\n"
                  f" * edge (cstab_{name}_in_range() says whether q is inside); periodic joints\n"
                  f" * wrap (certified to |q| <= {wrap_of(real).limit:g} rad); dropped joints are not read. A bounded q\n"
                  " * must be finite (|q| < 1e6 rad or m).\n")
    return skeleton(
        t, name, real, filename, title="configuration-space table", about=about(t, real, interp),
        interp=interp, evaluation=evaluation,
        grid=_grid(t, p, P, real, interp, kept) if kept and axes else "",
        constants=sums.constants(t, p, real), table=_table(t, p, P, real, kept) if kept else "",
        bodies={part: _body(t, part, p, P, real, interp) for part in registry.primitive() if part in parts},
        parts=parts,
        part_bounds=part_bounds(t, real, interp),
    )


def part_bounds(t: Table, real: str, interp: str) -> dict[str, np.ndarray] | None:
    """Part -> (n,) certified bound of the header's part: the table's, plus the header's rounding in `real`."""
    bounds = t.certified_parts(interp)
    return None if bounds is None else {part: b + rounding(t, real, interp, part) for part, b in bounds.items()
                                 if not registry.part(part).derived}


def _body(t: Table, part: str, p: str, P: str, real: str, interp: str) -> str:
    """A part's function body: look up the coefficients it needs (its columns only), then sum."""
    axes = len(t.grid.axes)
    if part == "torque":
        return _lookup(p, P, interp, t.counts["kept"], axes) + sums.products(t, p) + sums.torques(t, p)
    lo, hi = sums.columns(t, registry.part(part).kinds)
    return _lookup(p, P, interp, hi - lo, axes, lo, hi) + sums.part_body(t, part, p, real)


def about(t: Table, real: str, interp: str) -> list[str]:
    rows = provenance_rows(t)
    grid = " x ".join(f"{t.joints[a.joint].name}:{a.nodes}" for a in t.grid.axes) or "none"
    rows.append(f"grid:         {grid} = {t.grid.size} nodes")
    rows += reduction_rows(t)
    certified = t.certified.get(interp)
    if certified is not None:
        rows.append(f"error bound:  certified for {interp} interpolation over the ranges and state bounds, per joint")
        rows.append("              [N·m or N] (derived: interpolation, dropped joints, pruning, rounding):")
    else:
        rows.append("error bound:  reduction only, per joint [N·m or N]; interpolation adds to it (not bounded):")
    bound = (t.error_bound if certified is None else certified) + rounding(t, real, interp)
    return rows + bound_rows(t, bound, real, interp)


def rounding(t: Table, real: str, interp: str, part: str = "torque") -> np.ndarray:
    """The grid's `rounding_bound` of `part`: S = 2^r corners (4^r for cubic, with its Lebesgue
    constant); and where q is read: the node coordinate u = (q - lower) * scale, |u| <= nodes,
    rounds by at most unit (3 |u| + |lower| scale) (two operations and the rounded lower and
    scale), which moves the interpolant by its slope per node (certify.NODE_SLOPE: 2, or 6 for
    Catmull-Rom, per unit of the largest node value; nearest, which may then read the
    neighbouring node, is counted as linear) for each axis; a periodic axis's q is wrapped
    first (forms/wrap.py: |u| may then reach _reach, and u moves by the wrap's error per step)."""
    from .certify import NODE_SLOPE

    size = t.coefficient_magnitudes(interp)
    r = len(t.grid.axes)
    spread = np.full(len(t.ids), float((4 if interp == "cubic" else 2) ** r))
    tab = np.flatnonzero(t.status == TABULATED)
    unit = REAL_TYPES[real].unit
    wrap = wrap_of(real)
    # a periodic axis reads q wrapped (forms/wrap.py): |q| <= wrap.magnitude outside the range, off by
    # wrap.error [rad], which moves u by that error per step
    coordinate = sum(unit * (3 * _reach(a, wrap.magnitude) + abs(a.lower) / a.step) + unit
                     + (wrap.error / a.step if a.periodic else 0.0) for a in t.grid.axes)
    moved = np.zeros(len(t.ids))
    moved[tab] = size[tab] * NODE_SLOPE["cubic" if interp == "cubic" else "linear"] * coordinate
    return rounding_bound(size, spread, t, real, part, moved)


def _reach(axis, magnitude: float) -> float:
    """The largest |u| = |q - lower| / step of the node coordinate the header computes on `axis`:
    its nodes, and on a periodic axis a wrapped q up to `magnitude` [rad] from 0."""
    if not axis.periodic:
        return float(axis.nodes)
    return max(float(axis.nodes), (magnitude + abs(axis.lower)) / axis.step)


def _grid(t: Table, p: str, P: str, real: str, interp: str, kept: int) -> str:
    """The grid's axes and the helpers the chosen interpolation needs."""
    axes = t.grid.axes
    text = render(
        "grid.c.in", p=p, P=P, axes=len(axes), names=", ".join(t.joints[a.joint].name for a in axes),
        nodes=t.grid.size, coeffs=kept,
        axis_joint=c_list([a.joint for a in axes]), axis_nodes=c_list([a.nodes for a in axes]),
        axis_stride=c_list(t.grid.strides.tolist()), axis_periodic=c_list([int(a.periodic) for a in axes]),
        axis_lower=c_list([a.lower for a in axes], real), axis_scale=c_list([1.0 / a.step for a in axes], real),
    )
    helpers = {"linear": ["bracket.c.in"], "cubic": ["bracket.c.in", "cubic.c.in"]}.get(interp, [])
    return text + "".join(render(helper, p=p) for helper in helpers)  # one bracket, which cubic uses too


def _table(t: Table, p: str, P: str, real: str, kept: int) -> str:
    kind, fmt, suffix = REALS[real]
    idx = np.flatnonzero(t.status == TABULATED)
    names = " ".join(t.coefficients.name(*t.ids[i]) for i in idx)
    rows = t.data.reshape(t.grid.size, kept).astype(kind)
    lines = ["    {" + ", ".join(fast_literal(x, fmt, suffix) for x in row.tolist()) + "}," for row in rows]
    nodes = f"{P}_NODES" if t.grid.axes else "1"
    coeffs = f"{P}_COEFFS" if t.grid.axes else str(kept)
    return (
        f"\n/* The table, one row per grid node (C order, last axis fastest), all of a node's\n"
        f"   coefficients together: {names} */\n"
        f"static const {p}_real {p}_table[{nodes}][{coeffs}] = {{\n" + "\n".join(lines) + "\n};\n"
    )


def _lookup(p: str, P: str, interp: str, kept: int, axes: int, lo: int = 0, hi: int | None = None) -> str:
    """Body that points c at (nearest) or fills c with (linear, cubic) the coefficients at q:
    all of them, or the columns [lo, hi) that a part reads."""
    head = "" if kept and axes else "    (void)q;\n"
    if not kept:
        return head
    if not axes:
        return head + f"    const {p}_real *const c = {p}_table[0];\n"
    if interp == "nearest":
        return head + render("lookup_nearest.c.in", p=p, P=P)
    corners = f"(1u << (2 * {P}_AXES))" if interp == "cubic" else f"(1u << {P}_AXES)"
    bounds = {"lo": lo, "hi": f"{P}_COEFFS" if hi is None else hi}
    return (head + render(f"lookup_{interp}.c.in", p=p, P=P, corners=corners)
            + render("multiply_add.c.in", p=p, P=P, corners=corners, **bounds))


def operation_count(t, interp: str, real: str = "float", part: str = "torque") -> dict[str, int]:
    """Multiplications and additions per call of the emitted cstab_<name>_<part> (grid or lazy table)."""
    if part == "torque":
        ops, kept = sums.operation_count(t), t.counts["kept"]
    else:
        lo, hi = sums.columns(t, registry.part(part).kinds)
        ops, kept = sums.part_operations(t, part), hi - lo
    mul, add = ops["multiplications"], ops["additions"]
    r = len(t.grid.axes)
    if kept and r:
        mul += r  # node coordinate u = (q - lower) * scale, per axis
        add += r  # the subtraction q - lower
        if interp == "linear":
            add += r  # t = u - k
            corners = 2**r
            mul += corners * (r + kept)  # corner weight products, then w * row[k]
            add += corners * (r + kept)  # 1 - t (or index adds), then c[k] += ...
        elif interp == "cubic":
            mul += r * 10  # t^2, t^3 and four weights per axis
            add += r * 9
            corners = 4**r
            mul += corners * (r + kept)
            add += corners * (r + kept)
        else:
            add += r  # u + 0.5
    return {"multiplications": int(mul), "additions": int(add)}


def native_header(t: Table, mode: str) -> NativeHeader:
    """The header evaluating `mode` for forms/native.py: in double, every part, the derived ones
    included (and the primitive ones' loaded functions, for a table built with --payload),
    interpolated by the mode."""
    primitive = registry.primitive()
    loaded = tuple(registry.loaded_name(part) for part in registry.loadable()) if t.payload_basis is not None else ()
    derived = registry.derivable("double", primitive)
    return NativeHeader("double", mode, primitive + derived, primitive + derived + loaded)

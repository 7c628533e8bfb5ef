"""The grid table's part of `cstab inspect`: its grid, coefficients, storage and certified errors."""

from __future__ import annotations

from ...files.summary import coefficient_lines, coefficient_summary, storage_line, unit
from .table import Table
from ...units import upward


def summary(t: Table) -> dict:
    grid = [{"joint": t.joints[a.joint].name, "lower": a.lower, "upper": a.upper, "nodes": a.nodes,
             "periodic": a.periodic} for a in t.grid.axes]
    out = coefficient_summary(t, max([a.sections for a in t.grid.axes] or [1]), grid, t.data.dtype.itemsize)
    if not t.certified:
        return out
    return out | {"certified_error": {m: [float(b) for b in v] for m, v in sorted(t.certified.items())},
                  "measured_error": {m: [float(b) for b in v] for m, v in sorted(t.measured.items())}}


def text(table: Table, s: dict) -> list[str]:
    grid = " x ".join(f"{g['joint']}:{g['nodes']}{'~' if g['periodic'] else ''}" for g in s["grid"])
    lines = [f"grid     {grid or '(no joint: every coefficient is constant)'} = {table.grid.size:,} nodes"
             + ("  (~ periodic)" if any(g["periodic"] for g in s["grid"]) else "")]
    lines += coefficient_lines(s)
    axes = {a.joint: a for a in table.grid.axes}
    nodes = 1
    for i, j in enumerate(table.joints):  # a dropped joint counted at the grid's resolution
        nodes *= axes[i].nodes if i in axes else s["memo"]["sections"] + (0 if j.periodic else 1)
    before = nodes * len(table.ids) * table.data.dtype.itemsize
    lines.append(f"before   all {table.dof} joints x {len(table.ids)} coefficients (I and C symmetric halves "
                 f"already): {before:,} bytes; after the reduction {s['bytes']:,} "
                 f"({before / max(s['bytes'], 1):,.1f}x smaller)")
    lines.append(storage_line(s))
    width = max(len(j.name) for j in table.joints)
    if "certified_error" in s:
        cert, meas = s["certified_error"], s["measured_error"]
        modes = [m for m in ("nearest", "linear", "cubic") if m in cert and m in meas]
        lines.append(f"error    per joint: certified bound, {' | '.join(modes)} (derived: interpolation, dropped")
        lines.append("         joints, pruning, rounding), then measured max at 500 seeded states in the same order:")
        for i, j in enumerate(table.joints):
            lines.append(f"  {j.name:<{width}}  " + " | ".join(upward(cert[m][i]) for m in modes) + "   "
                         + " | ".join(f"{meas[m][i]:.3g}" for m in modes) + f" {unit(j.type)}")
        alone = ", ".join(upward(b) for b in s["error_bound"])
        lines.append(f"         (the reduction alone costs at most {alone})")
        return lines
    lines.append("error    worst-case torque error of the reduction over the state bounds (interpolation not bounded:")
    lines.append("         no exact expansion of this robot's coefficients):")
    for j, bound, tol in zip(table.joints, s["error_bound"], s["tolerance"]):
        lines.append(f"  {j.name:<{width}}  {upward(bound)} {unit(j.type)} (tolerance {tol:.3g})")
    return lines

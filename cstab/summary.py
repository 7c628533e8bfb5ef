"""Describe a Table for people (text) and programs (JSON, layout in schemas/inspect.schema.json)."""

from __future__ import annotations

import numpy as np

from .coefficients import memo_entries_per_node
from .table import Table


def summary(table: Table) -> dict:
    """The `cstab inspect --format json` object for `table`."""
    n = table.dof
    sections = max([a.sections for a in table.grid.axes] or [1])
    memo_entries = memo_entries_per_node(n) * sections**n
    return {
        "robot": table.robot,
        "source": table.source,
        "source_sha256": table.sha256,
        "parameters": table.parameters,
        "locked": table.locked,
        "dof": n,
        "joints": [
            {"name": j.name, "type": j.type, "lower": j.lower, "upper": j.upper,
             "velocity": j.velocity, "acceleration": j.acceleration, "effort": j.effort}
            for j in table.joints
        ],
        "grid": [
            {"joint": table.joints[a.joint].name, "lower": a.lower, "upper": a.upper,
             "nodes": a.nodes, "periodic": a.periodic}
            for a in table.grid.axes
        ],
        "dropped_joints": [
            {"joint": d.name, "reason": d.reason, "bound": float(np.max(d.bound, initial=0.0)),
             "bound_per_joint": [float(b) for b in d.bound]}
            for d in table.dropped
        ],
        "coefficients": table.counts | {"total": len(table.ids)},
        "error_bound": [float(b) for b in table.error_bound],
        "tolerance": [float(t) for t in table.tolerance],
        "dtype": table.data.dtype.name,
        "bytes": table.bytes,
        "memo": {"sections": sections, "entries": memo_entries,
                 "bytes": memo_entries * table.data.dtype.itemsize},
        "cstab_version": table.cstab_version,
    }


def unit(kind: str) -> str:
    return "N" if kind == "prismatic" else "N·m"


def summary_text(table: Table) -> str:
    """An aligned, human-readable description of `table`."""
    s = summary(table)
    lines = [f"robot    {s['robot']} ({s['source']}, sha256 {s['source_sha256'][:12]}…), {s['dof']} joints"]
    if s["parameters"]:
        lines.append("params   " + ", ".join(f"{k}={v:g}" for k, v in s["parameters"].items()))
    if s["locked"]:
        lines.append("locked   " + ", ".join(f"{k}={v:g}" for k, v in s["locked"].items()))
    lines.append("dropped  " + ("none" if not s["dropped_joints"] else ""))
    for d in table.dropped:
        lines.append(
            f"  {d.name:<22} {d.reason} (measured bound {np.max(d.bound, initial=0.0):.3g})"
        )
    grid = " x ".join(f"{g['joint']}:{g['nodes']}{'~' if g['periodic'] else ''}" for g in s["grid"])
    lines.append(f"grid     {grid or '(no joint: every coefficient is constant)'} = {table.grid.size:,} nodes"
                 + ("  (~ periodic)" if any(g["periodic"] for g in s["grid"]) else ""))
    c = s["coefficients"]
    lines.append(
        f"coeffs   {c['total']} in all: {c['kept']} tabulated, {c['constant']} constant, "
        f"{c['pruned']} pruned (zero or negligible)"
    )
    memo = s["memo"]
    ratio = memo["bytes"] / max(s["bytes"], 1)
    lines.append(
        f"storage  {s['bytes']:,} bytes ({s['dtype']}); memo's [n(n+1)(n+2)/2] m^n = "
        f"{memo_entries_per_node(s['dof'])} x {memo['sections']}^{s['dof']} = {memo['entries']:,} entries "
        f"= {memo['bytes']:,} bytes ({ratio:,.1f}x more)"
    )
    lines.append("error    worst-case torque error of the reduction over the state bounds:")
    width = max(len(j.name) for j in table.joints)
    for j, bound, tol in zip(table.joints, s["error_bound"], s["tolerance"]):
        lines.append(f"  {j.name:<{width}}  {bound:.3g} {unit(j.type)} (tolerance {tol:.3g})")
    return "\n".join(lines)

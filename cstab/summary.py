"""Describe a Table for people (text) and programs (JSON, layout in schemas/inspect.schema.json)."""

from __future__ import annotations

import textwrap

import numpy as np

from .coefficients import memo_entries_per_node
from .reduce import DERIVED, is_exact
from .table import Table


def _is_plan(table) -> bool:
    return getattr(table, "kind", "grid") == "plan"


def summary(table: Table) -> dict:
    """The `cstab inspect --format json` object for a table, plan or computed form."""
    if getattr(table, "kind", "grid") == "compute":
        return _compute_summary(table)
    n = table.dof
    if _is_plan(table):
        sections = int(table.uniform.get("sections", 1))
    else:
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
            {"name": j.name, "type": j.type, "lower": j.lower, "upper": j.upper, "periodic": j.periodic,
             "velocity": j.velocity, "acceleration": j.acceleration, "effort": j.effort}
            for j in table.joints
        ],
        "kind": getattr(table, "kind", "grid"),
        "grid": [] if _is_plan(table) else [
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
        "dtype": _storage(table),
        "bytes": table.bytes,
        "memo": {"sections": sections, "entries": memo_entries,
                 "bytes": memo_entries * (4 if _is_plan(table) else table.data.dtype.itemsize)},
        "cstab_version": table.cstab_version,
    } | ({"plan": _plan_summary(table)} if _is_plan(table) else {}) | _certified(table)


def _certified(table) -> dict:
    """{"certified_error": {mode: per-joint bound}} where the form has a derived bound."""
    if _is_plan(table):
        exact = all(is_exact(d) for d in table.dropped)
        return {"certified_error": {"exact": [float(b) for b in table.error_bound]}} if exact else {}
    if not table.certified:
        return {}
    return {"certified_error": {m: [float(b) for b in v] for m, v in sorted(table.certified.items())},
            "measured_error": {m: [float(b) for b in v] for m, v in sorted(table.measured.items())}}


def _provenance(form) -> dict:
    """What every form records of the robot it was made from."""
    return {
        "robot": form.robot, "source": form.source, "source_sha256": form.sha256,
        "parameters": form.parameters, "locked": form.locked, "dof": form.dof,
        "joints": [{"name": j.name, "type": j.type, "lower": j.lower, "upper": j.upper, "periodic": j.periodic,
                    "velocity": j.velocity, "acceleration": j.acceleration, "effort": j.effort} for j in form.joints],
    }


def _compute_summary(form) -> dict:
    from .cgen import operation_count

    return _provenance(form) | {
        "kind": "compute",
        "dropped_joints": [{"joint": d.name, "reason": d.reason, "bound": 0.0, "bound_per_joint": [0.0] * form.dof}
                           for d in form.dropped],
        "error_bound": [float(b) for b in form.error_bound],
        "certified_error": {"exact": [float(b) for b in form.certified_error("double")]},
        "tolerance": [float(t) for t in form.tolerance],
        "dtype": "float64",
        "bytes": form.bytes,
        "memo": {"sections": 0, "entries": 0, "bytes": 0},
        "cstab_version": form.cstab_version,
        "compute": {
            "frames": form.frames,
            "operations": form.counts,
            "operations_with_sincos": {real: operation_count(form, "exact", real) for real in ("float", "double")},
            "instructions": form.program.size,
            "constants": int(form.program.constants.size),
            "parameters_pruned": int(form.pruned.sum()),
            "pruning_bound": [float(x) for x in form.pruning_cost],
            "rounding_bound": {real: [float(x) for x in v] for real, v in sorted(form.rounding.items())},
            "max_error": [float(x) for x in form.tolerance],
            "measured": form.measured,
        },
    }


def _compute_text(form, s: dict) -> list[str]:
    c = s["compute"]
    ops = c["operations"]
    sin = c["operations_with_sincos"]["double"]
    lines = [f"compute  recursive Newton-Euler for this robot, straight-line, in {c['frames']} frames: "
             f"{ops['multiplications']:,} multiplications + {ops['additions']:,} additions "
             f"({sin['multiplications'] + sin['additions']:,} operations with the header's sin and cos, in double)",
             f"         inertial parameters regrouped exactly; {c['parameters_pruned']} pruned within the target"]
    lines.append("error    per joint: certified bound (pruning + rounding in double; float) | measured max on seeded "
                 "and held-out states | target:")
    width = max(len(j.name) for j in form.joints)
    m = c["measured"]
    for i, j in enumerate(form.joints):
        lines.append(f"  {j.name:<{width}}  {s['certified_error']['exact'][i]:.3g} ({form.certified_error('float')[i]:.3g}"
                     f" in float) | {m['samples'][i]:.3g}, {m['held_out'][i]:.3g} | {s['tolerance'][i]:.3g} {unit(j.type)}")
    return lines


def _storage(table) -> str:
    if not _is_plan(table):
        return table.data.dtype.name
    kinds = sorted({s for s in table.storage if s})
    return kinds[0] if len(kinds) == 1 else ("mixed" if kinds else "float32")


def _plan_summary(plan) -> dict:
    """What only plans have: terms, products, storage mix, measured errors, the memo's equivalent."""
    joints_per = [int(plan.alpha[plan.term_alpha[plan.term_coefficient == c]].any(axis=0).sum())
                  for c in sorted(set(plan.term_coefficient.tolist()))]
    return {
        "terms": plan.terms,
        "products": int(len(plan.alpha)),
        "storage": {k: plan.storage.count(k) for k in sorted({s for s in plan.storage if s})},
        "joints_per_coefficient": {str(k): joints_per.count(k) for k in sorted(set(joints_per))},
        "max_error": [float(x) for x in plan.tolerance],
        "measured": plan.measured,
        "uniform_equivalent": plan.uniform,
    }


def _drop_note(table, d, compute: bool) -> str:
    """How a dropped joint's bound was found: exact (structure), derived, or sampled."""
    if compute or not is_exact(d):
        return (f"(held at {table.reference[d.joint]:g}, exact)" if compute
                else f"(largest change seen at samples {np.max(d.bound, initial=0.0):.3g})")
    if d.reason.startswith(DERIVED):
        return ""
    return f"(held at {table.reference[d.joint]:g}, exact)"


def unit(kind: str) -> str:
    return "N" if kind == "prismatic" else "N·m"


def summary_text(table: Table) -> str:
    """An aligned, human-readable description of `table`."""
    s = summary(table)
    compute = s["kind"] == "compute"
    lines = [f"robot    {s['robot']} ({s['source']}, sha256 {s['source_sha256'][:12]}…), {s['dof']} joints"]
    if s["parameters"]:
        lines.append("params   " + ", ".join(f"{k}={v:g}" for k, v in s["parameters"].items()))
    if s["locked"]:
        lines.append("locked   " + ", ".join(f"{k}={v:g}" for k, v in s["locked"].items()))
    lines.append(textwrap.fill("joints   " + ", ".join(
        f"{j.name} {'periodic' if j.periodic else f'[{j.lower:.4g}, {j.upper:.4g}]'}" for j in table.joints),
        100, subsequent_indent=" " * 9))
    lines.append("dropped  " + ("none" if not s["dropped_joints"] else ""))
    for d in table.dropped:
        lines.append(f"  {d.name:<22} {d.reason} " + _drop_note(table, d, compute))
    if compute:
        return "\n".join(lines + _compute_text(table, s))
    if _is_plan(table):
        pl = s["plan"]
        per = ", ".join(f"{v} on {k}" for k, v in pl["joints_per_coefficient"].items())
        lines.append(f"plan     exact trigonometric expansion: {pl['terms']:,} terms over {pl['products']} basis "
                     f"products; coefficients depending on k joints: {per}")
        lines.append("         values as " + ", ".join(f"{k} ({v} coefficients)" for k, v in pl["storage"].items()))
    else:
        grid = " x ".join(f"{g['joint']}:{g['nodes']}{'~' if g['periodic'] else ''}" for g in s["grid"])
        lines.append(f"grid     {grid or '(no joint: every coefficient is constant)'} = {table.grid.size:,} nodes"
                     + ("  (~ periodic)" if any(g["periodic"] for g in s["grid"]) else ""))
    c = s["coefficients"]
    lines.append(
        f"coeffs   {c['total']} in all: {c['kept']} tabulated, {c['constant']} constant, "
        f"{c['pruned']} pruned (zero or negligible)"
    )
    memo = s["memo"]
    if not _is_plan(table):
        axes = {a.joint: a for a in table.grid.axes}
        nodes = 1
        for i, j in enumerate(table.joints):  # a dropped joint counted at the grid's resolution
            nodes *= axes[i].nodes if i in axes else memo["sections"] + (0 if j.periodic else 1)
        before = nodes * len(table.ids) * table.data.dtype.itemsize
        lines.append(f"before   all {table.dof} joints x {len(table.ids)} coefficients (I and C symmetric halves "
                     f"already): {before:,} bytes; after the reduction {s['bytes']:,} "
                     f"({before / max(s['bytes'], 1):,.1f}x smaller)")
    share = 100.0 * s["bytes"] / max(memo["bytes"], 1)
    lines.append(
        f"storage  {s['bytes']:,} bytes ({s['dtype']}): {share:.3g}% of the memo's [n(n+1)(n+2)/2] m^n = "
        f"{memo_entries_per_node(s['dof'])} x {memo['sections']}^{s['dof']} = {memo['entries']:,} entries "
        f"= {memo['bytes']:,} bytes" + (" (bounded joints take m+1 nodes, the memo counts m)" if share > 100 else "")
    )
    width = max(len(j.name) for j in table.joints)
    if _is_plan(table):
        m = s["plan"]["measured"]
        lines.append("error    per joint: guaranteed bound | measured max on seeded and held-out states | target:")
        for i, (j, bound, tol) in enumerate(zip(table.joints, s["error_bound"], s["tolerance"])):
            lines.append(f"  {j.name:<{width}}  {bound:.3g} | {m['samples'][i]:.3g}, {m['held_out'][i]:.3g} | "
                         f"{tol:.3g} {unit(j.type)}")
        u = s["plan"]["uniform_equivalent"]
        lines.append(f"memo     a uniform grid reaching the same error (multilinear, O(h^2) law) needs m = "
                     f"{u['sections']}: {u['bytes_float32']:,} bytes as float, {u['ratio_to_plan']:,.3g}x this plan")
        return "\n".join(lines)
    if "certified_error" in s:
        cert, meas = s["certified_error"], s["measured_error"]
        modes = [m for m in ("nearest", "linear", "cubic") if m in cert and m in meas]
        lines.append(f"error    per joint: certified bound, {' | '.join(modes)} (derived: interpolation, dropped")
        lines.append("         joints, pruning, rounding), then measured max at 500 seeded states in the same order:")
        for i, j in enumerate(table.joints):
            lines.append(f"  {j.name:<{width}}  " + " | ".join(f"{cert[m][i]:.3g}" for m in modes) + "   "
                         + " | ".join(f"{meas[m][i]:.3g}" for m in modes) + f" {unit(j.type)}")
        lines.append("         (the reduction alone costs at most " + ", ".join(f"{b:.3g}" for b in s["error_bound"]) + ")")
        return "\n".join(lines)
    lines.append("error    worst-case torque error of the reduction over the state bounds (interpolation not bounded:")
    lines.append("         no exact expansion of this robot's coefficients):")
    for j, bound, tol in zip(table.joints, s["error_bound"], s["tolerance"]):
        lines.append(f"  {j.name:<{width}}  {bound:.3g} {unit(j.type)} (tolerance {tol:.3g})")
    return "\n".join(lines)

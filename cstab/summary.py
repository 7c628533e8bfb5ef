"""Describe any form for people (text) and programs (JSON, layout in schemas/inspect.schema.json)."""

from __future__ import annotations

import textwrap
from functools import singledispatch

import numpy as np

from .build import DEFAULT_RESOLUTION
from .cgen import operation_count
from .coefficients import memo_entries_per_node
from .computation import Computation
from .form import Form
from .plan import Plan
from .reduce import DERIVED, is_exact
from .table import Table


def summary(form: Form) -> dict:
    """The `cstab inspect --format json` object for any form."""
    return _summary(form)


def _provenance(form: Form) -> dict:
    """What every form records of the robot it was made from (and, for a fitted robot, how)."""
    out = {
        "robot": form.robot, "source": form.source, "source_sha256": form.sha256,
        "parameters": form.parameters, "locked": form.locked, "dof": form.dof,
        "joints": [{"name": j.name, "type": j.type, "lower": j.lower, "upper": j.upper, "periodic": j.periodic,
                    "velocity": j.velocity, "acceleration": j.acceleration, "effort": j.effort} for j in form.joints],
    }
    friction, fit = form.provenance.friction, form.provenance.identified
    if friction is not None:
        out["friction"] = {k: [float(x) for x in getattr(friction, k)] for k in ("viscous", "coulomb", "offset",
                                                                              "smoothing")}
    if fit is not None:
        out["fit"] = {k: v for k, v in fit.summary().items() if k != "friction"}
    return out


def _fit_lines(form: Form, s: dict) -> list[str]:
    """A fitted robot: the data, the excitation, the residuals against the prior's and plain least
    squares', and the friction, per joint."""
    if "fit" not in s:
        return []
    f = s["fit"]
    rms = f["rms"]
    lines = [f"fit      {f['log']}: {f['rows']['train']:,} rows fitted, the last {f['rows']['held_out']:,} "
             f"({100 * f['holdout']:g}%) held out; prior {f['prior'].get('robot')}",
             textwrap.fill(f"         {f['filtering']}", 100, subsequent_indent=" " * 9),
             f"         {f['base_parameters']} identifiable parameters, condition number {f['condition']:.3g}; "
             f"weakly excited (kept near the prior): {', '.join(f['unexcited']) or 'none'}",
             "         residual RMS per joint: fitted, training | held out; the prior's (no friction) | plain least",
             "         squares', held out:"]
    width = max(len(j.name) for j in form.joints)
    for i, j in enumerate(form.joints):
        lines.append(f"  {j.name:<{width}}  {rms['train'][i]:.3g} | {rms['held_out'][i]:.3g}; "
                     f"{rms['prior_held_out'][i]:.3g} | {rms['least_squares_held_out'][i]:.3g} {unit(j.type)}")
    fr = s["friction"]
    lines.append("friction viscous, Coulomb (times qd/(|qd| + eps)) and offset, per joint, in every torque:")
    for i, j in enumerate(form.joints):
        speed = "m/s" if j.type == "prismatic" else "rad/s"
        lines.append(f"  {j.name:<{width}}  {fr['viscous'][i]:.3g} {unit(j.type)}·s/{speed[:-2]}, "
                     f"{fr['coulomb'][i]:.3g} {unit(j.type)} (eps {fr['smoothing'][i]:g} {speed}), {fr['offset'][i]:.3g} {unit(j.type)}")
    return lines


def _coefficient_summary(t: Form, sections: int, grid: list, itemsize: int) -> dict:
    """What grids and plans share: coefficients, dropped joints, bounds, storage against the memo's."""
    memo_entries = memo_entries_per_node(t.dof) * sections**t.dof
    return _provenance(t) | {
        "kind": t.kind,
        "grid": grid,
        "dropped_joints": [
            {"joint": d.name, "reason": d.reason, "bound": float(np.max(d.bound, initial=0.0)),
             "bound_per_joint": [float(b) for b in d.bound]}
            for d in t.dropped
        ],
        "coefficients": t.counts | {"total": len(t.ids)},
        "error_bound": [float(b) for b in t.error_bound],
        "tolerance": [float(x) for x in t.tolerance],
        "dtype": t.storage_type,
        "bytes": t.bytes,
        "memo": {"sections": sections, "entries": memo_entries, "bytes": memo_entries * itemsize},
        "cstab_version": t.cstab_version,
    }


@singledispatch
def _summary(form) -> dict:
    raise TypeError(f"cstab cannot describe a {type(form).__name__}")


@_summary.register
def _table_summary(t: Table) -> dict:
    grid = [{"joint": t.joints[a.joint].name, "lower": a.lower, "upper": a.upper, "nodes": a.nodes,
             "periodic": a.periodic} for a in t.grid.axes]
    out = _coefficient_summary(t, max([a.sections for a in t.grid.axes] or [1]), grid, t.data.dtype.itemsize)
    if not t.certified:
        return out
    return out | {"certified_error": {m: [float(b) for b in v] for m, v in sorted(t.certified.items())},
                  "measured_error": {m: [float(b) for b in v] for m, v in sorted(t.measured.items())}}


@_summary.register
def _plan_summary(plan: Plan) -> dict:
    """What only plans have: terms, products, storage mix, measured errors, the memo's equivalent."""
    out = _coefficient_summary(plan, DEFAULT_RESOLUTION, [], 4)  # storage beside the memo's table at its m = 16
    joints_per = [int(plan.alpha[plan.term_alpha[plan.term_coefficient == c]].any(axis=0).sum())
                  for c in sorted(set(plan.term_coefficient.tolist()))]
    out["plan"] = {
        "terms": plan.terms,
        "products": int(len(plan.alpha)),
        "storage": {k: plan.storage.count(k) for k in sorted({s for s in plan.storage if s})},
        "joints_per_coefficient": {str(k): joints_per.count(k) for k in sorted(set(joints_per))},
        "max_error": [float(x) for x in plan.tolerance],
        "measured": plan.measured,
    }
    bound = plan.certified_error()
    return out | ({"certified_error": {"exact": [float(b) for b in bound]}} if bound is not None else {})


@_summary.register
def _compute_summary(form: Computation) -> dict:
    return _provenance(form) | {
        "kind": "compute",
        "dropped_joints": [{"joint": d.name, "reason": d.reason, "bound": 0.0, "bound_per_joint": [0.0] * form.dof}
                           for d in form.dropped],
        "error_bound": [float(b) for b in form.error_bound],
        "certified_error": {"exact": [float(b) for b in form.certified_error("double")]},
        "tolerance": [float(t) for t in form.tolerance],
        "dtype": form.storage_type,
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


def _compute_text(form: Computation, s: dict) -> list[str]:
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


def _drop_note(form: Form, d) -> str:
    """How a dropped joint's bound was found: exact (structure), derived, or sampled."""
    if not is_exact(d):
        return f"(largest change seen at samples {np.max(d.bound, initial=0.0):.3g})"
    if d.reason.startswith(DERIVED):
        return ""
    return f"(held at {form.reference[d.joint]:g}, exact)"


def unit(kind: str) -> str:
    return "N" if kind == "prismatic" else "N·m"


def summary_text(form: Form) -> str:
    """An aligned, human-readable description of `form`."""
    s = summary(form)
    lines = [f"robot    {s['robot']} ({s['source']}, sha256 {s['source_sha256'][:12]}…), {s['dof']} joints"]
    if s["parameters"]:
        lines.append("params   " + ", ".join(f"{k}={v:g}" for k, v in s["parameters"].items()))
    if s["locked"]:
        lines.append("locked   " + ", ".join(f"{k}={v:g}" for k, v in s["locked"].items()))
    lines.append(textwrap.fill("joints   " + ", ".join(
        f"{j.name} {'periodic' if j.periodic else f'[{j.lower:.4g}, {j.upper:.4g}]'}" for j in form.joints),
        100, subsequent_indent=" " * 9))
    lines.append("dropped  " + ("none" if not s["dropped_joints"] else ""))
    for d in form.dropped:
        lines.append(f"  {d.name:<22} {d.reason} " + _drop_note(form, d))
    return "\n".join(lines + _fit_lines(form, s) + _text(form, s))


def _coefficient_lines(s: dict) -> list[str]:
    c = s["coefficients"]
    return [f"coeffs   {c['total']} in all: {c['kept']} tabulated, {c['constant']} constant, "
            f"{c['pruned']} pruned (zero or negligible)"]


def _storage_line(s: dict) -> str:
    memo = s["memo"]
    share = 100.0 * s["bytes"] / max(memo["bytes"], 1)
    return (f"storage  {s['bytes']:,} bytes ({s['dtype']}): {share:.3g}% of the memo's [n(n+1)(n+2)/2] m^n = "
            f"{memo_entries_per_node(s['dof'])} x {memo['sections']}^{s['dof']} = {memo['entries']:,} entries "
            f"= {memo['bytes']:,} bytes" + (" (bounded joints take m+1 nodes, the memo counts m)" if share > 100 else ""))


@singledispatch
def _text(form, s: dict) -> list[str]:
    raise TypeError(f"cstab cannot describe a {type(form).__name__}")


_text.register(Computation, _compute_text)


@_text.register
def _plan_text(plan: Plan, s: dict) -> list[str]:
    pl = s["plan"]
    per = ", ".join(f"{v} on {k}" for k, v in pl["joints_per_coefficient"].items())
    lines = [f"plan     exact trigonometric expansion: {pl['terms']:,} terms over {pl['products']} basis "
             f"products; coefficients depending on k joints: {per}",
             "         values as " + ", ".join(f"{k} ({v} coefficients)" for k, v in pl["storage"].items())]
    lines += _coefficient_lines(s) + [_storage_line(s)]
    width = max(len(j.name) for j in plan.joints)
    m = pl["measured"]
    lines.append("error    per joint: guaranteed bound | measured max on seeded and held-out states | target:")
    for i, (j, bound, tol) in enumerate(zip(plan.joints, s["error_bound"], s["tolerance"])):
        lines.append(f"  {j.name:<{width}}  {bound:.3g} | {m['samples'][i]:.3g}, {m['held_out'][i]:.3g} | "
                     f"{tol:.3g} {unit(j.type)}")
    return lines


@_text.register
def _table_text(table: Table, s: dict) -> list[str]:
    grid = " x ".join(f"{g['joint']}:{g['nodes']}{'~' if g['periodic'] else ''}" for g in s["grid"])
    lines = [f"grid     {grid or '(no joint: every coefficient is constant)'} = {table.grid.size:,} nodes"
             + ("  (~ periodic)" if any(g["periodic"] for g in s["grid"]) else "")]
    lines += _coefficient_lines(s)
    axes = {a.joint: a for a in table.grid.axes}
    nodes = 1
    for i, j in enumerate(table.joints):  # a dropped joint counted at the grid's resolution
        nodes *= axes[i].nodes if i in axes else s["memo"]["sections"] + (0 if j.periodic else 1)
    before = nodes * len(table.ids) * table.data.dtype.itemsize
    lines.append(f"before   all {table.dof} joints x {len(table.ids)} coefficients (I and C symmetric halves "
                 f"already): {before:,} bytes; after the reduction {s['bytes']:,} "
                 f"({before / max(s['bytes'], 1):,.1f}x smaller)")
    lines.append(_storage_line(s))
    width = max(len(j.name) for j in table.joints)
    if "certified_error" in s:
        cert, meas = s["certified_error"], s["measured_error"]
        modes = [m for m in ("nearest", "linear", "cubic") if m in cert and m in meas]
        lines.append(f"error    per joint: certified bound, {' | '.join(modes)} (derived: interpolation, dropped")
        lines.append("         joints, pruning, rounding), then measured max at 500 seeded states in the same order:")
        for i, j in enumerate(table.joints):
            lines.append(f"  {j.name:<{width}}  " + " | ".join(f"{cert[m][i]:.3g}" for m in modes) + "   "
                         + " | ".join(f"{meas[m][i]:.3g}" for m in modes) + f" {unit(j.type)}")
        lines.append("         (the reduction alone costs at most " + ", ".join(f"{b:.3g}" for b in s["error_bound"]) + ")")
        return lines
    lines.append("error    worst-case torque error of the reduction over the state bounds (interpolation not bounded:")
    lines.append("         no exact expansion of this robot's coefficients):")
    for j, bound, tol in zip(table.joints, s["error_bound"], s["tolerance"]):
        lines.append(f"  {j.name:<{width}}  {bound:.3g} {unit(j.type)} (tolerance {tol:.3g})")
    return lines

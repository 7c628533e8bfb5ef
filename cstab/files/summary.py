"""Describe any form for people (text) and programs (JSON, layout in schemas/inspect.schema.json).

What every form shares is written here (provenance, dropped joints, fit record, coefficients and
storage for grids and plans); each form family registers its own part (cstab/forms/<family>/summary.py).
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from functools import singledispatch

import numpy as np

from ..forms import load_families
from ..forms import parts as registry
from ..forms.base import Form
from ..model.coefficients import memo_entries_per_node
from ..reduce.economies import DERIVED, is_exact
from ..units import downward, upward


def summary(form: Form) -> dict:
    """The `cstab inspect --format json` object for any form: the family's part, then each part's
    certified bound per mode and operations per call (schemas/inspect.schema.json)."""
    from ..cgen import operation_count

    load_families()
    out = _summary.dispatch(type(form))(form)
    if not isinstance(form, Form):  # a product that is no form (a gains table): its own part is all of it
        return out
    bounds = {mode: form.certified_parts(mode) for mode in form.modes}
    bounds = {mode: b for mode, b in bounds.items() if b is not None}
    if bounds:
        out["certified_error_parts"] = {part: {mode: [float(x) if np.isfinite(x) else None for x in b[part]]
                                               for mode, b in bounds.items() if part in b}
                                        for part in registry.names() if any(part in b for b in bounds.values())}
    floors = {mode: form.mass_matrix_eigenvalue_bound(mode) for mode in form.modes if bounds.get(mode) is not None}
    floors = {mode: b for mode, b in floors.items() if b is not None}
    if floors:  # [kg·m² or kg] derived lower bound of lambda_min(M_form(q)) over the ranges, per mode
        out["mass_matrix_eigenvalue_bound"] = floors
    if floors and form.eigenvalue_floor is not None:  # [kg·m² or kg] the exact M's, which each mode's starts from
        out["mass_matrix_floor"] = float(form.eigenvalue_floor)
    try:
        out["operations_parts"] = {part: operation_count(form, part, interp=form.modes[0], real="float")
                                   for part in registry.names()}
    except (KeyError, TypeError):  # a form without part programs (an older file), or no C emitter
        pass
    if form.payload_basis is not None:
        out["payload"] = out.get("payload", {}) | _payload_basis(form)
    if form.kinematics is not None:
        _frames(form, out)
    return out


def _frames(form: Form, out: dict) -> None:
    """The frames a form carries (forms/parts.py FRAME_PARTS): `frames`, and each frame's parts under
    `certified_error_parts` and `operations_parts` as '<part>:<frame>', by real type."""
    kin = form.kinematics
    frames, bounds, ops = [], {}, {}
    for f, fk in enumerate(kin.frames):
        name = fk.frame.name
        body = "the base" if fk.frame.body < 0 else form.joints[fk.frame.body].name
        frames.append({"index": f, "name": name, "joint": body,
                       "measured": {part: kin.measured[name][part] for part in kin.measured.get(name, {})}})
        for part in fk.programs:
            key = f"{part}:{name}"
            bounds[key] = {real: [float(x) for x in fk.rows(part, real, form.dof)] for real in kin.reals(f, part)}
            ops[key] = kin.operations(f, part, "float")
    out["frames"] = frames
    out["certified_error_parts"] = out.get("certified_error_parts", {}) | bounds
    if "operations_parts" in out:
        out["operations_parts"] |= ops


def payload_box(form: Form) -> dict:
    """The keys of inspect's `payload` every form built with --payload has: LINK, its joint, the box."""
    spec = form.payload
    return {"frame": spec.frame, "joint": form.joints[spec.joint].name, "max_mass": spec.max_mass,
            "radius": spec.radius}


def _payload_basis(form: Form) -> dict:
    """A grid's or plan's payload: LINK, the box, its point forms' storage, the loaded parts'
    operations (float) and certified bounds per mode (forms/payload.py)."""
    from ..cgen import operation_count

    basis = form.payload_basis
    bounds = {mode: form.certified_loaded(mode) for mode in form.modes}
    return payload_box(form) | {"point_forms": len(basis.forms), "point_bytes": basis.bytes,
            "operations": {part: operation_count(form, registry.loaded_name(part), interp=form.modes[0], real="float")
                           for part in registry.loadable()},
            "certified_error": {part: {mode: [float(x) for x in b[part]] for mode, b in bounds.items() if b is not None}
                                for part in registry.loadable()}}


def provenance(form: Form) -> dict:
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
        out["fit"] = {k: v for k, v in fit.summary().items() if k not in ("friction", "payload")}
        if fit.payload is not None:
            out["payload"] = dict(fit.payload)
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
    lines += _payload_fit_lines(s)
    if "friction" not in s:
        return lines
    fr = s["friction"]
    lines.append("friction viscous, Coulomb (times qd/(|qd| + eps)) and offset, per joint, in every torque:")
    for i, j in enumerate(form.joints):
        speed = "m/s" if j.type == "prismatic" else "rad/s"
        lines.append(f"  {j.name:<{width}}  {fr['viscous'][i]:.3g} {unit(j.type)}·s/{speed[:-2]}, "
                     f"{fr['coulomb'][i]:.3g} {unit(j.type)} (eps {fr['smoothing'][i]:g} {speed}), {fr['offset'][i]:.3g} {unit(j.type)}")
    return lines


def _payload_fit_lines(s: dict) -> list[str]:
    """A payload fit (fit --payload): the load found, with one sigma of each number."""
    p = s.get("payload")
    if p is None or "mass" not in p:
        return []
    u = p["uncertainty"]

    def pm(values, sigmas, digits=".4g"):
        return ", ".join(f"{v:{digits}} ± {e:.2g}" for v, e in zip(values, sigmas))

    return [f"payload  fitted on {p['frame']} (the rest of the arm held): mass {p['mass']:.4g} ± {u['mass']:.2g} kg",
            f"         com [m] in {p['frame']}'s frame: {pm(p['com'], u['com'])}",
            "         inertia about the com [kg·m²] (xx, xy, yy, xz, yz, zz): "
            + pm(p["inertia"], u["inertia"], ".3g")]


def coefficient_summary(t: Form, sections: int, grid: list, itemsize: int) -> dict:
    """What grids and plans share: coefficients, dropped joints, bounds, storage against the memo's."""
    memo_entries = memo_entries_per_node(t.dof) * sections**t.dof
    return provenance(t) | {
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


_summary = singledispatch(lambda form: _indescribable(form))
_text = singledispatch(lambda form, s: _indescribable(form))


def register(cls: type, summary: Callable, text: Callable) -> None:
    """The inspect part of the form class `cls`: `summary(form) -> dict`, its `inspect --format json`
    object (schemas/inspect.schema.json; `provenance` and `coefficient_summary` give the shared
    keys), and `text(form, s) -> list[str]`, the lines `inspect` prints after the shared ones."""
    _summary.register(cls, summary)
    _text.register(cls, text)


def _indescribable(form):
    raise TypeError(f"cstab cannot describe a {type(form).__name__}")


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
    lines.append("dropped  " + ("none" if not form.dropped else ""))
    for d in form.dropped:
        lines.append(f"  {d.name:<22} {d.reason} " + _drop_note(form, d))
    return "\n".join(lines + _fit_lines(form, s) + _text.dispatch(type(form))(form, s) + _part_lines(form, s)
                     + _basis_lines(form, s) + _frame_lines(s))


def _frame_lines(s: dict) -> list[str]:
    """Each frame: its index and body, its parts' operations (float) and largest certified bound per
    row in double and float (derived), and the largest error measured against Pinocchio (double)."""
    if "frames" not in s:
        return []
    head = (f"frames   {len(s['frames'])} (cstab_<name>_pose(f, ...), _jacobian, _jacobian_dot_qd; --frame NAME "
            "for others, --frame none for none):")
    lines = [head]
    for frame in s["frames"]:
        lines.append(f"  [{frame['index']}] {frame['name']} (on {frame['joint']}): operations (float), largest "
                     "certified bound per row, derived (double | float), and measured against Pinocchio at seeded "
                     "states (double):")
        for part, measured in frame["measured"].items():
            key = f"{part}:{frame['name']}"
            count = sum(s.get("operations_parts", {}).get(key, {}).values())
            b = s["certified_error_parts"][key]
            lines.append(f"      {part:<16} {count:>7,}   {upward(max(b['double']))} | {upward(max(b['float']))} "
                         f"[{registry.FRAME_PARTS[part].unit}], measured {measured:.2g}")
    return lines


def _basis_lines(form: Form, s: dict) -> list[str]:
    """A grid's or plan's payload: the box, the point forms' storage and the loaded torque's bound."""
    if form.payload_basis is None:
        return []
    p = s["payload"]
    ops = sum(p["operations"]["torque"].values())
    mode = next(iter(p["certified_error"]["torque"]), None)
    largest = None if mode is None else upward(max(p["certified_error"]["torque"][mode]))
    bound = "" if mode is None else (f"; torque_loaded certified within {largest} "
                                     f"N·m or N ({mode}, the largest joint's)")
    return [f"payload  on {p['frame']} (the body of {p['joint']}), certified over mass <= {p['max_mass']:g} kg, "
            f"|com| <= {p['radius']:g} m: {p['point_forms']} point-mass {form.kind}s store {p['point_bytes']:,} "
            f"bytes more;", f"         torque_loaded {ops:,} operations per call (float){bound}"]


def _part_lines(form: Form, s: dict) -> list[str]:
    """Each part of the dynamics: operations per call of its C function, and its certified bound."""
    ops, bounds = s.get("operations_parts"), s.get("certified_error_parts")
    if not ops:
        return []
    mode = form.modes[0]
    lines = [f"parts    operations per call (float) and the largest certified bound per row ({mode}):"]
    width = max(16, *(len(part) for part in registry.names()))
    for part in registry.names():
        count = ops[part]["multiplications"] + ops[part]["additions"]
        rows = bounds.get(part, {}).get(mode) if bounds else None
        bound = ("not bounded" if rows is None else f"{upward(max(rows))} [{registry.part(part).unit}]"
                 if None not in rows else f"not bounded ({registry.part(part).unbounded})")
        lines.append(f"  {part:<{width}} {count:>7,}   {bound}")
    floors = s.get("mass_matrix_eigenvalue_bound")
    if floors:
        lines.append("definite the mass matrix's smallest eigenvalue over the ranges is at least (derived: the exact M's "
                     "bound less the largest row")
        lines.append("         bound, Weyl; a grid's nearest and linear, the least node's where larger): " + ", ".join(
            f"{downward(b)} ({m}{'' if b > 0 else ': not proven positive definite' + _unproven(s, m)})"
            for m, b in floors.items()) + " [kg·m² or kg]")
    else:
        lines.append("definite the mass matrix's positive definiteness is checked at samples only (no derived bound)")
    return lines


def _unproven(s: dict, mode: str) -> str:
    """Why a mode's mass matrix is not proven positive definite: its largest mass-matrix row bound
    is not below the exact M's derived bound (the row bound printed rounded up, the exact M's down)."""
    rows = s.get("certified_error_parts", {}).get("mass_matrix", {}).get(mode)
    exact = s.get("mass_matrix_floor")
    if rows is None or exact is None:
        return ""
    return f": its mass-matrix row bound {upward(max(rows))} is not below the exact M's {downward(exact)}"


def coefficient_lines(s: dict) -> list[str]:
    c = s["coefficients"]
    return [f"coeffs   {c['total']} in all: {c['kept']} tabulated, {c['constant']} constant, "
            f"{c['pruned']} pruned (zero or negligible)"]


def storage_line(s: dict) -> str:
    memo = s["memo"]
    share = 100.0 * s["bytes"] / max(memo["bytes"], 1)
    return (f"storage  {s['bytes']:,} bytes ({s['dtype']}): {share:.3g}% of the memo's [n(n+1)(n+2)/2] m^n = "
            f"{memo_entries_per_node(s['dof'])} x {memo['sections']}^{s['dof']} = {memo['entries']:,} entries "
            f"= {memo['bytes']:,} bytes" + (" (bounded joints take m+1 nodes, the memo counts m)" if share > 100 else ""))



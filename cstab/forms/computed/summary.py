"""The computed form's part of `cstab inspect`: operations, pruning and rounding bounds, errors."""

from __future__ import annotations

from ...cgen import operation_count
from ...files.summary import payload_box, provenance, unit
from .computation import Computation
from ...units import upward


def summary(form: Computation) -> dict:
    return provenance(form) | {
        "kind": "compute",
        "dropped_joints": [{"joint": d.name, "reason": d.reason, "bound": 0.0, "bound_per_joint": [0.0] * form.dof}
                           for d in form.dropped],
        "error_bound": [float(b) for b in form.error_bound],
        # by the form's modes (its real types); "exact", the double bound, as files before read it
        "certified_error": {mode: [float(b) for b in form.certified_error(mode)] for mode in form.modes}
                           | {"exact": [float(b) for b in form.certified_error("double")]},
        "tolerance": [float(t) for t in form.tolerance],
        "dtype": form.storage_type,
        "bytes": form.bytes,
        "memo": {"sections": 0, "entries": 0, "bytes": 0},
        "cstab_version": form.cstab_version,
        "compute": {
            "frames": form.frames,
            "operations": form.counts,
            "operations_with_sincos": {real: operation_count(form, interp="exact", real=real)
                                       for real in ("float", "double")},
            "instructions": form.program.size,
            "constants": int(form.program.constants.size),
            "parameters_pruned": int(form.pruned.sum()),
            "pruning_bound": [float(x) for x in form.pruning_cost],
            "values_replaced": int(form.values_replaced),
            "value_bound": [float(x) for x in form.value_cost],
            "rounding_bound": {real: [float(x) for x in v] for real, v in sorted(form.rounding.items())},
            "max_error": [float(x) for x in form.tolerance],
            "measured": form.measured,
        },
    } | _payload(form)


def _payload(form: Computation) -> dict:
    """The payload a form takes as an input: its frame, box, loaded operations and bounds (beside a
    payload fit's numbers, where the robot's fit found one)."""
    if form.payload is None:
        return {}
    fit = form.provenance.identified
    fitted = dict(fit.payload) if fit is not None and fit.payload is not None else {}  # a payload fit's numbers
    return {"payload": fitted | payload_box(form) | {
        "operations": {part: operation_count(form, f"{part}_loaded", interp="exact", real="double")
                       for part in form.loaded},
        "certified_error": {part: {mode: [float(x) for x in form.certified_loaded(mode)[part]]
                                   for mode in ("double", "float")} for part in form.loaded},
    }}


def text(form: Computation, s: dict) -> list[str]:
    c = s["compute"]
    ops = c["operations"]
    sin = c["operations_with_sincos"]["double"]
    lines = [f"compute  recursive Newton-Euler for this robot, straight-line, in {c['frames']} frames: "
             f"{ops['multiplications']:,} multiplications + {ops['additions']:,} additions "
             f"({sin['multiplications'] + sin['additions']:,} operations with the header's sin and cos, in double)",
             f"         inertial parameters regrouped exactly; {c['parameters_pruned']} pruned within the target; "
             f"{c['values_replaced']} values replaced by constants"]
    lines.append("error    per joint: certified bound (pruning + values + rounding in double; float) | measured max on seeded "
                 "and held-out states | target:")
    width = max(len(j.name) for j in form.joints)
    m = c["measured"]
    for i, j in enumerate(form.joints):
        double, single = upward(s["certified_error"]["double"][i]), upward(s["certified_error"]["float"][i])
        lines.append(f"  {j.name:<{width}}  {double} ({single}"
                     f" in float) | {m['samples'][i]:.3g}, {m['held_out'][i]:.3g} | {s['tolerance'][i]:.3g} {unit(j.type)}")
    return lines + _payload_lines(form, s)


def _payload_lines(form: Computation, s: dict) -> list[str]:
    if form.payload is None:  # a payload fit's numbers are printed with the fit
        return []
    p = s["payload"]
    ops = {part: sum(v.values()) for part, v in p["operations"].items()}
    plain = sum(operation_count(form, interp="exact", real="double").values())
    lines = [f"payload  on {p['frame']} (the body of {p['joint']}), certified over mass <= {p['max_mass']:g} kg, "
             f"|com| <= {p['radius']:g} m, any inertia of a body that size;",
             f"         torque_loaded {ops['torque']:,} operations per call with sin and cos in double, "
             f"{ops['torque'] / plain:.2f}x the torque's {plain:,}",
             "         loaded torque per joint: certified bound in double; float (over the whole box) | measured "
             "max (random loads in the box, float):"]
    width = max(len(j.name) for j in form.joints)
    bound = p["certified_error"]["torque"]
    measured = form.measured.get("loaded_float", [float("nan")] * form.dof)
    for i, j in enumerate(form.joints):
        double, single = upward(bound["double"][i]), upward(bound["float"][i])
        lines.append(f"  {j.name:<{width}}  {double}; {single} | {measured[i]:.3g} "
                     f"{unit(j.type)}")
    return lines

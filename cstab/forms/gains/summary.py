"""`cstab inspect` of a gains table: the robot, the weights, the grid, and what its build measured
(text, and JSON under schemas/inspect.schema.json's `gains` kind)."""

from __future__ import annotations

from ...files.summary import provenance
from .table import GainTable, nodes


def summary(t: GainTable) -> dict:
    w = t.weights
    return provenance(t) | {
        "kind": t.kind,
        "grid": [{"joint": t.joints[a.joint].name, "lower": a.lower, "upper": a.upper, "nodes": a.nodes,
                  "periodic": a.periodic} for a in t.grid.axes],
        "dropped_joints": [{"joint": d.name, "reason": d.reason} for d in t.dropped],
        "weights": {"position_error": [float(x) for x in w.position_error],
                    "velocity_error": [float(x) for x in w.velocity_error],
                    "torque": [float(x) for x in w.torque], "torque_share": w.torque_share},
        "shape": [t.dof, 2 * t.dof],
        "nodes": t.grid.size,
        "bytes": t.bytes,
        "measured": dict(t.measured),
        "cstab_version": t.cstab_version,
    }


def text(t: GainTable, s: dict) -> list[str]:
    w, m = s["weights"], s["measured"]
    grid = " x ".join(f"{a['joint']}:{a['nodes']}" for a in s["grid"]) or "none (K does not depend on q)"
    lines = [f"gains    LQR K(q), {t.dof} x {2 * t.dof} per node, tau = tau_ff + K(q) [q_d - q; qd_d - qd]",
             (f"weights  Bryson: position error {w['position_error'][0]:g}, velocity error "
              f"{w['velocity_error'][0]:g}, torque {w['torque_share']:g} of each effort limit"),
             f"grid     {grid} = {nodes(s['nodes'])}, {s['bytes']:,} bytes (float64), linear interpolation"]
    if m:
        lines.append(f"measured at {m['states']} held-out states (not certified): largest row error "
                     f"{100 * max(m['row_error']):.3g}% of the row's largest entry (target {100 * m['target']:g}%"
                     f"{', resolution chosen for it' if m.get('chosen') else ''}); closed loop stable, slowest "
                     f"eigenvalue's real part {m['margin']:.3g} 1/s")
        width = max(len(j.name) for j in t.joints)
        lines += [f"  {j.name:<{width}}  row error {100 * e:.3g}%" for j, e in zip(t.joints, m["row_error"])]
    return lines

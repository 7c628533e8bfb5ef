"""Figure 7 measured: storage, operations and interpolation error of the memo's four methods."""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from .build import build
from .cgen import operation_count
from .dynamics import Dynamics
from .errors import OptionError
from .grid import Axis
from .robots import Robot

METHODS = ("full_lookup", "state_space", "configuration_space", "full_calculation")
OPTIMIZED = "configuration_space_optimized"  # cstab's plan (build --max-error), beside the memo's four
ITEMSIZE = {"float": 4, "double": 8}
RNEA_SOURCE = (
    "Luh, Walker & Paul, On-line computational scheme for mechanical manipulators, "
    "J. Dyn. Sys., Meas., Control 102(2):69-76, 1980: 150n-48 multiplications, 131n-48 additions"
)


def memo_formulas(n: int, m: int, real: str = "float") -> dict[str, dict]:
    """Figure 7's columns as formulas in n joints and m sections, plus the text's storage counts."""
    size = ITEMSIZE[real]
    per_joint = {"full_lookup": 1, "state_space": n + 1, "configuration_space": n * (n + 1) // 2 + n + 1}
    dims = {"full_lookup": 3 * n, "state_space": 2 * n, "configuration_space": n}
    ops = {"full_lookup": 0, "state_space": n, "configuration_space": n * (n + 1) // 2 + n}
    out = {}
    for method in METHODS[:3]:
        entries = n * per_joint[method] * m ** dims[method]
        out[method] = {
            "table_dimensions": dims[method],
            "coefficients_per_entry": per_joint[method],
            "entries": entries,
            "bytes": entries * size,
            "operations_per_cycle": {"multiplications": n * ops[method], "additions": n * ops[method]},
        }
    out["full_calculation"] = {
        "table_dimensions": 0, "coefficients_per_entry": None, "entries": 0, "bytes": 0,
        "operations_per_cycle": None, "operations_text": "very many (roughly order n^3)",
    }
    return out


def rnea_operations(n: int) -> dict[str, int]:
    """Published operation count of recursive Newton-Euler for n revolute joints (RNEA_SOURCE)."""
    return {"multiplications": 150 * n - 48, "additions": 131 * n - 48}


def sample_states(robot: Robot, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Seeded states uniform in the joint ranges, velocity limits and acceleration bounds."""
    if count < 1:
        raise OptionError(f"--samples {count}: must be at least 1")
    rng = np.random.default_rng(seed)
    lower = np.array([j.lower for j in robot.joints])
    upper = np.array([j.upper for j in robot.joints])
    vel = np.array([j.velocity for j in robot.joints])
    acc = np.array([j.acceleration for j in robot.joints])
    return (rng.uniform(lower, upper, (count, robot.dof)), rng.uniform(-vel, vel, (count, robot.dof)),
            rng.uniform(-acc, acc, (count, robot.dof)))


def error_stats(tau: np.ndarray, exact: np.ndarray, robot: Robot, interp: str | None) -> dict:
    """RMS and max torque error per joint [N·m or N], and max relative to effort limits."""
    err = tau - exact
    per_rms = np.sqrt(np.mean(err**2, axis=0))
    per_max = np.abs(err).max(axis=0)
    effort = [j.effort for j in robot.joints]
    return {
        "interp": interp,
        "rms": float(np.sqrt(np.mean(err**2))),
        "max": float(per_max.max()),
        "per_joint_rms": [float(x) for x in per_rms],
        "per_joint_max": [float(x) for x in per_max],
        "per_joint_max_relative": [None if e is None else float(x / e) for x, e in zip(per_max, effort)],
    }


def _quantize(robot: Robot, m: int, q, qd, qdd, with_acceleration: bool):
    """Nearest nodes of an m-section grid over q (as cstab's), qd in ±v, qdd in ±a."""
    qn = np.empty_like(q)
    for i, j in enumerate(robot.joints):
        axis = Axis.from_sections(i, j.lower, j.upper, m, j.periodic)
        qn[:, i] = axis.values()[axis.nearest(q[:, i])]
    def snap(x, bound):
        out = np.empty_like(x)
        for i in range(robot.dof):
            axis = Axis.from_sections(i, -bound[i], bound[i], m, False)
            out[:, i] = axis.values()[axis.nearest(x[:, i])]
        return out
    vel = np.array([j.velocity for j in robot.joints])
    acc = np.array([j.acceleration for j in robot.joints])
    return qn, snap(qd, vel), snap(qdd, acc) if with_acceleration else qdd


def report(
    robot: Robot,
    sweep: Sequence[int] = (16,),
    samples: int = 1000,
    seed: int = 0,
    real: str = "float",
    tolerance: str = "0.1%",
    resolution_overrides: Sequence[str] = (),
    progress: Callable[[str], None] | None = None,
    max_error: str = "1%",
) -> dict:
    """The report as plain data (layout: schemas/report.schema.json)."""
    if real not in ITEMSIZE:
        raise OptionError(f"--real {real!r}: choose float or double")
    if not sweep or any(m < 1 for m in sweep):
        raise OptionError(f"--sweep {list(sweep)}: resolutions must be whole numbers >= 1")
    n = robot.dof
    dyn = Dynamics(robot)
    q, qd, qdd = sample_states(robot, samples, seed)
    exact = dyn.torque(q, qd, qdd)
    optimized = _optimized(robot, max_error, q, qd, qdd, exact, real, progress)
    results = []
    for m in sweep:
        if progress:
            progress(f"M={m}: full look-up and state space (lazily, at the sampled states)")
        memo = memo_formulas(n, m, real)
        qn, qdn, qddn = _quantize(robot, m, q, qd, qdd, with_acceleration=True)
        full = error_stats(dyn.torque(qn, qdn, qddn), exact, robot, "nearest")
        qn, qdn, _ = _quantize(robot, m, q, qd, qdd, with_acceleration=False)
        values = dyn.evaluate(qn)
        state = dyn.torque(qn, qdn, np.zeros_like(qdd))  # K_i(q, qd) = G + C terms, exact at the node
        inertia_ids = dyn.coefficients.ids.copy()
        mask = inertia_ids[:, 0] == 1
        tau_state = state + dyn.coefficients.torque(values[:, mask], inertia_ids[mask], np.zeros_like(qd), qdd)
        state_err = error_stats(tau_state, exact, robot, "nearest")
        if progress:
            progress(f"M={m}: building the configuration-space table")
        start = time.perf_counter()
        table, _ = build(robot, resolution=[str(m), *resolution_overrides], tolerance=tolerance,
                         dtype="float32" if real == "float" else "float64")
        seconds = time.perf_counter() - start
        disk = _disk_bytes(table)
        config_err = {interp: error_stats(table.torque(q, qd, qdd, interp), exact, robot, interp)
                      for interp in ("nearest", "linear", "cubic")}
        ops = {interp: operation_count(table, interp) for interp in ("nearest", "linear", "cubic")}
        kept = table.counts["kept"]
        methods = {
            "full_lookup": _method(memo["full_lookup"], full, measured_ops=memo["full_lookup"]["operations_per_cycle"]),
            "state_space": _method(memo["state_space"], state_err,
                                   measured_ops=memo["state_space"]["operations_per_cycle"]),
            "configuration_space": {
                "table_dimensions": len(table.grid.axes),
                "coefficients_per_entry": kept,
                "constants": table.counts["constant"],
                "entries": int(table.data.size + table.counts["constant"]),
                "bytes": int((table.data.size + table.counts["constant"]) * ITEMSIZE[real]),
                "nodes": table.grid.size,
                "dropped_joints": [d.name for d in table.dropped],
                "operations_per_cycle": ops["linear"],
                "operations_by_interp": ops,
                "error": config_err["linear"],
                "error_by_interp": config_err,
                "error_bound": [float(b) for b in table.error_bound],
                "build_seconds": seconds,
                "file_bytes": disk,
                "memo": memo["configuration_space"],
            },
            "full_calculation": {
                "table_dimensions": 0, "coefficients_per_entry": 0, "entries": 0, "bytes": 0,
                "operations_per_cycle": rnea_operations(n), "operations_source": RNEA_SOURCE,
                "error": error_stats(exact, exact, robot, None),
                "memo": memo["full_calculation"],
            },
        }
        methods[OPTIMIZED] = optimized | {"memo": memo["configuration_space"]}
        results.append({"resolution": m, "methods": methods})
    return {
        "robot": robot.name, "source": robot.source, "dof": n, "joints": robot.joint_names,
        "samples": samples, "seed": seed, "real": real, "tolerance": tolerance,
        "velocity_bounds": [j.velocity for j in robot.joints],
        "acceleration_bounds": [j.acceleration for j in robot.joints],
        "effort_limits": [j.effort for j in robot.joints],
        "results": results,
    }


def _optimized(robot, max_error, q, qd, qdd, exact, real, progress) -> dict:
    """The plan that `cstab build --max-error` compiles, measured like the other methods."""
    from .cgen import operation_count
    from .compile import compile_plan

    if progress:
        progress(f"compiling the plan for --max-error {max_error}")
    start = time.perf_counter()
    plan = compile_plan(robot, max_error)
    seconds = time.perf_counter() - start
    numbers = plan.terms + plan.counts["constant"]
    return {
        "table_dimensions": len({b.joint for b in plan.bases}),
        "coefficients_per_entry": plan.counts["kept"],
        "entries": int(numbers),
        "bytes": int(plan.bytes),
        "terms": plan.terms,
        "max_error": plan.tolerance_spec,
        "operations_per_cycle": operation_count(plan, "exact"),
        "error": error_stats(plan.torque(q, qd, qdd), exact, robot, None),
        "error_bound": [float(b) for b in plan.error_bound],
        "build_seconds": seconds,
        "uniform_equivalent": plan.uniform,
    }


def _method(memo: dict, error: dict, measured_ops: dict) -> dict:
    """A lazily measured method: storage as the memo counts it, error measured at the samples."""
    return {
        "table_dimensions": memo["table_dimensions"],
        "coefficients_per_entry": memo["coefficients_per_entry"],
        "entries": memo["entries"],
        "bytes": memo["bytes"],
        "operations_per_cycle": measured_ops,
        "error": error,
        "memo": memo,
    }


def _disk_bytes(table) -> int:
    """Size of the table as an HDF5 file [bytes]."""
    from .hdf5 import write

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "table.h5"
        write(table, path)
        return os.path.getsize(path)

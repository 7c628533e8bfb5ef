"""Figure 7 measured: storage, operations and interpolation error of the memo's four methods."""

from __future__ import annotations

import math
import os
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from ...cgen import operation_count
from ...errors import InputError, TooLargeError
from ...forms.grid.axes import Axis, uniform
from ...forms.grid.build import DEFAULT_TOLERANCE, build
from ...forms.grid.lazy import LazyTable
from ...forms.parts import primitive
from ...forms.reals import FLOATING, REALS
from ...model.coefficients import memo_entries_per_node
from ...model.dynamics import Dynamics
from ...model.robots import Robot
from ...model.sampling import sample_states
from ...reduce.target import EXACT, Target

METHODS = ("full_lookup", "state_space", "configuration_space", "full_calculation")
OPTIMIZED = "configuration_space_optimized"  # cstab's plan (build --max-error), beside the memo's four
COMPUTED = "full_calculation_optimized"  # cstab's computed form pruned to --max-error
ITEMSIZE = {real: REALS[real].itemsize for real in FLOATING}  # [bytes] per stored number of the report's reals
TITLES = {
    "full_lookup": "full table look-up",
    "state_space": "state space",
    "configuration_space": "configuration space",
    "full_calculation": "full calculation",
    OPTIMIZED: "cstab plan",
    COMPUTED: "cstab computed",
}


def title(name: str) -> str:
    """A form's name as the report prints it ("configuration_space M=8": "grid M=8")."""
    return TITLES.get(name) or name.replace("configuration_space", "grid")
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
    for i, axis in enumerate(uniform(robot.joints, m).axes):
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


DEFAULT_MAX_ERROR = Target.share(1)  # the plan's and computed form's target: 1%


def report(
    robot: Robot,
    sweep: Sequence[int] = (8,),
    samples: int = 1000,
    seed: int = 0,
    real: str = "float",
    tolerance: Target = DEFAULT_TOLERANCE,
    resolution_overrides: Sequence[str] = (),
    progress: Callable[[str], None] | None = None,
    max_error: Target = DEFAULT_MAX_ERROR,
    max_memory: int | None = None,
    target: str = "cortex-m4f",
) -> dict:
    """The report as plain data (layout: schemas/report.schema.json). `target`: "cortex-m4f" to run
    the forms' headers on the emulated MCU (an optional section: a failure or a timeout skips it,
    saying why), or "none"."""
    if target not in TARGETS:
        raise InputError(f" {target!r}: choose one of {', '.join(TARGETS)}", "target")
    if real not in ITEMSIZE:
        raise InputError(f" {real!r}: choose float or double", "real")
    if not sweep or any(m < 1 for m in sweep):
        raise InputError(f" {list(sweep)}: resolutions must be whole numbers >= 1", "sweep")
    n = robot.dof
    dyn = Dynamics(robot)
    q, qd, qdd = sample_states(robot, samples, seed)
    exact = dyn.torque(q, qd, qdd)
    optimized, plan = _optimized(robot, max_error, q, qd, qdd, exact, real, progress)
    calculation, _ = _computed(robot, EXACT, q, qd, qdd, exact, real)
    computed, computation = _computed(robot, max_error, q, qd, qdd, exact, real)
    results, grid_forms = [], {}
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
        try:
            configuration, grid_forms[f"configuration_space M={m}"] = _built_configuration_space(
                robot, m, resolution_overrides, tolerance, real, q, qd, qdd, exact, max_memory)
        except TooLargeError:  # evaluated lazily, like the other tables too large to build
            configuration = _lazy_configuration_space(robot, dyn, m, real, q, qd, qdd, exact)
        methods = {
            "full_lookup": _method(memo["full_lookup"], full, measured_ops=memo["full_lookup"]["operations_per_cycle"]),
            "state_space": _method(memo["state_space"], state_err,
                                   measured_ops=memo["state_space"]["operations_per_cycle"]),
            "configuration_space": configuration | {"memo": memo["configuration_space"]},
            "full_calculation": calculation | {
                "operations_formula": rnea_operations(n), "operations_source": RNEA_SOURCE,
                "memo": memo["full_calculation"],
            },
        }
        methods[OPTIMIZED] = optimized | {"memo": memo["configuration_space"]}
        methods[COMPUTED] = computed | {"memo": memo["full_calculation"]}
        results.append({"resolution": m, "methods": methods})
    grids = {f"configuration_space M={r['resolution']}": r["methods"]["configuration_space"] for r in results}
    return {
        "robot": robot.name, "source": robot.source, "dof": n, "joints": robot.joint_names,
        "joint_types": [j.type for j in robot.joints],
        "samples": samples, "seed": seed, "real": real, "tolerance": str(tolerance),
        "velocity_bounds": [j.velocity for j in robot.joints],
        "acceleration_bounds": [j.acceleration for j in robot.joints],
        "effort_limits": [j.effort for j in robot.joints],
        "results": results,
        "recommendation": recommend(max_error, np.array(computed["target"]),
                                    {OPTIMIZED: optimized, COMPUTED: computed} | grids),
        "parts": parts_table(robot, np.array(computed["target"]), {OPTIMIZED: (plan, "exact"), COMPUTED: (computation, real)}
                             | {name: (form, "linear") for name, form in grid_forms.items()}, real),
        "cortex_m4f": cortex_m4f({OPTIMIZED: plan, COMPUTED: computation}, real) if target == "cortex-m4f" else
        {"measured": False, "reason": "skipped (--target none)", "forms": {}},
    }


TARGETS = ("cortex-m4f", "none")


def cortex_m4f(forms: dict, real: str, timeout: float = 120.0) -> dict:
    """Each form's header run on an emulated Cortex-M4F (firmware.py), where the tools are installed."""
    from ..firmware import FirmwareError, measure, missing_tools

    missing = missing_tools()
    if missing:
        return {"measured": False, "reason": f"not measured: {', '.join(missing)} not installed "
                                             "(Debian: gcc-arm-none-eabi, qemu-system-arm)", "forms": {}}
    try:
        return {"measured": True, "reason": None,
                "forms": {name: measure(form, real=real, timeout=timeout) for name, form in forms.items()}}
    except FirmwareError as exc:  # an optional section: the report keeps its tables
        return {"measured": False, "reason": f"skipped: {exc}", "forms": {}}


def recommend(max_error: Target, target: np.ndarray, forms: dict[str, dict]) -> dict:
    """The form to put in firmware for this robot and target [N·m or N per joint]: of the forms
    whose derived bound meets it, the one with the fewest operations per call (as emitted)."""
    meets = {name: form for name, form in forms.items() if form.get("certified_error") is not None
             and np.all(np.array(form["certified_error"]) <= target * (1 + 1e-12))}
    if not meets:
        return {"method": None, "reason": f"no form has a derived bound within --max-error {max_error}"}
    name = min(meets, key=lambda k: sum(meets[k]["operations_per_cycle"].values()))
    form = meets[name]
    others = ", ".join(f"{title(k)} {sum(v['operations_per_cycle'].values()):,}" for k, v in forms.items()
                       if k != name and v.get("certified_error") is not None)
    unmet = [k for k in forms if k not in meets]
    return {
        "method": name, "form": form.get("form", "grid"), "bytes": form["bytes"], "operations_per_cycle": form["operations_per_cycle"],
        "max_error_measured": form["error"]["max"], "certified_error": form["certified_error"],
        "reason": (f"fewest operations per call ({sum(form['operations_per_cycle'].values()):,}; {others}) among the "
                   f"forms whose derived bound meets --max-error {max_error}"
                   + (f"; not within it: {', '.join(map(title, unmet))}" if unmet else "")),
    }


INTERPS = ("nearest", "linear", "cubic")


def part_targets(robot, target: np.ndarray) -> dict[str, np.ndarray]:
    """Part -> (n,) the target of each part's per-row measure, from the torque's [N·m or N]: the
    same for gravity and the Coriolis vector; for the matrices, the target over the largest
    acceleration (mass matrix: sum_j |dM_ij| times |qdd| within it) or velocity (Coriolis matrix)."""
    acceleration = max(j.acceleration for j in robot.joints)
    velocity = max(j.velocity for j in robot.joints)
    return {"torque": target, "gravity": target, "mass_matrix": target / acceleration, "coriolis": target,
            "coriolis_matrix": target / velocity}


def parts_table(robot, target: np.ndarray, forms: dict[str, tuple], real: str) -> dict:
    """The parts x forms table: operations per call of each part's C function (in `real`) and its
    certified bound per row (the form's evaluation in that mode), and per part the form with the
    fewest operations among those whose bound meets the part's target (part_targets)."""
    targets = part_targets(robot, target)
    table = {}
    for name, (form, mode) in forms.items():
        bounds = form.certified_parts(mode)
        table[name] = {part: {"operations": operation_count(form, part, interp=mode, real=real),
                              "certified_error": None if bounds is None else [float(b) for b in bounds[part]]}
                       for part in primitive()}
    best = {}
    for part in primitive():
        meets = [name for name, row in table.items() if row[part]["certified_error"] is not None
                 and np.all(np.array(row[part]["certified_error"]) <= targets[part] * (1 + 1e-12))]
        best[part] = min(meets, key=lambda k: sum(table[k][part]["operations"].values())) if meets else None
    return {"forms": table, "targets": {part: [float(t) for t in v] for part, v in targets.items()},
            "recommendation": best}


def _built_configuration_space(robot, m, overrides, tolerance, real, q, qd, qdd, exact, max_memory) -> dict:
    """cstab's reduced table at m sections: built, measured, written to disk to size it."""
    start = time.perf_counter()
    limit = {} if max_memory is None else {"max_memory": max_memory}
    table, _ = build(robot, resolution=[str(m), *overrides], tolerance=tolerance,
                     dtype="float32" if real == "float" else "float64", **limit)
    seconds = time.perf_counter() - start
    errors = {i: error_stats(table.torque(q, qd, qdd, i, native=False), exact, robot, i) for i in INTERPS}
    ops = {i: operation_count(table, interp=i) for i in INTERPS}
    numbers = table.stored_numbers
    return {
        "table_dimensions": len(table.grid.axes), "coefficients_per_entry": table.counts["kept"],
        "constants": table.counts["constant"], "entries": numbers, "bytes": numbers * ITEMSIZE[real],
        "nodes": table.grid.size, "dropped_joints": [d.name for d in table.dropped], "built": True,
        "operations_per_cycle": ops["linear"], "operations_by_interp": ops,
        "error": errors["linear"], "error_by_interp": errors,
        "error_bound": [float(b) for b in table.error_bound],
        "form": "grid",
        "certified_error": None if table.certified_error("linear") is None else [float(b) for b in table.certified_error("linear")],
        "build_seconds": seconds, "file_bytes": _disk_bytes(table),
    }, table


def _lazy_configuration_space(robot, dyn, m, real, q, qd, qdd, exact) -> dict:
    """A table too large to build: exact (unpruned) coefficients at only the nodes the samples touch."""
    table = LazyTable.of(robot, dyn, m)
    errors = {i: error_stats(table.torque(q, qd, qdd, i, native=False), exact, robot, i) for i in ("nearest", "linear")}
    ops = {i: operation_count(table, interp=i) for i in INTERPS}
    return {
        "table_dimensions": len(table.grid.axes), "coefficients_per_entry": len(table.ids), "constants": 0,
        "entries": table.stored_numbers, "bytes": int(table.stored_numbers * ITEMSIZE[real]),
        "nodes": table.grid.size, "dropped_joints": [d.name for d in table.dropped], "built": False,
        "operations_per_cycle": ops["linear"], "operations_by_interp": ops,
        "error": errors["linear"], "error_by_interp": errors,
        "error_bound": [0.0] * robot.dof, "build_seconds": None, "file_bytes": None,
    }


def _optimized(robot, max_error, q, qd, qdd, exact, real, progress) -> tuple[dict, object]:
    """The plan that `cstab build --max-error` compiles, measured like the other methods."""
    from ...forms.plan.compile import compile_plan

    if progress:
        progress(f"compiling the plan for --max-error {max_error}")
    start = time.perf_counter()
    plan = compile_plan(robot, max_error)
    seconds = time.perf_counter() - start
    numbers = plan.terms + plan.counts["constant"]
    return {
        "form": "plan",
        # derived only where every dropped joint is exactly independent (measured drops are sampled)
        "certified_error": None if plan.certified_error() is None else [float(b) for b in plan.certified_error()],
        "table_dimensions": len({b.joint for b in plan.bases}),
        "coefficients_per_entry": plan.counts["kept"],
        "entries": int(numbers),
        "bytes": int(plan.bytes),
        "terms": plan.terms,
        "max_error": plan.tolerance_spec,
        "operations_per_cycle": operation_count(plan, interp="exact", real=real),
        "error": error_stats(plan.torque(q, qd, qdd, native=False), exact, robot, None),
        "error_bound": [float(b) for b in plan.error_bound],
        "build_seconds": seconds,
        "uniform_equivalent": uniform_equivalent(robot, plan),
    }, plan


def _computed(robot, max_error, q, qd, qdd, exact, real) -> tuple[dict, object]:
    """The computed form (build --method compute), exact ("0") or pruned to --max-error, measured."""
    from ...forms.computed.compile import compile_computation

    start = time.perf_counter()
    form = compile_computation(robot, max_error)
    seconds = time.perf_counter() - start
    return {
        "form": "compute", "table_dimensions": 0, "coefficients_per_entry": 0, "entries": 0,
        "bytes": int(form.program.constants.size * ITEMSIZE[real]),
        "operations_per_cycle": operation_count(form, interp="exact", real=real),
        "operations_source_emitted": "counted from the straight-line C that cstab emits, sin and cos included",
        "error": error_stats(form.torque(q, qd, qdd, real, native=False), exact, robot, None),
        "certified_error": [float(b) for b in form.certified_error(real)],
        "max_error": form.tolerance_spec, "target": [float(t) for t in form.tolerance], "build_seconds": seconds,
    }, form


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
    from ...files.hdf5 import write

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "table.h5"
        write(table, path)
        return os.path.getsize(path)


def uniform_equivalent(robot, plan, samples: int = 2000, seed: int = 0) -> dict:
    """The memo's uniform grid (multilinear) reaching the plan's error: exact (unpruned) grids at m = 4
    and 8 measured at seeded states, extrapolated to the target by the O(h^2) law."""
    q, qd, qdd = sample_states(robot, min(samples, 500), seed + 2)
    dyn = Dynamics(robot)
    exact = dyn.torque(q, qd, qdd)
    errors = {m: np.abs(LazyTable.of(robot, dyn, m).torque(q, qd, qdd, "linear", native=False) - exact).max(axis=0)
              for m in (4, 8)}
    achieved = np.maximum(np.array(plan.measured["held_out"]), 1e-3 * plan.tolerance)
    target = np.maximum(plan.tolerance, achieved)
    ratio = errors[8] / np.maximum(target, 1e-300)
    sections = int(max(8, math.ceil(8 * math.sqrt(max(1.0, float(ratio.max()))))))
    n = robot.dof
    entries = memo_entries_per_node(n) * sections**n
    return {
        "interp": "linear",
        "sections": sections,
        "entries": int(entries),
        "bytes_float32": int(entries * 4),
        "errors_at": {str(m): [float(x) for x in e] for m, e in errors.items()},
        "ratio_to_plan": float(entries * 4 / max(plan.bytes, 1)),
    }

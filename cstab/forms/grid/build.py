"""Build a Table: robot -> grid -> coefficients -> reduction, in bounded memory."""

from __future__ import annotations

import dataclasses
import mmap
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ...errors import IndefiniteMassMatrix, InputError, ModelError, TooLargeError, UnmetTarget
from ...model import per_joint
from ...model.coefficients import MEMO_SECTIONS, CoefficientSet, I
from ...model.dynamics import Dynamics
from ...model.robots import Robot
from ...reduce.economies import (
    CONSTANT,
    TABULATED,
    JointEffects,
    coefficient_weights,
    diagonal_inertia,
    prune,
)
from ...reduce.step import reduce_robot
from ...reduce.target import Target
from ...units import human_size
from ..base import Provenance
from ..definite.floor import robot_floor
from ..payload import BASIS
from ..verify import check_against_rnea, check_parts
from .axes import uniform
from .certify import certify
from .table import Table

DEFAULT_RESOLUTION = MEMO_SECTIONS  # the memo's m: sections per joint
DEFAULT_TOLERANCE = Target.share(0.1)  # 0.1% of each joint's effort limit (or peak torque without one)
DEFAULT_MAX_MEMORY = 8 * 2**30  # [bytes] refuse larger builds unless --max-memory says so
DTYPES = ("float32", "float64")
MAX_SECTIONS = 100_000
DEFAULT_MAX_SIZE = 64 * 2**20  # [bytes] the file a build without --resolution may write
EXPLICIT_SIZE = 256 * 2**20  # [bytes] beyond this a grid needs an explicit --resolution
MAX_AUTO_SECTIONS = 32  # the finest grid chosen without --resolution


@dataclass(frozen=True)
class BuildReport:
    """What a build found, for the summary printed after it."""

    effects: JointEffects
    rnea_calls: int
    rnea_seconds: float
    chosen_resolution: int | None = None  # M chosen to fit max_size (no --resolution given), else None


def parse_resolution(items: Sequence[str], names: Sequence[str]) -> dict[str, int]:
    """--resolution M and JOINT=M values as {joint: sections}."""
    default, named = per_joint.per_joint(items, "--resolution", names, "elbow_joint=32")
    out = {}
    for name in names:
        text = named.get(name, default if default is not None else str(DEFAULT_RESOLUTION))
        try:
            sections = int(text)
        except ValueError:
            raise InputError(f" {text!r} is not a whole number of sections", "resolution") from None
        if not 1 <= sections <= MAX_SECTIONS:
            given = f"{name}={text}" if name in named else text
            raise InputError(f" {given}: must be 1 to {MAX_SECTIONS} sections", "resolution")
        out[name] = sections
    return out


def build(
    robot: Robot,
    resolution: Sequence[str] = (),
    tolerance: Target = DEFAULT_TOLERANCE,
    dtype: str = "float64",
    max_memory: int = DEFAULT_MAX_MEMORY,
    threads: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    before_compute: Callable[[int], None] | None = None,
    max_size: int | None = None,
    number_bytes: int | None = None,
    definite: bool = True,
) -> tuple[Table, BuildReport]:
    """Tabulate G, I, C of `robot` over its non-dropped joints; see `cstab build --help`.

    `before_compute(bytes)` is called with an upper bound of the output's size once the grid
    is known and before the grid is computed. With `max_size` [bytes] and no plain M in
    `resolution` (JOINT=M items still apply), M is the largest (up to MAX_AUTO_SECTIONS) whose
    table fits `max_size` before pruning, an upper bound of the file (`number_bytes` a stored
    number: the dtype's size in HDF5, its printed length in a C header); the report says which.
    The mass matrix is checked positive definite at every node (`definite`: a payload's point
    forms have a semi-definite one). A robot with a payload (build --payload) gets a table per
    basis point too (forms/payload.py), the eleven sharing `max_size`.
    """
    if dtype not in DTYPES:
        raise InputError(f" {dtype!r}: choose one of {', '.join(DTYPES)}", "dtype")
    auto = max_size is not None and all("=" in item for item in resolution)
    if robot.payload is not None:
        return _build_loaded(robot, resolution, tolerance, dtype, max_memory, threads, progress, before_compute,
                             max_size // (BASIS + 1) if auto else max_size, number_bytes)
    if auto and max_size > EXPLICIT_SIZE:
        raise InputError(f" {human_size(max_size)}: a grid over {human_size(EXPLICIT_SIZE)} needs an "
                         "explicit --resolution M", "max_size")
    step = reduce_robot(robot, tolerance, threads=threads)
    dyn, effects, tol, dropped, reference = step.dyn, step.effects, step.target, step.dropped, step.reference
    cset = CoefficientSet(robot.dof)
    gone = {d.joint for d in dropped}
    chosen = None
    if auto:
        chosen = fitting_resolution(robot, resolution, gone, cset.size * (number_bytes or np.dtype(dtype).itemsize),
                                    max_size)
        resolution = (str(chosen), *resolution)
    sections = parse_resolution(resolution, robot.joint_names)
    grid = uniform(robot.joints, [sections[j.name] for j in robot.joints], gone)
    need = grid.size * cset.size * np.dtype(dtype).itemsize
    if need > max_memory:
        raise TooLargeError(
            f"the table needs {human_size(need)} while it is computed ({grid.size} nodes x "
            f"{cset.size} coefficients in {dtype}), over the {human_size(max_memory)} limit; "
            "lower --resolution, raise --tolerance, or allow it with --max-memory"
        )
    if before_compute is not None:  # e.g. a check that the output will fit on disk
        before_compute(grid.size * cset.size * np.dtype(dtype).itemsize)
    full = _allocate((grid.size, cset.size), np.dtype(dtype))
    chunk = np.empty((dyn.chunk, cset.size)) if full.dtype != np.float64 else None
    low = np.full(cset.size, np.inf)
    high = np.full(cset.size, -np.inf)
    angles = np.empty((dyn.chunk, robot.dof))
    angles[:] = reference
    for start in range(0, grid.size, dyn.chunk):
        stop = min(grid.size, start + dyn.chunk)
        block = angles[: stop - start]
        block[:, grid.joints] = grid.node_values(start, stop)
        out = dyn.evaluate(block, out=full[start:stop] if chunk is None else chunk[: stop - start])
        np.minimum(low, out.min(axis=0), out=low)  # in float64, while the chunk is still in cache
        np.maximum(high, out.max(axis=0), out=high)
        if chunk is not None:
            full[start:stop] = out  # rounded once to the output type: peak memory ~ the output
        if progress is not None:
            progress(stop, grid.size)
    weights = coefficient_weights(robot)
    budget = np.maximum(step.left, 0.0)
    pruning = prune(low, high, weights, budget, effects.peak, keep=diagonal_inertia(cset.ids))
    least = least_node(full, pruning, cset.ids, robot.dof) if definite else None
    if least is not None and least[1] <= 0:  # pruning broke M:
        pruning = prune(low, high, weights, budget, effects.peak, keep=cset.ids[:, 0] == I)  # keep all of I
        least = least_node(full, pruning, cset.ids, robot.dof)
        node, smallest, _ = least
        if smallest <= 0:
            q = {robot.joints[a.joint].name: round(float(a.values()[k]), 3)
                 for a, k in zip(grid.axes, np.unravel_index(node, grid.shape))}
            raise IndefiniteMassMatrix(f"the table's mass matrix is not positive definite at grid node {q} (smallest "
                                       f"eigenvalue {smallest:.3g}) even with every inertia coefficient kept; lower "
                                       "--tolerance or raise --resolution")
    keep = np.flatnonzero(pruning.status == TABULATED)
    data = _compact(full, keep, np.dtype(dtype)).reshape(grid.shape + (len(keep),))
    table = Table(
        provenance=Provenance.of(robot),
        grid=grid,
        reference=reference,
        status=pruning.status,
        constant=pruning.value,
        cost=pruning.cost,
        data=data,
        dropped=tuple(dropped),
        tolerance=tol,
        tolerance_spec=str(tolerance),
    )
    table.certified, table.coefficient_bounds = certify(table, dyn, robot, step.expansion)
    table.eigenvalue_floor = robot_floor(robot, dyn)[0] if definite and table.certified else None
    table.node_floor = None if least is None else node_floor(least[1], least[2], len(grid.axes))
    table.measured = check_certified(table, dyn, robot)
    for mode in table.coefficient_bounds:  # M is positive definite at every node (least_node) already
        check_parts(table, dyn, robot, 200, 2, mode, what=f"{mode} table", definite=False)
    return table, BuildReport(effects, dyn.rnea_calls, dyn.rnea_seconds, chosen)


def _build_loaded(robot: Robot, resolution, tolerance, dtype, max_memory, threads, progress, before_compute,
                  max_size, number_bytes) -> tuple[Table, BuildReport]:
    """The table of a robot carrying a payload: its own and one per basis point (forms/payload.py)."""
    from ..payload import with_payload

    tol = reduce_robot(robot, tolerance, drop_share=None, threads=threads).target
    reports = []

    def make(r, share, definite):
        table, report = build(r, resolution, Target.absolute(share), dtype, max_memory, threads, progress, before_compute, max_size,
                              number_bytes, definite)
        reports.append(report)
        return table

    table = with_payload(robot, tol, make, "grid")
    table.tolerance_spec = str(tolerance)
    return table, reports[0]


def fitting_resolution(robot: Robot, overrides: Sequence[str], gone: set[int], node_bytes: int, max_size: int) -> int:
    """The largest M <= MAX_AUTO_SECTIONS whose grid (JOINT=M `overrides` kept) of `node_bytes`
    a node fits `max_size` [bytes]; refuses where even M = 1 does not."""
    names = robot.joint_names
    for m in range(MAX_AUTO_SECTIONS, 0, -1):
        sections = parse_resolution((str(m), *overrides), names)
        if uniform(robot.joints, [sections[n] for n in names], gone).size * node_bytes <= max_size:
            return m
    raise UnmetTarget(f"even M = 1 needs more than --max-size {human_size(max_size)} for {robot.name}'s table; "
                      "give --resolution M, or compile a small certified form with --max-error 1%")


def least_node(full: np.ndarray, pruning, ids: np.ndarray, n: int, chunk: int = 65536) -> tuple[int, float, float]:
    """(node, smallest eigenvalue, largest absolute row sum) over the grid nodes' mass matrices as
    `pruning` leaves them (tabulated, frozen or 0) [kg·m² or kg]: M positive definite at every node
    is M positive definite everywhere under nearest and linear interpolation, whose interpolant is
    a convex combination of node matrices."""
    inertia = np.flatnonzero(ids[:, 0] == I)
    tabulated = [k for k in inertia if pruning.status[k] == TABULATED]
    fixed = np.zeros((n, n))
    for k in inertia:
        if pruning.status[k] == CONSTANT:
            i, j = ids[k, 1:3]
            fixed[i, j] = fixed[j, i] = pruning.value[k]
    node, low, size = 0, np.inf, 0.0
    for start in range(0, len(full), chunk):
        block = np.asarray(full[start : start + chunk][:, tabulated], dtype=np.float64)
        m = np.broadcast_to(fixed, (len(block), n, n)).copy()
        for col, k in enumerate(tabulated):
            i, j = ids[k, 1:3]
            m[:, i, j] = m[:, j, i] = block[:, col]
        smallest = np.linalg.eigvalsh(m).min(axis=1)
        size = max(size, float(np.abs(m).sum(axis=2).max()))
        if smallest.min() < low:
            node, low = start + int(np.argmin(smallest)), float(smallest.min())
    return node, low, size


def node_floor(smallest: float, size: float, axes: int) -> float:
    """The least node eigenvalue `smallest` as a derived lower bound of lambda_min of a nearest or linear
    interpolant in float or double [kg·m² or kg]: less eigvalsh's error (64 n u of `size` for n <= 64, the largest
    absolute row sum, which bounds every node's 2-norm), the data's storage in float32 (2^-24 of it,
    by Weyl) and the interpolation's rounding in float (its weights' sum off 1 and the 2^axes terms'
    sum: (2^axes + axes + 4) 2^-24 of it); that 2^-24 covers the dimension too (n <= 2^20)."""
    unit = 2.0**-24
    return smallest - size * (64 * 2.0**-53 * 64 + unit + (2**axes + axes + 4) * unit) * (1 + 2.0**-20)

def check_certified(table: Table, dyn: Dynamics, robot: Robot, samples: int = 500, seed: int = 0) -> dict:
    """Max |error| per joint against rnea at seeded states, per certified mode (verify.py)."""
    return {mode: check_against_rnea(table, dyn, robot, bound, {"seeded": seed}, samples, mode,
                                     f"{mode} table")["seeded"]
            for mode, bound in table.certified.items()}


def _allocate(shape: tuple[int, int], dtype: np.dtype) -> np.ndarray:
    """An array for the whole grid, on transparent huge pages where the OS offers them
    (first-touch page faults are a large part of a big build's cost)."""
    nbytes = int(np.prod(shape)) * dtype.itemsize
    if nbytes < 64 * 2**20 or not hasattr(mmap, "MADV_HUGEPAGE"):
        return np.empty(shape, dtype)
    buffer = mmap.mmap(-1, nbytes)
    buffer.madvise(mmap.MADV_HUGEPAGE)
    return np.frombuffer(buffer, dtype=dtype).reshape(shape)


def _compact(full: np.ndarray, keep: np.ndarray, dtype: np.dtype, chunk: int = 4096) -> np.ndarray:
    """Columns `keep` of `full` (N, K) as `dtype` (at most full's itemsize), in full's own buffer.

    Row r's kept values land at or before where row r started, so each block can be
    copied down in place: peak memory stays at the size of `full`.
    """
    rows, width = full.shape[0], len(keep)
    dest = np.frombuffer(full.data, dtype=dtype, count=rows * width) if full.size else np.empty(0, dtype)
    for s in range(0, rows, chunk):
        e = min(rows, s + chunk)
        block = full[s:e][:, keep].astype(dtype)
        dest[s * width : e * width] = block.ravel()
    out = dest[: rows * width].reshape(rows, width)
    if out.nbytes < full.nbytes // 2:  # release the large buffer
        out = out.copy()
    return out


GRID_SHARE = 0.8  # of the target the interpolation may take in a certified grid; the rest: pruning, rounding
GROWTH = 1.25  # M grows by this where a grid's certified bound still misses the target
TRIES = 4


def certified_build(robot: Robot, max_error: Target, interp: str = "linear", dtype: str = "float64",
                    max_memory: int = DEFAULT_MAX_MEMORY, threads: int | None = None,
                    progress: Callable[[int, int], None] | None = None,
                    before_compute: Callable[[int], None] | None = None) -> tuple[Table, BuildReport]:
    """The grid whose certified `interp` bound meets --max-error `max_error` per joint: M from the
    derived need of the interpolation (GRID_SHARE of the target, sections_needed), the reduction
    budget a tenth of the target, M raised where the whole bound still misses. Refuses, naming
    the M needed, where that grid is over `max_memory` [bytes]."""
    from ..choose import grid_reason
    from .certify import sections_needed

    step = reduce_robot(robot, max_error)
    target = step.target
    if not np.all(target > 0):
        raise UnmetTarget(" grid --max-error 0: a grid interpolates, it is never exact; give a target > 0", "method")
    need = sections_needed(step.dyn, robot, GRID_SHARE * target)
    if need is None:
        raise ModelError(f" grid: {grid_reason(robot, target)}", "method")
    sections = need["nearest" if interp == "nearest" else "linear"]
    tolerance = max_error.scaled(0.1)
    for _ in range(TRIES):
        if sections > MAX_SECTIONS:
            break
        try:
            table, report = build(robot, (str(sections),), tolerance, dtype, max_memory, threads, progress,
                                  before_compute)
        except TooLargeError:
            raise UnmetTarget(f" grid --max-error {max_error}: {grid_reason(robot, target)}; at M = "
                              f"{sections:,} that is over --max-memory {human_size(max_memory)}: use --method auto "
                              "(a plan or computed form) or raise --max-memory", "method") from None
        bound = table.certified_error(interp)
        if bound is not None and np.all(bound <= target * (1 + 1e-12)):
            return table, dataclasses.replace(report, chosen_resolution=sections)
        sections = int(np.ceil(sections * GROWTH))
    raise UnmetTarget(f" grid --max-error {max_error}: no grid up to M = {sections:,} certified within the "
                      "target; use --method auto", "method")

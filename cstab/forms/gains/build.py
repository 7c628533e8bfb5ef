"""Build a GainTable: which joints it reads, at what resolution, tabulated and checked.

Joints: those M(q) and ∂g/∂q depend on, found by the memo's economies (reduce/economies.py: the
structurally independent joints, such as a base joint whose axis is parallel to gravity, and those
no coefficient changes with); the others are read at their reference value.

Resolution: without --resolution, each axis gets the fewest sections (of SECTIONS) whose linear
interpolation of K along that axis alone keeps every row within AXIS_SHARE of the target, measured
on seeded sweeps of that joint (others at seeded values); the whole table is then measured at
held-out states, and the axis whose own sweep erred most is refined, one at a time, until it meets the target
(`TARGET`: each row within 5% of its largest entry), up to MAX_NODES nodes. Measured, not certified.

Checked: at the held-out states the closed loop A − B K_table(q) is stable (every eigenvalue's real
part below zero); a table where it is not is refused, naming the state.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...errors import GainsError, UnstableGains
from ...model.dynamics import Dynamics
from ...model.sampling import sample_states
from ...reduce.economies import choose_dropped, joint_effects, reference_values, structural_independence
from ..base import Provenance
from ..grid.axes import Axis, Grid
from ..grid.build import parse_resolution
from .lqr import Weights, closed_loop_margin, exact_gains, row_errors
from .table import GainTable

TARGET = 0.05  # each row of K within 5% of its largest entry, at held-out states
AXIS_SHARE = 0.8  # of the target, what one axis's own sweep may err by
SECTIONS = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32)  # the resolutions tried per axis
MAX_NODES = 1 << 15  # the largest table chosen without --resolution
HELD_OUT = 64  # states the build measures the table at
SEED = 20260  # of the held-out states (another seed than the sweeps')
SWEEP_BASES, SWEEP_POINTS = 3, 8  # an axis's own sweep: configurations, points along the joint


def gain_joints(robot) -> tuple[list[int], tuple]:
    """(tabulated joints, dropped joints): the memo's economies, held at no cost (tolerance 0): the
    joints the dynamics cannot depend on, by structure or because no coefficient changes with them."""
    effects = joint_effects(Dynamics(robot), robot)
    dropped = tuple(choose_dropped(robot, effects, structural_independence(robot), np.zeros(robot.dof)))
    gone = {d.joint for d in dropped}
    return [j for j in range(robot.dof) if j not in gone], dropped


def _axis(robot, joint: int, sections: int) -> Axis:
    j = robot.joints[joint]
    return Axis.from_sections(joint, j.lower, j.upper, sections, j.periodic)


def axis_errors(robot, weights: Weights, joint: int, reference: np.ndarray, progress=None) -> dict[int, float]:
    """sections -> the largest row error (share of the row's largest entry) of interpolating K
    linearly along `joint` alone, at seeded points of seeded sweeps; stops at the first within
    AXIS_SHARE · TARGET."""
    rng = np.random.default_rng(joint)
    j = robot.joints[joint]
    lower = np.array([x.lower for x in robot.joints])
    upper = np.array([x.upper for x in robot.joints])
    bases = rng.uniform(lower, upper, (SWEEP_BASES, robot.dof))
    points = rng.uniform(j.lower, j.upper, (SWEEP_BASES, SWEEP_POINTS))

    def along(base, values):
        q = np.repeat(base[None], len(values), axis=0)
        q[:, joint] = values
        return q

    truth = np.array([exact_gains(robot, weights, along(b, p)) for b, p in zip(bases, points)])
    out: dict[int, float] = {}
    for sections in SECTIONS:
        axis = _axis(robot, joint, sections)
        grid = Grid((axis,))
        worst = 0.0
        for b, p, k in zip(bases, points, truth):
            nodes = exact_gains(robot, weights, along(b, axis.values())).reshape(axis.nodes, -1)
            est = np.zeros((len(p), nodes.shape[1]))
            for flat, w in grid.stencil(along(b, p), "linear"):
                est += w[:, None] * nodes[flat]
            worst = max(worst, float(row_errors(est.reshape(k.shape), k).max()))
        out[sections] = worst
        if progress is not None:
            progress()
        if worst <= AXIS_SHARE * TARGET:
            break
    return out


def tabulate(robot, weights: Weights, grid: Grid, reference: np.ndarray, progress=None) -> np.ndarray:
    """grid.shape + (n, 2n): the exact K at every node (joints off the grid at their reference)."""
    q = np.repeat(reference[None], grid.size, axis=0)
    q[:, grid.joints] = grid.node_values()
    n = robot.dof
    return exact_gains(robot, weights, q, progress).reshape(grid.shape + (n, 2 * n))


def build_gains(robot, weights: Weights, resolution: Sequence[str] = (), progress=None, say=None) -> GainTable:
    """The gains table of `robot` for `weights`; resolution items `M` or `JOINT=M` as for build
    (without a plain M the others are chosen as the module says). progress(done, total) while
    tabulating; say(message) reports the choices."""
    say = say or (lambda message: None)
    tabulated, dropped = gain_joints(robot)
    reference = reference_values(robot)
    names = robot.joint_names
    fixed = parse_resolution(resolution, names) if resolution else {}
    auto = not any("=" not in item for item in resolution)
    named = {item.split("=", 1)[0].strip() for item in resolution if "=" in item}
    held_q = sample_states(robot, HELD_OUT, SEED)[0]
    exact = exact_gains(robot, weights, held_q)
    sweeps: dict[int, dict[int, float]] = {}
    if auto:
        for joint in tabulated:
            if names[joint] not in named:
                sweeps[joint] = axis_errors(robot, weights, joint, reference)
        sections = {j: (fixed[names[j]] if names[j] in named else max(sweeps[j])) for j in tabulated}
    else:
        sections = {j: fixed[names[j]] for j in tabulated}
    while True:
        grid = Grid(tuple(_axis(robot, j, sections[j]) for j in tabulated))
        if auto and grid.size > MAX_NODES:
            raise GainsError(f"{robot.name}: keeping each row of K within {100 * TARGET:g}% of its largest entry "
                             f"needs more than {MAX_NODES:,} nodes ({_shape(robot, grid)}); give --resolution "
                             "(JOINT=M per joint) and accept the error it measures")
        say(f"tabulating K over {_shape(robot, grid)} = {grid.size:,} nodes")
        data = tabulate(robot, weights, grid, reference, progress)
        table = GainTable(Provenance.of(robot), grid, reference, dropped, weights, data)
        errors = row_errors(table.gains(held_q), exact)
        worst = float(errors.max())
        refine = [j for j in sweeps if sections[j] != SECTIONS[-1]]
        if not auto or worst <= TARGET or not refine:
            break
        bump = max(refine, key=lambda j: sweeps[j][sections[j]])  # the axis whose own sweep erred most
        coarse, sections[bump] = sections[bump], SECTIONS[SECTIONS.index(sections[bump]) + 1]
        sweeps[bump].setdefault(sections[bump], sweeps[bump][coarse] * (coarse / sections[bump]) ** 2)  # h² guess
        say(f"measured {100 * worst:.3g}% at held-out states: refining {names[bump]}")
    margin = closed_loop_margin(robot, held_q, table.gains(held_q))
    unstable = np.flatnonzero(margin >= 0)
    if unstable.size:
        k = int(unstable[np.argmax(margin[unstable])])
        state = ",".join(f"{x:.6g}" for x in held_q[k])
        raise UnstableGains(f"{robot.name}: the closed loop A - B K_table(q) is unstable at q = {state} (an "
                            f"eigenvalue's real part is {margin[k]:.3g} 1/s); refine the table (--resolution)")
    table.measured = {
        "states": HELD_OUT, "seed": SEED, "target": TARGET,
        "row_error": [float(x) for x in errors.max(axis=0)],  # per row, largest over the held-out states
        "margin": float(margin.max()),  # the slowest closed-loop eigenvalue's real part [1/s]
        "chosen": bool(auto),
    }
    return table


def _shape(robot, grid: Grid) -> str:
    return " x ".join(f"{robot.joints[a.joint].name}:{a.nodes}" for a in grid.axes) or "no joint"

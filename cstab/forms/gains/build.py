"""Build a GainTable: which joints it reads, at what resolution, tabulated and checked.

Joints: those M(q) and ∂g/∂q depend on, found by the memo's economies (reduce/economies.py: the
structurally independent joints, such as a base joint whose axis is parallel to gravity, and those
no coefficient changes with); the others are read at their reference value.

Resolution: without --resolution, choice.py searches a model of the table's error at seeded states
for the fewest nodes that keep each row of K within SHARE of the target (`TARGET`: each row within
5% of its largest entry), up to MAX_NODES nodes; the table is then measured at held-out states
(another seed), and refined where it misses the target, as long as a refinement fits MAX_NODES.
A robot that needs more (Panda) gets the table the search found within MAX_NODES, and the error
it measures (the command warns). Measured, not certified. Before tabulating, the build says the
nodes, the table's memory and the time they will take at the time a solve took here.

Checked: at the held-out states the closed loop A − B K_table(q) is stable (every eigenvalue's real
part below zero); a table where it is not is refused, naming the state.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...errors import GainsError, UnstableGains
from ...model.dynamics import Dynamics
from ...model.sampling import sample_states
from ...reduce.economies import (
    choose_dropped,
    joint_effects,
    reference_values,
    structural_independence,
)
from ...units import human_size
from ..base import Provenance
from ..grid.axes import Grid
from ..grid.build import parse_resolution
from .choice import SECTIONS, STATES, ErrorModel, axis, choose
from .choice import SEED as CHOICE_SEED
from .lqr import ExactGains, Weights, closed_loop_margin, exact_gains, row_errors
from .table import GainTable, nodes

TARGET = 0.05  # each row of K within 5% of its largest entry, at held-out states
SHARE = 0.9  # of the target, what the chosen resolution's predicted error may be
MAX_NODES = 1 << 17  # the largest table chosen without --resolution (Panda: 103 MB, ~5 min)
MAX_BYTES = 4 << 30  # the largest table built at all [bytes of float64]
HELD_OUT = 64  # states the build measures the table at
SEED = 20260  # of the held-out states (another seed than the choice's, choice.SEED)


def gain_joints(robot) -> tuple[list[int], tuple]:
    """(tabulated joints, dropped joints): the memo's economies, held at no cost (tolerance 0): the
    joints the dynamics cannot depend on, by structure or because no coefficient changes with them."""
    effects = joint_effects(Dynamics(robot), robot)
    dropped = tuple(choose_dropped(robot, effects, structural_independence(robot), np.zeros(robot.dof)))
    gone = {d.joint for d in dropped}
    return [j for j in range(robot.dof) if j not in gone], dropped


def tabulate(robot, weights: Weights, grid: Grid, reference: np.ndarray, progress=None) -> np.ndarray:
    """grid.shape + (n, 2n): the exact K at every node (joints off the grid at their reference)."""
    q = np.repeat(reference[None], grid.size, axis=0)
    q[:, grid.joints] = grid.node_values()
    n = robot.dof
    return exact_gains(robot, weights, q, progress).reshape(grid.shape + (n, 2 * n))


def build_gains(robot, weights: Weights, resolution: Sequence[str] = (), progress=None, say=None,
                explain=None) -> GainTable:
    """The gains table of `robot` for `weights`; resolution items `M` or `JOINT=M` as for build
    (without a plain M the others are chosen as the module says). progress(done, total) while
    tabulating; say(message) the table's nodes, memory and time before it is tabulated;
    explain(message) the choices."""
    say = say or (lambda message: None)
    explain = explain or (lambda message: None)
    tabulated, dropped = gain_joints(robot)
    reference = reference_values(robot)
    names = robot.joint_names
    fixed = parse_resolution(resolution, names) if resolution else {}
    auto = not any("=" not in item for item in resolution)
    named = {item.split("=", 1)[0].strip() for item in resolution if "=" in item}
    free = [j for j in tabulated if auto and names[j] not in named]
    solve = ExactGains(robot, weights)
    held_q = sample_states(robot, HELD_OUT, SEED)[0]
    exact = solve(held_q)
    sections = {j: SECTIONS[0] if j in free else fixed[names[j]] for j in tabulated}
    model, goal = None, SHARE * TARGET
    if free:
        model = ErrorModel(robot, solve, sample_states(robot, STATES, CHOICE_SEED)[0])
        sections, predicted = choose(model, sections, free, MAX_NODES, goal)
        explain(f"chose {_shape(robot, sections)}: predicted {100 * predicted:.3g}% at {STATES} seeded states "
                f"({solve.solves:,} Riccati solves)")
    done = 0
    while True:
        grid = Grid(tuple(axis(robot, j, sections[j]) for j in tabulated))
        entries = robot.dof * 2 * robot.dof
        if grid.size * entries * 8 > MAX_BYTES:
            raise GainsError(f"{robot.name}: a table of {nodes(grid.size)} ({_shape(robot, sections)}) would take "
                             f"{grid.size * entries * 8 / 2**30:.3g} GiB; give a coarser --resolution (at most "
                             f"{MAX_BYTES >> 30} GiB)")
        say(f"tabulating K over {_shape(robot, sections)} = {nodes(grid.size)}: {human_size(grid.size * entries * 8)} "
            f"in float64, about {_duration(grid.size * solve.per_solve)} at the {1e3 * solve.per_solve:.2g} ms a "
            "Riccati solve took here")
        data = tabulate(robot, weights, grid, reference,
                        None if progress is None else lambda k, total, before=done: progress(before + k, before + total))
        done += grid.size
        table = GainTable(Provenance.of(robot), grid, reference, dropped, weights, data)
        errors = row_errors(table.gains(held_q), exact)
        worst = float(errors.max())
        if model is None or worst <= TARGET:
            break
        # the model promised less at its states than the held-out ones show: aim lower, from this table
        now = model.predict(sections)
        finer, _ = choose(model, sections, free, MAX_NODES, min(goal, now) * TARGET / worst, coarsen=False)
        if finer == sections:  # at the finest sections the choice tries, or no finer table within MAX_NODES
            at_finest = all(sections[j] == SECTIONS[-1] for j in free)
            limit = {"finest": SECTIONS[-1]} if at_finest else {"budget": MAX_NODES}
            explain(f"measured {100 * worst:.3g}% at held-out states: "
                    + ("every axis is at the finest sections tried" if at_finest
                       else f"no finer table fits {nodes(MAX_NODES)}"))
            break
        explain(f"measured {100 * worst:.3g}% at held-out states: refining to {_shape(robot, finer)}")
        sections, goal = finer, min(goal, now) * TARGET / worst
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
    if model is not None and worst > TARGET:
        table.measured.update(limit)  # what kept the choice from a finer table
    return table


def _shape(robot, sections: dict[int, int]) -> str:
    return " x ".join(f"{robot.joints[j].name}:{axis(robot, j, s).nodes}" for j, s in sections.items()) or "no joint"


def _duration(seconds: float) -> str:
    return f"{seconds:.2g} s" if seconds < 90 else f"{seconds / 60:.2g} min"

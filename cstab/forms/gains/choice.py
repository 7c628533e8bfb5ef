"""How finely the gains table reads each joint when --resolution does not say: a model of the
table's error at seeded states, and a search of that model within a node budget.

The model: multilinear interpolation errs, to leading order in the node spacings, by the sum of
what interpolating along each axis alone errs at the same state (the cross terms are of higher
order). Along one axis at a state q that takes K at the two nodes bracketing q's value of the
joint, the other joints at q's values; so the predicted error of any resolution at STATES states
costs at most 2 · STATES Riccati solves per axis and number of sections tried, not a table.
Measured on UR5 and Panda, it predicted 1.02 to 1.33 times the largest row error the whole table
then showed at the same states; other states can show more (the build measures the table at its
held-out states, not these).

The search: from one section per axis, take the refinement of one axis (by up to LOOKAHEAD steps
of SECTIONS: a coarse axis can gain nothing from its next step and much from the one after) that
lowers the predicted largest row error most per factor of nodes it adds, until the prediction
meets the goal or no refinement fits the budget; then coarsen each axis, the axis with the most
nodes first, while the prediction stays within the goal (or, short of it, gets no worse), and
refine again, until nothing changes. Deterministic: seeded states, ties broken by joint order.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from ..grid.axes import Axis
from .lqr import ExactGains, row_errors

SECTIONS = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32)  # the resolutions tried per axis
LOOKAHEAD = 3  # steps of SECTIONS one refinement may take
STATES, SEED = 64, 20261  # the states the model predicts at (another seed than the held-out states')


def axis(robot, joint: int, sections: int) -> Axis:
    """The grid axis of `joint` with `sections` sections over its range."""
    j = robot.joints[joint]
    return Axis.from_sections(joint, j.lower, j.upper, sections, j.periodic)


def size(robot, sections: dict[int, int]) -> int:
    """Nodes of the grid with `sections` ({joint: sections})."""
    return math.prod(axis(robot, j, s).nodes for j, s in sections.items())


class ErrorModel:
    """The table's error at seeded states as the sum of each axis's own (module docstring)."""

    def __init__(self, robot, solve: ExactGains, states: np.ndarray):
        self.robot, self.solve, self.states = robot, solve, states
        self.truth = solve(states)  # (N, n, 2n)
        self._along: dict[tuple[int, int], np.ndarray] = {}

    def along(self, joint: int, sections: int) -> np.ndarray:
        """(N, n, 2n) K interpolated along `joint` alone at `sections`, minus K, at the states."""
        if (joint, sections) not in self._along:
            a = axis(self.robot, joint, sections)
            k0, k1, t = a.bracket(self.states[:, joint])
            values = a.values()
            low, high = self.states.copy(), self.states.copy()
            low[:, joint], high[:, joint] = values[k0], values[k1]
            t = t[:, None, None]
            self._along[(joint, sections)] = (1 - t) * self.solve(low) + t * self.solve(high) - self.truth
        return self._along[(joint, sections)]

    def predict(self, sections: dict[int, int]) -> float:
        """The largest row error (share of the row's largest entry) predicted at the states."""
        error = sum((self.along(j, s) for j, s in sections.items()), np.zeros_like(self.truth))
        return float(row_errors(self.truth + error, self.truth).max())


def choose(model: ErrorModel, sections: dict[int, int], free: Iterable[int], budget: int, goal: float,
           coarsen: bool = True) -> tuple[dict[int, int], float]:
    """(sections, predicted error): the search of the module docstring from `sections`, moving the
    joints `free` (within SECTIONS) and keeping the grid within `budget` nodes."""
    robot, free = model.robot, sorted(free)
    sections = dict(sections)
    err = model.predict(sections)
    while True:
        changed = False
        while err > goal:
            best = None
            for j in free:
                at = SECTIONS.index(sections[j])
                for finer in SECTIONS[at + 1 : at + 1 + LOOKAHEAD]:
                    trial = sections | {j: finer}
                    if size(robot, trial) > budget:
                        break
                    e = model.predict(trial)
                    gain = (err - e) / math.log(size(robot, trial) / size(robot, sections))
                    if gain > 0 and (best is None or gain > best[0]):
                        best = (gain, trial, e)
            if best is None:
                break
            _, sections, err = best
            changed = True
        if coarsen:
            bound = max(goal, err)
            for j in sorted(free, key=lambda j: (-axis(robot, j, sections[j]).nodes, j)):
                while sections[j] != SECTIONS[0]:
                    trial = sections | {j: SECTIONS[SECTIONS.index(sections[j]) - 1]}
                    e = model.predict(trial)
                    if e > bound:
                        break
                    sections, err, changed = trial, e, True
        if not changed:
            return sections, err

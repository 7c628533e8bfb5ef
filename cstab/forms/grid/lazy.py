"""The LazyTable: an exact (unpruned) grid table too large to build, evaluated at only the nodes
the given states touch. The report measures the memo's large tables with it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ...model.dynamics import Dynamics
from ...model.robots import Robot
from ...reduce.economies import (
    TABULATED,
    DroppedJoint,
    reference_values,
    structural_drops,
)
from ..base import Form, Provenance
from .axes import Grid, uniform
from .table import Table


@dataclass(repr=False)
class LazyTable(Form):
    """Every coefficient tabulated on `grid` (the structurally independent joints held at their
    reference), each node computed by `dyn` when a state's stencil first needs it."""

    provenance: Provenance
    grid: Grid
    dyn: Dynamics
    reference: np.ndarray  # (n,) [rad or m]
    dropped: tuple[DroppedJoint, ...]
    tolerance: np.ndarray  # (n,) zeros: nothing is pruned
    tolerance_spec: str = "0"

    kind: ClassVar[str] = "grid"
    modes: ClassVar[tuple[str, ...]] = Table.modes

    @classmethod
    def of(cls, robot: Robot, dyn: Dynamics, sections: int) -> "LazyTable":
        """The memo's uniform table of `robot` at `sections` per joint, computed on demand."""
        dropped = structural_drops(robot)
        return cls(Provenance.of(robot), uniform(robot.joints, sections, {d.joint for d in dropped}), dyn,
                   reference_values(robot), dropped, np.zeros(robot.dof))

    @property
    def cost(self) -> np.ndarray:
        return np.zeros((1, self.dof))

    @property
    def status(self) -> np.ndarray:
        return np.full(len(self.ids), TABULATED)

    @property
    def counts(self) -> dict[str, int]:
        return {"kept": len(self.ids), "constant": 0, "pruned": 0}

    @property
    def stored_numbers(self) -> int:
        return int(self.grid.size * len(self.ids))

    @property
    def bytes(self) -> int:
        return 8 * self.stored_numbers

    @property
    def storage_type(self) -> str:
        return "float64"

    @property
    def read_joints(self) -> list[int]:
        return [a.joint for a in self.grid.axes]

    def certified_error(self, mode: str | None = None) -> None:
        """Not derived: a lazy table is measured, never certified."""
        self.mode(mode)
        return None

    def coefficient_values(self, q: np.ndarray, mode: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        from ..wrap import wrapped

        q = wrapped(self, self._states(q, "q"))  # as the header wraps a periodic joint (forms/wrap.py)
        stencil = list(self.grid.stencil(q, self.mode(mode)))
        flat = np.concatenate([f for f, _ in stencil])
        nodes, inverse = np.unique(flat, return_inverse=True)
        angles = np.broadcast_to(self.reference, (len(nodes), self.dof)).copy()
        for a, stride in zip(self.grid.axes, self.grid.strides):
            angles[:, a.joint] = a.values()[(nodes // stride) % a.nodes]
        values = self.dyn.evaluate(angles)[inverse].reshape(len(stencil), len(q), -1)
        weights = np.stack([w for _, w in stencil])[:, :, None]
        return self.ids, (values * weights).sum(axis=0)

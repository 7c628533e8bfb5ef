"""The GainTable: the LQR gain K(q) (n × 2n) tabulated over the joints M(q) and ∂g/∂q depend on.

Not a Form (it computes no torque): the memo's look-up table of corrective feedback indexed on the
configuration. `gains(q)` interpolates it multilinearly (forms/grid/axes.py, the grids' own
machinery) into the gain of the control law τ = τ_ff + K(q) [q_d − q; q̇_d − q̇].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ...errors import GainsError
from ...model.robots import HasJoints
from ...reduce.economies import DroppedJoint
from ..base import Provenance
from ..grid.axes import Grid
from .lqr import Weights


def nodes(count: int) -> str:
    """'1 node', '9,216 nodes': a count of grid nodes in words."""
    return f"{count:,} node{'' if count == 1 else 's'}"


@dataclass(repr=False)
class GainTable(HasJoints):
    """K(q) at the nodes of a grid, the weights it was solved for, and what its build measured."""

    provenance: Provenance
    grid: Grid
    reference: np.ndarray  # (n,) value a joint the gains do not depend on is read at [rad or m]
    dropped: tuple[DroppedJoint, ...]  # joints M and ∂g/∂q do not depend on (reduce/economies.py)
    weights: Weights
    data: np.ndarray  # grid.shape + (n, 2n): K at each node [N·m/rad, N·m·s/rad (or N/m, N·s/m)]
    measured: dict = field(default_factory=dict)  # row error, stability margin, held-out states (build.py)

    kind: ClassVar[str] = "gains"  # the HDF5 `kind` attribute
    modes: ClassVar[tuple[str, ...]] = ("linear",)
    payload_basis = None  # a gains table takes no load (files/summary.py asks)

    robot = property(lambda self: self.provenance.robot)
    source = property(lambda self: self.provenance.source)
    sha256 = property(lambda self: self.provenance.sha256)
    parameters = property(lambda self: self.provenance.parameters)
    locked = property(lambda self: self.provenance.locked)
    gravity_vector = property(lambda self: self.provenance.gravity)
    joints = property(lambda self: self.provenance.joints)
    cstab_version = property(lambda self: self.provenance.cstab_version)

    def __repr__(self) -> str:
        return (f"<cstab gains of {self.robot}: {self.dof} joints, {nodes(self.grid.size)}, "
                f"{self.bytes:,} bytes>")

    @property
    def bytes(self) -> int:
        return int(self.data.nbytes)

    @property
    def read_joints(self) -> list[int]:
        return self.grid.joints

    @property
    def bounded_joints(self) -> list[int]:
        """Joints whose range the table covers (outside it the table clamps): the bounded axes."""
        return [a.joint for a in self.grid.axes if not a.periodic]

    def mode(self, mode: str | None) -> str:
        if mode not in (None, *self.modes):
            raise GainsError(f"mode {mode!r}: a gains table interpolates linearly (its modes: linear)")
        return self.modes[0]

    def gains(self, q, mode: str | None = None) -> np.ndarray:
        """(N, n, 2n) K at joint values q (N, n) or (n,) [rad or m], interpolated multilinearly."""
        self.mode(mode)
        q = np.atleast_2d(np.asarray(q, dtype=float))
        if q.shape[1] != self.dof:
            raise GainsError(f"q has {q.shape[1]} values a state but the table has dof={self.dof} joints")
        n = self.dof
        rows = self.data.reshape(self.grid.size, n * 2 * n)
        out = np.zeros((len(q), n * 2 * n))
        for flat, weight in self.grid.stencil(q, "linear"):
            out += weight[:, None] * rows[flat]
        return out.reshape(len(q), n, 2 * n)

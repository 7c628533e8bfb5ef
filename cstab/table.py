"""The Table: tabulated coefficients over the grid, and torque(q, qd, qdd) from them."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .coefficients import CoefficientSet, memo_entries_per_node
from .errors import OptionError
from .grid import Grid
from .reduce import CONSTANT, PRUNED, TABULATED, DroppedJoint
from .robots import HasJoints, Joint

CHUNK = 8192  # states evaluated at once


class CoefficientTable(HasJoints):
    """What tables and plans share: the coefficient set, the error bound, state checks."""

    def __repr__(self) -> str:  # the arrays would print for pages
        return (f"<cstab {getattr(self, 'kind', 'grid')} of {self.robot}: {self.dof} joints, {self.bytes:,} bytes, "
                f"error bound {float(np.max(self.error_bound)):.3g}>")

    dropped: tuple[DroppedJoint, ...]
    cost: np.ndarray

    @property
    def coefficients(self) -> CoefficientSet:
        return CoefficientSet(self.dof)

    @property
    def ids(self) -> np.ndarray:
        return self.coefficients.ids

    @property
    def error_bound(self) -> np.ndarray:
        """(n,) worst-case torque error of the reduction over the state bounds [N·m or N]."""
        return sum((d.bound for d in self.dropped), np.zeros(self.dof)) + self.cost.sum(axis=0)

    def _states(self, x, name: str) -> np.ndarray:
        """x as (N, n) floats, or a one-line OptionError naming the problem."""
        arr = np.atleast_2d(np.asarray(x, dtype=float))
        if arr.ndim != 2 or arr.shape[1] != self.dof:
            raise OptionError(f"{name} has shape {np.shape(x)} but the table has dof={self.dof} joints")
        if not np.all(np.isfinite(arr)):
            raise OptionError(f"{name} contains NaN or infinity")
        return arr

    def _checked(self, q, qd, qdd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, qd, qdd = (self._states(x, name) for x, name in ((q, "q"), (qd, "qd"), (qdd, "qdd")))
        if not q.shape == qd.shape == qdd.shape:
            raise OptionError(f"{q.shape=}, {qd.shape=} and {qdd.shape=} must be equal")
        return q, qd, qdd


@dataclass(repr=False)
class Table(CoefficientTable):
    """A configuration-space table and everything needed to reproduce and trust it."""

    robot: str
    source: str
    sha256: str
    parameters: dict[str, float]
    locked: dict[str, float]
    gravity: np.ndarray  # (3,) [m/s²]
    joints: tuple[Joint, ...]
    grid: Grid
    reference: np.ndarray  # (n,) value a dropped joint is held at [rad or m]
    status: np.ndarray  # (K,) TABULATED, CONSTANT or PRUNED, canonical coefficient order
    constant: np.ndarray  # (K,) the value of CONSTANT coefficients, NaN elsewhere
    cost: np.ndarray  # (K, n) worst torque error each pruning/freezing adds [N·m or N]
    data: np.ndarray  # grid.shape + (number tabulated,), canonical order
    dropped: tuple[DroppedJoint, ...]
    tolerance: np.ndarray  # (n,) [N·m or N]
    tolerance_spec: str
    cstab_version: str
    certified: dict[str, np.ndarray] = field(default_factory=dict)  # mode -> (n,) derived bound [N·m or N]
    measured: dict[str, list[float]] = field(default_factory=dict)  # mode -> max |error| per joint vs rnea
    _flat: np.ndarray | None = field(default=None, repr=False)

    @property
    def counts(self) -> dict[str, int]:
        return {
            "kept": int((self.status == TABULATED).sum()),
            "constant": int((self.status == CONSTANT).sum()),
            "pruned": int((self.status == PRUNED).sum()),
        }

    @property
    def bytes(self) -> int:
        """Storage of the numbers the table needs: tabulated data plus constants."""
        return int(self.data.nbytes + self.counts["constant"] * self.data.dtype.itemsize)

    def memo_entries(self, sections: int | None = None) -> int:
        """The memo's [n(n+1)(n+2)/2] m^n entries for this robot at m sections per joint."""
        m = sections if sections is not None else max([a.sections for a in self.grid.axes] or [1])
        return memo_entries_per_node(self.dof) * m**self.dof

    def _table_rows(self) -> np.ndarray:
        if self._flat is None:
            self._flat = self.data.reshape(self.grid.size, -1)
        return self._flat

    def coefficient_values(self, q: np.ndarray, interp: str = "linear") -> tuple[np.ndarray, np.ndarray]:
        """(ids, values (N, k)) of the non-pruned coefficients at joint values q (N, n)."""
        q = self._states(q, "q")
        tab = self.status == TABULATED
        const = self.status == CONSTANT
        rows = self._table_rows()
        values = np.zeros((q.shape[0], int(tab.sum())))
        for flat, weight in self.grid.stencil(q, interp):
            values += weight[:, None] * rows[flat]
        const_values = np.broadcast_to(self.constant[const], (q.shape[0], int(const.sum())))
        order = np.concatenate([np.flatnonzero(tab), np.flatnonzero(const)])
        return self.ids[order], np.hstack([values, const_values])

    def torque(self, q, qd, qdd, interp: str = "linear") -> np.ndarray:
        """Torques [N·m or N] at states q, qd, qdd, each (n,) or (N, n), from the table."""
        single = np.ndim(q) == 1
        q, qd, qdd = self._checked(q, qd, qdd)
        out = np.empty_like(q)
        for s in range(0, q.shape[0], CHUNK):
            e = s + CHUNK
            ids, values = self.coefficient_values(q[s:e], interp)
            out[s:e] = self.coefficients.torque(values, ids, qd[s:e], qdd[s:e])
        return out[0] if single else out

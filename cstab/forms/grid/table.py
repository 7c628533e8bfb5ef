"""The Table: coefficients tabulated over a grid of configurations, interpolated in one of three modes."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ...model.coefficients import memo_entries_per_node
from ...reduce.economies import CONSTANT, PRUNED, TABULATED, DroppedJoint
from ..base import Form, Provenance, measured_field
from .axes import INTERPOLATIONS, Grid


@dataclass(repr=False)
class Table(Form):
    """A configuration-space table and everything needed to reproduce and trust it."""

    provenance: Provenance
    grid: Grid
    reference: np.ndarray  # (n,) value a dropped joint is held at [rad or m]
    status: np.ndarray  # (K,) TABULATED, CONSTANT or PRUNED, canonical coefficient order
    constant: np.ndarray  # (K,) the value of CONSTANT coefficients, NaN elsewhere
    cost: np.ndarray  # (K, n) worst torque error each pruning/freezing adds [N·m or N]
    data: np.ndarray  # grid.shape + (number tabulated,), canonical order
    dropped: tuple[DroppedJoint, ...]
    tolerance: np.ndarray  # (n,) [N·m or N]
    tolerance_spec: str
    certified: dict[str, np.ndarray] = field(default_factory=dict)  # mode -> (n,) derived bound [N·m or N]
    measured: dict[str, list[float]] = measured_field()  # mode -> max |error| per joint vs rnea
    coefficient_bounds: dict[str, np.ndarray] = field(default_factory=dict)  # mode -> (K,) per coefficient
    _flat: np.ndarray | None = field(default=None, repr=False)
    _node_max: tuple | None = field(default=None, repr=False)  # (the data it is of, (k,) largest |node value|)

    kind: ClassVar[str] = "grid"
    modes: ClassVar[tuple[str, ...]] = ("linear",) + tuple(m for m in INTERPOLATIONS if m != "linear")
    convex_modes: ClassVar[tuple[str, ...]] = ("nearest", "linear")  # a node's matrix, or non-negative weights of them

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

    @property
    def stored_numbers(self) -> int:
        return int(self.grid.size * self.counts["kept"] + self.counts["constant"])

    @property
    def storage_type(self) -> str:
        return self.data.dtype.name

    @property
    def read_joints(self) -> list[int]:
        return [a.joint for a in self.grid.axes]

    def certified_error(self, mode: str | None = None) -> np.ndarray | None:
        return self.certified.get(self.mode(mode))

    def coefficient_errors(self, mode: str | None = None) -> np.ndarray | None:
        return self.coefficient_bounds.get(self.mode(mode))

    def coefficient_magnitudes(self, mode: str | None = None) -> np.ndarray:
        """(K,) bound of |coefficient| as interpolated in `mode`: the largest |node value| (times the
        Catmull-Rom Lebesgue constant per axis for cubic, whose weights may be negative); the
        constants as they are, pruned ones 0."""
        from .certify import CUBIC_LEBESGUE

        mode = self.mode(mode)
        size = np.zeros(len(self.ids))
        over = CUBIC_LEBESGUE ** len(self.grid.axes) if mode == "cubic" else 1.0
        tab = np.flatnonzero(self.status == TABULATED)
        size[tab] = over * self._largest_node_values(len(tab))
        const = self.status == CONSTANT
        size[const] = np.abs(self.constant[const])
        return size

    def _largest_node_values(self, kept: int) -> np.ndarray:
        """(kept,) the largest |node value| of each tabulated coefficient, found once per data array
        (a derived part's bound asks it per part and mode; M = 16 on UR5 is 600 MB of nodes)."""
        if self._node_max is None or self._node_max[0] is not self.data:
            flat = np.asarray(self.data).reshape(-1, kept) if kept else np.zeros((1, 0))
            # the largest and the least, not |data|: no temporary copy of the nodes
            found = np.maximum(flat.max(axis=0), -flat.min(axis=0)) if flat.size else np.zeros(kept)
            self._node_max = (self.data, found)
        return self._node_max[1]

    def memo_entries(self, sections: int | None = None) -> int:
        """The memo's [n(n+1)(n+2)/2] m^n entries for this robot at m sections per joint."""
        m = sections if sections is not None else max([a.sections for a in self.grid.axes] or [1])
        return memo_entries_per_node(self.dof) * m**self.dof

    def _table_rows(self) -> np.ndarray:
        if self._flat is None:
            self._flat = self.data.reshape(self.grid.size, -1)
        return self._flat

    def coefficient_values(self, q: np.ndarray, mode: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(ids, values (N, k)) of the non-pruned coefficients at joint values q (N, n), a periodic
        joint wrapped as the header wraps it (forms/wrap.py, in float64)."""
        from ..wrap import wrapped

        q = wrapped(self, self._states(q, "q"))
        tab = self.status == TABULATED
        const = self.status == CONSTANT
        rows = self._table_rows()
        values = np.zeros((q.shape[0], int(tab.sum())))
        for flat, weight in self.grid.stencil(q, self.mode(mode)):
            values += weight[:, None] * rows[flat]
        const_values = np.broadcast_to(self.constant[const], (q.shape[0], int(const.sum())))
        order = np.concatenate([np.flatnonzero(tab), np.flatnonzero(const)])
        return self.ids[order], np.hstack([values, const_values])

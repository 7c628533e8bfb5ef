"""The Plan: a table compiled to a torque error target (`cstab build --max-error`), and torque()."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ...model.expansion import Basis, basis_products
from ...reduce.economies import (
    CONSTANT,
    PRUNED,
    TABULATED,
    DroppedJoint,
    coefficient_weights,
    is_exact,
    per_coefficient_cost,
)
from ..base import Form, Provenance
from .storage import STORAGE_BYTES


@dataclass(repr=False)
class Plan(Form):
    """Each coefficient as a sparse sum of basis products over the joints it depends on.

    term t contributes value[t] * prod_j phi_{alpha[term_alpha[t], j]}(q_j) to coefficient
    term_coefficient[t] (canonical order). Values are stored as each coefficient's storage
    type says (int16 with a scale, float16, float32); `value` holds them as read back.
    """

    provenance: Provenance
    bases: tuple[Basis, ...]
    reference: np.ndarray  # (n,) value dropped joints were held at [rad or m]
    alpha: np.ndarray  # (A, r) basis index per axis of each distinct product
    term_coefficient: np.ndarray  # (T,) canonical coefficient index, sorted
    term_alpha: np.ndarray  # (T,) row of alpha
    value: np.ndarray  # (T,) stored values, read back as float64
    storage: list[str]  # (K,) per coefficient: int16, float16, float32, float64 or "" (no term)
    scale: np.ndarray  # (K,) int16 scale (value = stored * scale), 1 elsewhere
    cost: np.ndarray  # (K, n) worst torque error per joint of pruning + rounding [N·m or N]
    dropped: tuple[DroppedJoint, ...]
    tolerance: np.ndarray  # (n,) the error target per joint [N·m or N]
    tolerance_spec: str
    measured: dict[str, list[float]]  # max |error| per joint on seeded states, vs rnea
    _matrix: np.ndarray | None = field(default=None, repr=False)

    kind: ClassVar[str] = "plan"
    modes: ClassVar[tuple[str, ...]] = ("exact",)

    @property
    def status(self) -> np.ndarray:
        """TABULATED (varies), CONSTANT (only the constant term) or PRUNED (no term), per coefficient."""
        out = np.full(len(self.ids), PRUNED)
        constant_row = np.flatnonzero(~self.alpha.any(axis=1)) if len(self.alpha) else np.array([], int)
        for c in np.unique(self.term_coefficient):
            rows = self.term_alpha[self.term_coefficient == c]
            out[c] = CONSTANT if len(rows) == 1 and rows[0] in constant_row else TABULATED
        return out

    @property
    def constant(self) -> np.ndarray:
        out = np.full(len(self.ids), np.nan)
        status = self.status
        for t, c in enumerate(self.term_coefficient):
            if status[c] == CONSTANT:
                out[c] = self.value[t]
        return out

    @property
    def counts(self) -> dict[str, int]:
        status = self.status
        return {"kept": int((status == TABULATED).sum()), "constant": int((status == CONSTANT).sum()),
                "pruned": int((status == PRUNED).sum())}

    @property
    def terms(self) -> int:
        return len(self.value)

    @property
    def bytes(self) -> int:
        """Values in their storage types, a 2-byte product index per term, 2-byte offsets per
        coefficient, one byte per axis of each distinct product, 8 bytes per int16 scale."""
        values = sum(STORAGE_BYTES[self.storage[c]] for c in self.term_coefficient)
        scales = 8 * sum(1 for s in self.storage if s == "int16")
        return int(values + 2 * self.terms + 2 * (len(self.ids) + 1) + self.alpha.size + scales)

    def _values_matrix(self) -> np.ndarray:
        if self._matrix is None:
            m = np.zeros((len(self.alpha), len(self.ids)))
            np.add.at(m, (self.term_alpha, self.term_coefficient), self.value)
            self._matrix = m
        return self._matrix

    @property
    def stored_numbers(self) -> int:
        return int(self.terms + self.counts["constant"])

    @property
    def storage_type(self) -> str:
        kinds = sorted({s for s in self.storage if s})
        return kinds[0] if len(kinds) == 1 else ("mixed" if kinds else "float32")

    @property
    def read_joints(self) -> list[int]:
        return sorted({k for b in self.bases for k in b.joints})

    def certified_error(self, mode: str | None = None) -> np.ndarray | None:
        """The plan's bound is derived wherever every dropped joint's bound is (always, since
        dropped joints are bounded by their exact expansion)."""
        self.mode(mode)
        return self.error_bound if all(is_exact(d) for d in self.dropped) else None

    def coefficient_errors(self, mode: str | None = None) -> np.ndarray | None:
        """(K,) each coefficient's pruned terms and storage rounding, from its torque cost."""
        if self.certified_error(mode) is None:
            return None
        return per_coefficient_cost(self.cost, coefficient_weights(self))

    def coefficient_magnitudes(self, mode: str | None = None) -> np.ndarray:
        """(K,) bound of |coefficient|: the sum of its terms' |values| (every basis product is at most 1
        in magnitude: sines, cosines and Chebyshev polynomials of a clamped argument)."""
        size = np.zeros(len(self.ids))
        np.add.at(size, self.term_coefficient, np.abs(self.value))
        return size

    def coefficient_values(self, q: np.ndarray, mode: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(ids, values (N, K)): every coefficient at joint values q (N, n) [rad or m], exactly
        as the plan's sums of basis products give them, a periodic joint wrapped as the header wraps
        it (forms/wrap.py, in float64)."""
        from ..wrap import wrapped

        self.mode(mode)
        q = wrapped(self, self._states(q, "q"))
        return self.ids, basis_products(list(self.bases), self.alpha, q) @ self._values_matrix()

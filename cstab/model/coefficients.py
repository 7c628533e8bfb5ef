"""Names and algebra of the memo's coefficients G_i, I_ij (i<=j) and C_ijk (j<=k)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

G, I, C = 0, 1, 2
KIND_NAMES = ("G", "I", "C")

# The model's parts (torque, gravity, mass matrix, Coriolis vector and Christoffel matrix) are
# defined once in forms/parts.py; CoefficientSet.part computes the primitive ones from coefficients.


def pairs(n: int) -> list[tuple[int, int]]:
    """Velocity pairs (j, k), j <= k, in the order C coefficients use."""
    return [(j, k) for j in range(n) for k in range(j, n)]


@dataclass(frozen=True)
class CoefficientSet:
    """All coefficients of an n-joint robot in canonical order, and how they make torques.

    tau_i = G_i + sum_j I_ij qdd_j + sum_{j<=k} C_ijk qd_j qd_k, with I symmetric and
    only I_ij for i <= j stored. A feature vector f(qd, qdd) = [1, qdd, qd_j qd_k]
    turns coefficient values into torques through "terms" (coefficient, row, feature).
    """

    n: int

    @property
    def ids(self) -> np.ndarray:
        """(K, 4) int array: kind, i, j, k (-1 where unused), canonical order."""
        return _ids(self.n)

    @property
    def size(self) -> int:
        return len(self.ids)

    @property
    def n_features(self) -> int:
        return 1 + self.n + self.n * (self.n + 1) // 2

    def feature_index(self, kind: int, j: int, k: int) -> int:
        """Index in f of the multiplier of a coefficient of this kind."""
        if kind == G:
            return 0
        if kind == I:
            return 1 + j
        return 1 + self.n + _pair_index(self.n)[(j, k)]

    def features(self, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """(N, F) multipliers for states qd, qdd of shape (N, n)."""
        j, k = np.array(pairs(self.n)).T
        ones = np.ones((qd.shape[0], 1))
        return np.hstack([ones, qdd, qd[:, j] * qd[:, k]])

    def feature_bounds(self, velocity: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
        """(F,) largest |f| over |qd| <= velocity, |qdd| <= acceleration."""
        return np.abs(self.features(velocity[None, :], acceleration[None, :])[0])

    def terms(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(coefficient position, torque row, feature) of each term of coefficients `ids`."""
        kind, i, j, k = np.asarray(ids, dtype=np.int64).reshape(-1, 4).T
        n = self.n
        pair = np.maximum(j, 0) * n - np.maximum(j, 0) * (np.maximum(j, 0) - 1) // 2 + (k - np.maximum(j, 0))
        first = np.where(kind == G, 0, np.where(kind == I, 1 + j, 1 + n + pair))
        twin = (kind == I) & (i != j)  # the symmetric twin I_ji = I_ij, right after its coefficient
        pos = np.repeat(np.arange(len(kind)), 1 + twin)
        second = np.cumsum(1 + twin) - 1  # where each twin goes
        rows, feats = i[pos].copy(), first[pos].copy()
        rows[second[twin]], feats[second[twin]] = j[twin], 1 + i[twin]
        return pos.astype(int), rows.astype(int), feats.astype(int)

    def torque(self, values: np.ndarray, ids: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """(N, n) torques [N·m or N] from coefficient values (N, len(ids)) at states (N, n)."""
        pos, rows, feats = self.terms(ids)
        prod = values[:, pos] * self.features(qd, qdd)[:, feats]
        out = np.zeros((values.shape[0], self.n))
        for r in range(self.n):
            sel = rows == r
            if sel.any():
                out[:, r] = prod[:, sel].sum(axis=1)
        return out

    def gravity(self, values: np.ndarray, ids: np.ndarray) -> np.ndarray:
        """(N, n) G(q) [N·m or N] from coefficient values (N, len(ids))."""
        out = np.zeros((values.shape[0], self.n))
        for p, (kind, i, _, _) in enumerate(np.asarray(ids).reshape(-1, 4).tolist()):
            if kind == G:
                out[:, i] += values[:, p]
        return out

    def mass_matrix(self, values: np.ndarray, ids: np.ndarray) -> np.ndarray:
        """(N, n, n) M(q), symmetric, from coefficient values (N, len(ids))."""
        out = np.zeros((values.shape[0], self.n, self.n))
        for p, (kind, i, j, _) in enumerate(np.asarray(ids).reshape(-1, 4).tolist()):
            if kind == I:
                out[:, i, j] = values[:, p]
                out[:, j, i] = values[:, p]
        return out

    def coriolis(self, values: np.ndarray, ids: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """(N, n) c_i = sum_{j<=k} C_ijk qd_j qd_k [N·m or N] at velocities qd (N, n)."""
        out = np.zeros((values.shape[0], self.n))
        for p, (kind, i, j, k) in enumerate(np.asarray(ids).reshape(-1, 4).tolist()):
            if kind == C:
                out[:, i] += values[:, p] * (qd[:, j] * qd[:, k])
        return out

    def coriolis_matrix(self, values: np.ndarray, ids: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """(N, n, n) the Christoffel matrix C_ij = sum_k Gamma_ijk qd_k at velocities qd (N, n)."""
        out = np.zeros((values.shape[0], self.n, self.n))
        for p, (kind, i, j, k) in enumerate(np.asarray(ids).reshape(-1, 4).tolist()):
            if kind != C:
                continue
            if j == k:
                out[:, i, j] += values[:, p] * qd[:, j]
            else:
                out[:, i, j] += 0.5 * values[:, p] * qd[:, k]
                out[:, i, k] += 0.5 * values[:, p] * qd[:, j]
        return out

    def part(self, part: str, values: np.ndarray, ids: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """A part (forms/parts.py) but the torque from coefficient values (N, len(ids)) at velocities
        qd (N, n) (which gravity and the mass matrix do not read): its method of this class."""
        if part in ("gravity", "mass_matrix"):
            return getattr(self, part)(values, ids)
        return getattr(self, part)(values, ids, qd)

    def contribution_bounds(self, ids: np.ndarray, magnitude: np.ndarray, fbound: np.ndarray) -> np.ndarray:
        """(len(ids), n) worst-case torque per joint of coefficients of size `magnitude`."""
        pos, rows, feats = self.terms(ids)
        out = np.zeros((len(np.asarray(ids).reshape(-1, 4)), self.n))
        np.add.at(out, (pos, rows), np.asarray(magnitude)[pos] * fbound[feats])
        return out

    def name(self, kind: int, i: int, j: int, k: int) -> str:
        """Human-readable name, 1-based like the memo: G2, I12, C123."""
        idx = [i, j, k][: kind + 1]
        return KIND_NAMES[kind] + "".join(str(x + 1) for x in idx) if self.n < 10 else (
            KIND_NAMES[kind] + "_" + "_".join(str(x + 1) for x in idx)
        )


@cache
def _ids(n: int) -> np.ndarray:
    rows = [(G, i, -1, -1) for i in range(n)]
    rows += [(I, i, j, -1) for i in range(n) for j in range(i, n)]
    rows += [(C, i, j, k) for i in range(n) for j, k in pairs(n)]
    out = np.array(rows, dtype=np.int64).reshape(-1, 4)
    out.flags.writeable = False
    return out


@cache
def _pair_index(n: int) -> dict[tuple[int, int], int]:
    return {p: idx for idx, p in enumerate(pairs(n))}


MEMO_SECTIONS = 16  # the memo's m, sections per joint, in its storage estimates (figure 7)


def memo_entries_per_node(n: int) -> int:
    """The memo's count of coefficients per table entry: n(n+1)(n+2)/2."""
    return n * (n + 1) * (n + 2) // 2


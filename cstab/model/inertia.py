"""The nearest physically consistent rotational inertia (`--repair-inertia`).

A rigid body's inertia about its centre of mass has principal moments λ = (λ1, λ2, λ3) [kg·m²]
that are sums of its second moments of mass s_i = ∫ x_i² dm ≥ 0 along the principal axes:
λ1 = s2 + s3, λ2 = s1 + s3, λ3 = s1 + s2. Such λ are exactly those that satisfy the triangle
inequalities λ_a ≤ λ_b + λ_c (and so are ≥ 0); a URDF's moments often break them by a little.

`nearest_consistent(inertia)` is the repaired inertia, defined as follows. Keep the mass, the
centre of mass and the principal axes; replace λ by the point λ' of the consistent set, shrunk by
a margin so that it is strictly consistent,

    K = { (s2 + s3, s1 + s3, s1 + s2) : every s_i ≥ δ },   δ = MARGIN · max_i |λ_i|,

nearest to λ in the least-squares sense: λ' minimises |λ' − λ|₂ over K. Since K is convex,
closed and symmetric under permuting the moments, this is also the Frobenius-nearest symmetric
matrix to the inertia among all inertias with moments in K (the nearest point of a
permutation-invariant set of spectra keeps the eigenvectors), so "nearest" does not depend on
the choice of axes. Every s_i' ≥ δ > 0: the result is positive definite and, with a positive
mass, its body's pseudo-inertia is positive definite (strictly consistent). A consistent inertia whose s_i are
all ≥ δ is returned unchanged.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

MARGIN = 1e-6  # δ as a share of the largest moment: far above rounding (1e-16), so strictness survives it
TO_MOMENTS = np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]])  # λ = TO_MOMENTS @ s


@dataclass(frozen=True)
class Repair:
    """One link's repaired inertia: the principal moments before and after [kg·m²] (in the same
    principal axes, ascending before), and the repaired 3×3 inertia in the URDF's frame."""

    link: str
    before: tuple[float, float, float]
    after: tuple[float, float, float]
    inertia: np.ndarray

    @property
    def relative_change(self) -> float:
        """|λ' − λ|₂ / |λ|₂: the change relative to the moments' size (the Frobenius norm of the
        change of the matrix over that of the matrix)."""
        before, after = np.array(self.before), np.array(self.after)
        return float(np.linalg.norm(after - before) / max(float(np.linalg.norm(before)), 1e-300))

    def describe(self) -> str:
        """One line: link, old and new principal moments, relative change."""
        def moments(values) -> str:
            return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"

        return (f"link {self.link}: principal moments {moments(self.before)} -> {moments(self.after)} [kg·m²] "
                f"(a change of {self.relative_change:.2%})")


def margin_of(moments: np.ndarray, margin: float = MARGIN) -> float:
    """δ [kg·m²]: `margin` times the largest |λ_i| (a float's smallest normal number if all are 0)."""
    return max(margin * float(np.abs(np.asarray(moments, dtype=float)).max()), np.finfo(float).tiny)


def second_moments(moments: np.ndarray) -> np.ndarray:
    """s = (λ2 + λ3 − λ1, λ1 + λ3 − λ2, λ1 + λ2 − λ3) / 2: the second moments of mass [kg·m²]
    principal moments λ imply (negative where a triangle inequality is broken)."""
    return np.linalg.solve(TO_MOMENTS, np.asarray(moments, dtype=float))


def project_moments(moments: np.ndarray, margin: float = MARGIN) -> np.ndarray:
    """λ' in K (module docstring) nearest to `moments` in the least-squares sense.

    min |A s − λ|² subject to s ≥ δ (A = TO_MOMENTS, invertible) is a convex quadratic program in
    three variables: its solution fixes some s_i at δ and is the unconstrained least-squares
    solution in the others, so every choice of the fixed set is solved and the best feasible kept."""
    moments = np.asarray(moments, dtype=float)
    delta = margin_of(moments, margin)
    best, best_cost = None, np.inf
    for size in range(4):
        for fixed in itertools.combinations(range(3), size):
            free = [i for i in range(3) if i not in fixed]
            s = np.full(3, delta)
            if free:
                rest = moments - TO_MOMENTS[:, list(fixed)] @ s[list(fixed)]
                s[free] = np.linalg.lstsq(TO_MOMENTS[:, free], rest, rcond=None)[0]
            if np.any(s < delta * (1 - 1e-12)):
                continue
            cost = float(np.sum((TO_MOMENTS @ s - moments) ** 2))
            if cost < best_cost:
                best, best_cost = np.maximum(s, delta), cost
    return TO_MOMENTS @ best


def nearest_consistent(inertia: np.ndarray, margin: float = MARGIN) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(repaired inertia, principal moments before (ascending), after, in the same axes) of the
    symmetric part of a 3×3 `inertia` [kg·m²] about the centre of mass: see the module docstring.
    An inertia already strictly consistent (every s_i ≥ δ) comes back as it is."""
    inertia = 0.5 * (np.asarray(inertia, dtype=float) + np.asarray(inertia, dtype=float).T)
    moments, axes = np.linalg.eigh(inertia)
    if np.all(second_moments(moments) >= margin_of(moments, margin)):
        return inertia, moments, moments
    after = project_moments(moments, margin)
    repaired = axes @ np.diag(after) @ axes.T
    return 0.5 * (repaired + repaired.T), moments, after

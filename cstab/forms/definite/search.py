"""A derived lower bound of the mass matrix's smallest eigenvalue over the whole range [kg·m² or kg].

The exact M(q). Each coefficient I_ij is an exact trigonometric (Chebyshev, for prismatic joints)
polynomial in q (model.expansion, reduce.derived.robot_expansion): M_ij(q) = sum_a A_a prod_k
phi_{a_k}(q_k) with |phi| <= 1. Terms on joints M barely depends on (the base joint, in an exact
expansion only the fit's noise) are not branched on: their sum of |A_a|, with what the fit set to
0 (`zeroed`), is a constant radius r_ij of what M may differ from the part that is.

A cell. Over a box c +- h of the joints M depends on, Taylor's theorem with the remainder bounded
by the polynomial's second derivatives (|d^2 phi| <= derivative_factor: k^2, k l for cos kq, sin lq,
Markov's inequality for T_k) gives, for every q in it,

    M(q) = M(c) + sum_k d_k dM/dq_k(c) + E,   |d_k| <= h_k,
    |E_ij| <= 1/2 sum_kl D_ijkl h_k h_l + r_ij,   D_ijkl = sum_a |A_a| |d^2 phi_a / dq_k dq_l|max.

With V the eigenvectors of M(c) (any nonsingular V: the computed ones), y = V^-1 x and z = |y|:

    x^T M(q) x = y^T (V^T M(c) V) y + y^T V^T (M(q) - M(c)) V y >= z^T Z z,
    Z = diag(G) - |offdiag(G)| - sum_k h_k |V^T dM/dq_k(c) V| - |V|^T |E| |V|,   G = V^T M(c) V,

and |x|^2 = y^T V^T V y <= (1 + delta) |y|^2, delta >= ||V^T V - I||_2, so lambda_min(M(q)) >=
mu / (1 + delta) (mu / (1 - delta) if mu < 0) for any mu <= lambda_min(Z). Z is a symmetric
Z-matrix: Z = s I - N with N >= 0 entrywise, and lambda_min(Z) = s - rho(N) >= s - max_i (N w)_i /
w_i for every positive w (Collatz-Wielandt); w is |Z's computed eigenvector|, which makes it
nearly tight. The first-order term is the signed derivative in the eigenbasis, so at the minimiser
of lambda_min the bound converges quadratically as cells shrink (the eigenvector's own change
enters only through the couplings to the other eigenvalues).

A second certificate per cell keeps the second-order terms signed: M(q) = M(c) + sum_k G_k d_k +
sum_{k<=l} Q_kl d_k d_l + R, each factor of a term expanded to its second order at c with a
third-order remainder (the third derivative bounded by derivative_factor); Z takes off
h_k h_l |V^T Q_kl V| for k < l and h_k^2 |V^T Q_kk V| off the diagonal, but on the diagonal only
what is negative (d_k^2 >= 0). A cell's bound is the larger of the two (at UR5's minimiser,
half-widths 0.2 rad: 0.015784 against the first-order 0.015274 of lambda_min 0.015825; rod3's
search stops after 879 cells, not 1,367, each cell some 2.4 times the first certificate's work).

Rounding outward: every floating-point value the bound is formed from is taken off by a bound of
its rounding error (gamma_m = m u / (1 - m u) of the magnitudes it sums, u = 2^-53, with m the
number of terms and a factor 2 to spare), and the bound lowered by a further 64 n u of Z's
largest magnitude for the rounding of forming Z, s and N w.

The search. Branch and bound over the box: the cell with the lowest bound is split in two along
the joint whose half-width moves it most, until every cell's bound is within TIGHTNESS of the
smallest eigenvalue computed at a cell centre (an upper bound of the minimum, which only the
stopping rule reads), or a cell or time budget runs out. The bound is the least over the cells:
sound at any stop, only looser. A box wider than one turn on a revolute joint is one turn.

A form's bound. lambda_min(M_form(q)) >= lambda_min(M(q)) - ||M_form(q) - M(q)||_2 (Weyl), and for
the symmetric difference ||.||_2 <= its largest row sum, the per-row bound the forms derive
(Form.certified_parts(mode)["mass_matrix"]).

The pivots' bound (pivots.py, pivot_search) proves M - mu I > 0 level by level from the tip with
the tip-first Schur pivots, each over the joints beyond its own: share 0.8 of the least eigenvalue
seen on every robot it finishes (rod3, random chains of 4 and 5 joints), but a 6-joint arm's base
pivot takes some 10^5 cells (UR5: about a minute here), so a build runs it only where
floor.PIVOT_SECONDS says (0: not at all); floor.robot_floor is the bound a build takes.

A chain's bound (chain_floor) needs no search: from the tip-first factorisation M = L^T D L, its
pivots at least each link's own inertia about its joint and L's entries bounded by Cauchy-Schwarz;
positive for every serial chain, far looser than a converged search (UR5: 5.29e-08 of 0.0158
kg·m²), the one trees and chains with a prismatic joint whose M depends on more joints than a
search of seconds can take have (a chain of revolute joints has articulated.py's, nearly tight).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ...model.coefficients import CoefficientSet, I
from ...model.expansion import Basis, derivative_factor

TIGHTNESS = 0.1  # stop when every cell's bound is within this share of the smallest centre eigenvalue
MAX_CELLS = 60_000  # cells evaluated at most (each a few n x n products)
MAX_SECONDS = 3.0  # wall time at most [s]: a larger robot gets a looser bound, not minutes
BATCH = 256  # cells split at once
IGNORED = 1e-7  # a joint whose terms sum to less than this share of the smallest diagonal entry is not branched on
UNIT = 2.0**-53


@dataclass(frozen=True)
class Floor:
    """The derived lower bound of lambda_min(M(q)) of the exact model over the box [kg·m² or kg],
    with what its search saw: the smallest eigenvalue computed at a cell centre (`sampled`, an
    upper bound of the minimum), the cells evaluated, the joints branched on, and whether every
    cell met TIGHTNESS before a budget ran out."""

    bound: float
    sampled: float
    cells: int
    joints: tuple[int, ...]
    converged: bool
    seconds: float


def exact_floor(robot, dyn, max_cells: int = MAX_CELLS, max_seconds: float = MAX_SECONDS) -> Floor | None:
    """The Floor of `robot`'s exact mass matrix over its joint ranges (dyn: its model.dynamics.Dynamics),
    or None where its coefficients have no exact expansion (model.expansion)."""
    found = search_model(robot, dyn)
    if found is None:
        return None
    model, chosen = found
    start = time.perf_counter()
    lower, upper = _box(robot, chosen)
    d = len(chosen)
    centres = ((lower + upper) / 2)[None, :]
    halves = ((upper - lower) / 2)[None, :]
    bound, sampled, score = model.cells(centres, halves)
    evaluated = 1
    best = float(sampled.min())
    while True:
        goal = (1 - TIGHTNESS) * best if best > 0 else best
        open_ = np.flatnonzero(bound < goal)
        if not len(open_) or d == 0 or evaluated >= max_cells or time.perf_counter() - start > max_seconds:
            break
        pick = open_[np.argsort(bound[open_])[:BATCH]]
        axis = np.argmax(score[pick], axis=1)
        c, h = centres[pick], halves[pick].copy()
        h[np.arange(len(pick)), axis] /= 2
        step = np.zeros_like(h)
        step[np.arange(len(pick)), axis] = h[np.arange(len(pick)), axis]
        children_c, children_h = np.vstack([c - step, c + step]), np.vstack([h, h])
        b, s, sc = model.cells(children_c, children_h)
        evaluated += len(children_c)
        best = min(best, float(s.min()))
        others = np.setdiff1d(np.arange(len(bound)), pick)
        centres, halves = np.vstack([centres[others], children_c]), np.vstack([halves[others], children_h])
        bound, score = np.concatenate([bound[others], b]), np.vstack([score[others], sc])
    low = float(bound.min())
    converged = bool(low >= ((1 - TIGHTNESS) * best if best > 0 else best))
    return Floor(low, best, evaluated, tuple(sorted({j for b in chosen for j in b.joints})), converged, time.perf_counter() - start)


def search_model(robot, dyn, chains: bool = True):
    """(the cells' model, the bases it branches on) of `robot`'s exact M, or None where there is no
    exact expansion: a term on a joint M barely depends on goes to the constant radius r_ij.
    `chains`: cumulative angles along parallel chains (fewest terms), or each axis one joint's angle
    (the blocks beyond a joint then depend on the joints beyond it alone: pivots.py)."""
    found = expansion(robot, dyn, chains)
    if found is None:
        return None
    bases, alpha, coef, zeroed = found
    n = robot.dof
    ids = CoefficientSet(n).ids
    columns = np.flatnonzero(ids[:, 0] == I)
    rows_i, rows_j = ids[columns, 1], ids[columns, 2]
    A = coef[:, columns]  # (T, E) the exact expansion of each I_ij
    magnitude = np.abs(A)
    constant = ~alpha.any(axis=1) if len(alpha) else np.zeros(0, bool)
    diagonal = rows_i == rows_j
    scale = float(np.abs(A[constant][:, diagonal]).sum(axis=0).min()) if constant.any() else 0.0
    used = [a for a in range(len(bases)) if magnitude[alpha[:, a] != 0].sum() > IGNORED * max(scale, 1e-300)]
    rest = np.ones(len(alpha), bool) if not len(alpha) else ~alpha[:, [a for a in range(len(bases)) if a not in used]].any(axis=1)
    residual = magnitude[~rest].sum(axis=0) + np.abs(zeroed[columns])  # (E,) what is not branched on
    keep = rest & magnitude.any(axis=1)
    A, magnitude, alpha = A[keep], magnitude[keep], alpha[keep][:, used]
    chosen = [bases[a] for a in used]
    model = _Model(chosen, alpha, A, magnitude, residual, n, rows_i, rows_j)
    return model, chosen


def expansion(robot, dyn, chains: bool = True):
    """(bases, alpha, coef, zeroed) of every coefficient over the joints the dynamics may depend on,
    with cumulative angles along parallel chains (in which the mass matrix has the fewest terms),
    or None (model.expansion.exact_fit)."""
    from ...errors import ModelError
    from ...model.expansion import exact_fit, multi_indices
    from ...reduce.economies import (
        coefficient_weights,
        reference_values,
        structural_independence,
    )

    joints = [j for j in range(robot.dof) if j not in structural_independence(robot)]
    reference = reference_values(robot)
    peak = np.abs(dyn.evaluate(reference[None, :])).max() + 1e-300
    try:
        bases, coef, zeroed = exact_fit(dyn, robot, joints, reference, coefficient_weights(robot),
                                        np.full(robot.dof, 1e-9 * peak), seed=0, chains=chains)
    except ModelError:
        return None
    return bases, multi_indices(bases), coef, zeroed


def chain_floor(robot) -> float | None:
    """A lower bound of lambda_min(M(q)) over every q of a serial chain [kg·m² or kg], from its link
    inertias and lengths alone (no search: positive for every chain whose links each have inertia
    about their own joint's axis, however loose); None for a tree, a link without it or an unbounded
    prismatic joint between two links.

    The tip-first factorisation M = L^T D L (L unit lower triangular) has for pivots D_k = S_k^T I^A_k S_k,
    the articulated inertia of links k..n about joint k with the joints beyond it free, which is at
    least link k's own delta_k = S_k^T I_k S_k (the articulated contributions are positive
    semi-definite), and L_kj = S_k^T I^A_k T_j / D_k with T_j joint j's axis seen from link k, so by
    Cauchy-Schwarz on I^A_k <= I^C_k (the composite inertia of links k..n)
    |L_kj| <= sqrt(T_j^T I^C_k T_j / delta_k) <= l_kj = sqrt(sum_{l >= k} (m_l r_lj^2 + lambda_max(I_l,com)) / delta_k),
    r_lj an upper bound of the distance of link l's centre of mass from joint j's axis (the lengths
    of the placements between them, with the prismatic travel); m_l for a prismatic joint j. Then
    |L^-1| <= sum_p l^p entrywise (L = I + N, N nilpotent), and
    lambda_min(M) = 1 / ||L^-1 D^-1/2||_2^2 >= 1 / ||P diag(delta)^-1/2||_F^2,  P = sum_{p < n} l^p,
    every step rounded outward (a relative 2^-40 on what is summed or multiplied, ample for n^2 terms)."""
    import pinocchio as pin

    model = robot.model
    n = model.nv
    if model.njoints - 1 != n or any(model.parents[i] != i - 1 for i in range(1, model.njoints)):
        return None
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    axes = [np.asarray(pin.getJointJacobian(model, data, i, pin.LOCAL)).reshape(6, n)[:, model.joints[i].idx_v]
            for i in range(1, n + 1)]  # each joint's axis in its own frame (a 1-joint Jacobian comes as a vector)
    links = [model.inertias[i] for i in range(1, n + 1)]
    # S^T I S less a bound of its rounding: 36 products of the 6 x 6 spatial inertia, which may cancel
    delta = np.array([a @ link.matrix() @ a - 64 * UNIT * (np.abs(a) @ np.abs(link.matrix()) @ np.abs(a))
                      for a, link in zip(axes, links)]) * (1 - 2.0**-40)
    prismatic = [not np.any(a[3:]) for a in axes]
    travel = [max(abs(j.lower), abs(j.upper)) if p else 0.0 for j, p in zip(robot.joints, prismatic)]
    if np.any(~(delta > 0)) or not np.all(np.isfinite(travel)):
        return None
    length = [float(np.linalg.norm(model.jointPlacements[i].translation)) + travel[i - 1] for i in range(1, n + 1)]
    ell = np.zeros((n, n))
    up = 1 + 2.0**-40
    for k in range(n):
        for j in range(k):
            c = 0.0
            for m in range(k, n):
                if prismatic[j]:
                    c += links[m].mass
                    continue
                r = (sum(length[j + 1 : m + 1]) + float(np.linalg.norm(links[m].lever))) * up
                c += links[m].mass * r * r + float(np.linalg.eigvalsh(links[m].inertia).max()) + 2.0**-40 * np.abs(
                    links[m].inertia).sum()
            ell[k, j] = math.sqrt(c * up / delta[k]) * up
    total, term = np.eye(n), np.eye(n)
    for _ in range(n - 1):
        term = term @ ell * up
        total = total + term
    frobenius = float(((total * up) ** 2 / delta[None, :]).sum()) * up
    return (1.0 / frobenius) * (1 - 2.0**-40)


def form_floor(exact: float | None, mass_matrix_rows: np.ndarray | None) -> float | None:
    """lambda_min(M_form) >= lambda_min(M) - ||M_form - M||_2 >= exact - the largest row bound
    (Weyl; the symmetric difference's 2-norm is at most its largest absolute row sum), rounded
    down; None where either is unknown."""
    if exact is None or mass_matrix_rows is None:
        return None
    worst = float(np.max(mass_matrix_rows, initial=0.0))
    value = exact - worst
    return value - 4 * UNIT * (abs(exact) + worst)


def _box(robot, bases: list[Basis]) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of each branched axis, a joint's angle or a sum of them along a chain: the sum of
    their ranges (a box that holds every configuration's), at most one turn on a trigonometric axis."""
    lower, upper = [], []
    for b in bases:
        lo = float(sum(robot.joints[j].lower for j in b.joints))
        hi = float(sum(robot.joints[j].upper for j in b.joints))
        if b.kind == "trig" and (not (np.isfinite(lo) and np.isfinite(hi)) or hi - lo > 2 * math.pi):
            lo = lo if np.isfinite(lo) else -math.pi
            hi = lo + 2 * math.pi
        lower.append(lo)
        upper.append(hi)
    return np.array(lower), np.array(upper)


def _derivatives(basis: Basis, x: np.ndarray) -> np.ndarray:
    """(N, size) d phi_k / dq at positions x (N,): the trig basis' -k sin kx, k cos kx; T_k' = k U_{k-1}
    times du/dq for a Chebyshev one."""
    if basis.kind == "trig":
        cols = [np.zeros_like(x)]
        for k in range(1, basis.degree + 1):
            cols += [-k * np.sin(k * x), k * np.cos(k * x)]
        return np.stack(cols, axis=1)
    u = np.clip((2 * x - basis.lower - basis.upper) / (basis.upper - basis.lower), -1.0, 1.0)
    second = [np.ones_like(u), 2 * u]  # U_0, U_1, ...
    for _ in range(2, basis.size):
        second.append(2 * u * second[-1] - second[-2])
    cols = [np.zeros_like(u)] + [k * second[k - 1] for k in range(1, basis.size)]
    return np.stack(cols[: basis.size], axis=1) * (2.0 / (basis.upper - basis.lower))


class _Model:
    """The exact M's branched part at cell centres, its gradient, and each cell's bound."""

    def __init__(self, bases, alpha, A, magnitude, residual, n, rows_i, rows_j):
        self.bases, self.alpha, self.A, self.n = bases, alpha, A, n
        self.rows_i, self.rows_j = rows_i, rows_j
        d, terms = len(bases), len(A)
        first = [derivative_factor(b, 1)[alpha[:, k]] for k, b in enumerate(bases)]
        second = [derivative_factor(b, 2)[alpha[:, k]] for k, b in enumerate(bases)]
        curvature = np.empty((d, d, A.shape[1]))  # D_ijkl per entry: sum_a |A_a| max |d^2 phi_a / dq_k dq_l|
        for k in range(d):
            for m in range(d):
                factor = second[k] if k == m else first[k] * first[m]
                curvature[k, m] = factor @ magnitude
        self.curvature, self.second, self.magnitude = curvature, second, magnitude
        self.third = [derivative_factor(b, 3)[alpha[:, k]] for k, b in enumerate(bases)]
        self.gamma = 2 * (terms + 2 * d + 8) * UNIT  # the sums over terms, each a product of d basis values
        self.value_error = self.gamma * magnitude.sum(axis=0)  # (E,)
        self.slope_error = np.array([self.gamma * (f @ magnitude) for f in first]).reshape(d, A.shape[1])  # (d, E)
        self.residual = residual * (1 + 4 * UNIT)

    def _matrix(self, values: np.ndarray) -> np.ndarray:
        out = np.zeros(values.shape[:-1] + (self.n, self.n))
        out[..., self.rows_i, self.rows_j] = values
        out[..., self.rows_j, self.rows_i] = values
        return out

    def evaluate(self, c: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M (N, E), dM/dq (d, N, E), remainder (N, E)) of the branched part at centres c (N, d) of
        cells of half-widths h: with phi_k(c_k + t) = a_k + b_k t + r_k, |r_k| <= rho_k = 1/2 max|phi_k''| h_k^2,
        a product's change beyond its first-order term is at most prod(|a| + |b| h + rho) - prod |a|
        - sum_k |b_k| h_k prod_{l != k} |a_l| (the terms of the expanded product that are neither)."""
        N, d = len(c), len(self.bases)
        values = [b.values(c[:, k])[:, self.alpha[:, k]] for k, b in enumerate(self.bases)]
        slopes = [_derivatives(b, c[:, k])[:, self.alpha[:, k]] for k, b in enumerate(self.bases)]
        before = [np.ones((N, len(self.A)))]
        for k in range(d):
            before.append(before[-1] * values[k])
        after = np.ones((N, len(self.A)))
        grads = [None] * d
        linear = np.zeros((N, len(self.A)))
        for k in reversed(range(d)):
            grads[k] = (before[k] * slopes[k] * after) @ self.A
            linear += np.abs(before[k] * after) * np.abs(slopes[k]) * h[:, k, None]
            after = after * values[k]
        whole = np.ones((N, len(self.A)))
        for k in range(d):
            whole = whole * (np.abs(values[k]) + np.abs(slopes[k]) * h[:, k, None] + 0.5 * self.second[k] * h[:, k, None] ** 2)
        beyond = np.maximum(whole - np.abs(before[-1]) - linear, 0.0) + 4 * (d + 2) * UNIT * whole
        return before[-1] @ self.A, np.array(grads).reshape(d, N, self.A.shape[1]), beyond @ self.magnitude

    def first_order(self, c: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(bound (N,), eigenvalue at the centre (N,), split score (N, d)) of cells c +- h (N, d)."""
        n, d = self.n, len(self.bases)
        values, grads, beyond = self.evaluate(c, h)
        m = self._matrix(values)
        eigenvalues, V = np.linalg.eigh(m)
        absV = np.abs(V)
        gamma = 2 * (2 * n + 4) * UNIT  # a product V^T A V of n x n matrices
        T = lambda a: np.swapaxes(a, -1, -2)
        spread = lambda a: T(absV) @ a @ absV
        g = T(V) @ m @ V
        err_g = gamma * spread(np.abs(m)) + spread(self._matrix(np.broadcast_to(self.value_error, values.shape)))
        # the remainder, the residual and the centre's and gradient's rounding, entry by entry
        remainder = np.minimum(beyond, 0.5 * np.einsum("klE,Nk,Nl->NE", self.curvature, h, h)) + self.residual \
            + h @ self.slope_error
        z = -spread(self._matrix(remainder)) - err_g
        parts = []  # each joint's share of what is taken off Z: its first-order term and its remainder
        for k in range(d):
            gk = self._matrix(grads[k])
            first = np.abs(T(V) @ gk @ V) + gamma * spread(np.abs(gk))
            z -= h[:, k, None, None] * first
            own = 0.5 * np.einsum("lE,N,Nl->NE", self.curvature[k], h[:, k], h)
            parts.append(h[:, k, None, None] * first + spread(self._matrix(own)))
        diag = np.arange(n)
        off = np.abs(g)
        off[:, diag, diag] = 0.0
        z -= off
        z[:, diag, diag] += g[:, diag, diag]
        bound, w = _collatz_wielandt(z)
        # how much each joint's share lowers lambda_min(Z), to first order: w^T P_k w, w its lowest eigenvector
        score = np.stack([np.einsum("Ni,Nij,Nj->N", w, p, w) for p in parts] or [np.zeros(len(c))], axis=1)[:, :d]
        defect = np.abs(T(V) @ V - np.eye(n)).sum(axis=2).max(axis=1) + gamma * (T(absV) @ absV).sum(axis=2).max(axis=1)
        bound = np.where(bound >= 0, bound / (1 + defect), bound / np.maximum(1 - defect, 1e-300))
        bound = np.where(defect < 0.5, bound, -np.inf)
        return bound, eigenvalues[:, 0], score

    def _second_derivatives(self, basis, x):
        """(N, size) d^2 phi_k / dq^2 at positions x (N,): -k^2 cos kx, -k^2 sin kx; for a Chebyshev
        basis T_k'' = k ((k+1) T_k - U_k) / (u^2 - 1), taken from its derivative's recurrence."""
        if basis.kind == "trig":
            cols = [np.zeros_like(x)]
            for k in range(1, basis.degree + 1):
                cols += [-k * k * np.cos(k * x), -k * k * np.sin(k * x)]
            return np.stack(cols, axis=1)
        scale = 2.0 / (basis.upper - basis.lower)
        u = np.clip((2 * x - basis.lower - basis.upper) / (basis.upper - basis.lower), -1.0, 1.0)
        t = [np.ones_like(u), u]  # T_k
        d1 = [np.zeros_like(u), np.ones_like(u)]  # T_k'
        d2 = [np.zeros_like(u), np.zeros_like(u)]  # T_k''
        for _ in range(2, basis.size):  # T_{k+1} = 2u T_k - T_{k-1}, differentiated twice
            t.append(2 * u * t[-1] - t[-2])
            d1.append(2 * t[-2] + 2 * u * d1[-1] - d1[-2])
            d2.append(4 * d1[-2] + 2 * u * d2[-1] - d2[-2])
        return np.stack(d2[: basis.size], axis=1) * scale**2

    def second_order_terms(self, c: np.ndarray, h: np.ndarray):
        """At centres c (N, d) of cells of half-widths h: each factor's value a, first and second
        derivatives s and e at c (d lists of (N, T)), the prefix and suffix products of the a's
        (prefix[k] = prod_{j < k} a_j, suffix[k] = prod_{j >= k} a_j), and M(c), dM/dq (d, N, E),
        Q (d, d, N, E) and the terms' magnitudes up to the second order `kept` (N, T): each term's
        products of all factors but one or two from the prefix and suffix products (d^2 array
        products, not d^3), and `whole` (N, T), the bound of each product over the cell."""
        N, d = len(c), len(self.bases)
        a = [b.values(c[:, k])[:, self.alpha[:, k]] for k, b in enumerate(self.bases)]
        s = [_derivatives(b, c[:, k])[:, self.alpha[:, k]] for k, b in enumerate(self.bases)]
        e = [self._second_derivatives(b, c[:, k])[:, self.alpha[:, k]] for k, b in enumerate(self.bases)]
        terms = len(self.A)
        prefix = [np.ones((N, terms))]
        for k in range(d):
            prefix.append(prefix[-1] * a[k])
        suffix = [np.ones((N, terms))]
        for k in reversed(range(d)):
            suffix.insert(0, suffix[0] * a[k])
        value = prefix[-1]
        grads = np.zeros((d, N, self.A.shape[1]))
        Q = np.zeros((d, d, N, self.A.shape[1]))
        kept = np.abs(value)
        for k in range(d):
            rest = prefix[k] * suffix[k + 1]
            grads[k] = (s[k] * rest) @ self.A
            diag = 0.5 * e[k] * rest
            Q[k, k] = diag @ self.A
            kept = kept + np.abs(s[k] * rest) * h[:, k, None] + np.abs(diag) * h[:, k, None] ** 2
            between = prefix[k] * s[k]
            for j in range(k + 1, d):
                mixed = between * s[j] * suffix[j + 1]
                Q[k, j] = mixed @ self.A
                kept = kept + np.abs(mixed) * (h[:, k] * h[:, j])[:, None]
                between = between * a[j]
        whole = np.ones((N, terms))  # prod(|a| + |b| h + |e| h^2 / 2 + rho): every term of the product at most
        for k in range(d):
            hk = h[:, k, None]
            whole = whole * (np.abs(a[k]) + np.abs(s[k]) * hk + 0.5 * np.abs(e[k]) * hk ** 2 + self.third[k] * hk ** 3 / 6)
        return a, s, e, prefix, suffix, value, grads, Q, kept, whole

    def second_order(self, c: np.ndarray, h: np.ndarray):
        """(M (N, E), dM/dq (d, N, E), Q (d, d, N, E), remainder (N, E)) at centres c (N, d) of cells of
        half-widths h: M(c + t) = M(c) + sum_k G_k t_k + sum_{k<=l} Q_kl t_k t_l + R, |R| <= remainder.
        Each factor phi_k(c_k + t) = a + b t + e t^2 / 2 + r, |r| <= max|phi'''| h^3 / 6; a product's
        terms beyond the second order are at most prod(|a| + |b| h + |e| h^2 / 2 + rho) less the
        magnitudes of its terms up to the second (those of the expanded product that are not)."""
        *_, value, grads, Q, kept, whole = self.second_order_terms(c, h)
        d = len(self.bases)
        beyond = np.maximum(whole - kept, 0.0) + 8 * (d + 2) ** 2 * UNIT * whole
        return value @ self.A, grads, Q, beyond @ self.magnitude

    def cells(self, c: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(bound (N,), eigenvalue at the centre (N,), split score (N, d)) of cells c +- h (N, d): the
        larger of the first-order certificate's bound (first_order) and the second-order one's."""
        bound, eigenvalue, score = self.first_order(c, h)
        if len(self.bases):
            second, _, score2 = self.second_order_cells(c, h)
            better = second > bound
            bound = np.where(better, second, bound)
            score = np.where(better[:, None], score2, score)
        return bound, eigenvalue, score

    def second_order_cells(self, c: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The second-order certificate: as first_order's, with the signed second-order terms in M(c)'s
        eigenbasis (a square t_k^2 >= 0 takes off a diagonal entry only where it is negative) and a
        third-order remainder."""
        n, d = self.n, len(self.bases)
        values, grads, Q, remainder = self.second_order(c, h)
        m = self._matrix(values)
        eigenvalues, V = np.linalg.eigh(m)
        absV = np.abs(V)
        gamma = 2 * (2 * n + 4) * UNIT
        T = lambda a: np.swapaxes(a, -1, -2)
        spread = lambda a: T(absV) @ a @ absV
        g = T(V) @ m @ V
        err_g = gamma * spread(np.abs(m)) + spread(self._matrix(np.broadcast_to(self.value_error, values.shape)))
        hh = np.einsum("Nk,Nl->Nkl", h, h)
        rounding = h @ self.slope_error + np.einsum("klE,Nkl->NE", self.curvature, hh) * self.gamma
        z = -spread(self._matrix(remainder + self.residual + rounding)) - err_g
        diag = np.arange(n)
        parts = [np.zeros_like(z) for _ in range(d)]
        for k in range(d):
            gk = self._matrix(grads[k])
            first = np.abs(T(V) @ gk @ V) + gamma * spread(np.abs(gk))
            z -= h[:, k, None, None] * first
            parts[k] += h[:, k, None, None] * first
            for l in range(k, d):
                qk = self._matrix(Q[k, l])
                p = T(V) @ qk @ V
                slack = gamma * spread(np.abs(qk))
                if l == k:  # t_k^2 in [0, h_k^2]: a diagonal entry's term only lowers where it is negative
                    off = np.abs(p)
                    off[:, diag, diag] = -np.minimum(p[:, diag, diag], 0.0)
                    take = hh[:, k, k, None, None] * (off + slack)
                else:
                    take = hh[:, k, l, None, None] * (np.abs(p) + slack)
                z -= take
                parts[k] += 0.5 * take
                parts[l] += 0.5 * take
        off = np.abs(g)
        off[:, diag, diag] = 0.0
        z -= off
        z[:, diag, diag] += g[:, diag, diag]
        bound, w = _collatz_wielandt(z)
        score = np.stack([np.einsum("Ni,Nij,Nj->N", w, p, w) for p in parts], axis=1)
        defect = np.abs(T(V) @ V - np.eye(n)).sum(axis=2).max(axis=1) + gamma * (T(absV) @ absV).sum(axis=2).max(axis=1)
        bound = np.where(bound >= 0, bound / (1 + defect), bound / np.maximum(1 - defect, 1e-300))
        bound = np.where(defect < 0.5, bound, -np.inf)
        return bound, eigenvalues[:, 0], score


def _collatz_wielandt(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """((N,) lower bounds of lambda_min of symmetric Z-matrices z (N, n, n) (off-diagonals <= 0):
    s - max_i (N w)_i / w_i with N = s I - z >= 0 and w > 0 the modulus of z's computed lowest
    eigenvector, rounded outward; and w (N, n), normalised)."""
    n = z.shape[-1]
    z = 0.5 * (z + np.swapaxes(z, -1, -2))
    diag = np.arange(n)
    s = z[:, diag, diag].max(axis=1)
    nonneg = -z
    nonneg[:, diag, diag] += s[:, None]
    nonneg = np.maximum(nonneg, 0.0)  # >= 0 in exact arithmetic; a rounding below 0 only lowers the bound
    _, vectors = np.linalg.eigh(z)
    w = np.abs(vectors[:, :, 0])
    w = np.maximum(w, 1e-30 * w.max(axis=1, keepdims=True) + 1e-300)
    ratio = (nonneg @ w[:, :, None])[:, :, 0] / w
    rho = ratio.max(axis=1) * (1 + 4 * (n + 3) * UNIT)
    size = np.abs(z).max(axis=(1, 2))
    return s - rho - 64 * n * UNIT * size, w / np.linalg.norm(w, axis=1, keepdims=True)

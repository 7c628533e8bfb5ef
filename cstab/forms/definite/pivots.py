"""The mass matrix's smallest eigenvalue bounded from below pivot by pivot from the tip [kg·m² or kg].

M - mu I is positive definite iff every tip-first Schur pivot is positive: with W_k = M[k:, k:]
(the block of joints k..n-1), W_k - mu I > 0 iff W_{k+1} - mu I > 0 and
d_k = M_kk - mu - b^T (W_{k+1} - mu I)^-1 b > 0, b = M[k+1:, k]. On a serial chain W_k depends only
on the joints beyond k (joint k's angle moves links k.. rigidly), so the tip's blocks depend on few
joints and the base's on many, and where the smallest eigenvalue is the wrist's (UR5: the last
link's own inertia) a base pivot has a large margin. Each level's box is over the axes its
entries' terms use (the exact expansion with one axis per joint: search.search_model(chains=False)).

Levels. A decreasing sequence mu_{n-1} > ... > mu_0 = mu is proven from the tip: W_k - mu_k I > 0
over the box, knowing P(q) = W_{k+1}(q) - mu_k I >= gap I, gap = mu_{k+1} - mu_k, from the level
before. The targets are mu_k = mu + (lambda_k - mu) k / n, lambda_k block k's smallest eigenvalue
seen at SEEN seeded states (only the choice: the bound is mu, proven, or nothing), and mu the
first share of SHARES of lambda_0 whose every level holds in the time.

A cell c +- h. For any fixed v (the centre's P(c)^-1 b(c)) and u = (1, -v), exactly
d_k(q) = phi(q) - r(q)^T P(q)^-1 r(q), phi = u^T (W_k(q) - mu_k I) u, r = ((W_k(q) - mu_k I) u)[1:]:
phi and r are fixed combinations of W_k's entries, expanded to second order at the centre with a
third-order remainder (search._Model.second_order's numbers, each term signed). In P(c)'s
eigenbasis V, r_i(c + t) = r_i(c) + a_i . t + e_i with |e_i| bounded; P(q) >= V^-T diag(den) V^-1
with den a convex mix of a Gershgorin bound of V^T P(q) V (weights 1 / sqrt(P(c)'s eigenvalues),
which charge a small eigenvalue's couplings to the large ones) and the level before's gap. So
d_k(c + t) >= phi(c) - sum_i r_i(c)^2 / den_i + (g - 2 sum_i r_i(c) a_i / den_i) . t
              + t^T (H_phi - sum_i a_i a_i^T / den_i) t - sum_i (2 |l_i|max |e_i| + e_i^2) / den_i - remainders,
one quadratic in t (phi's curvature and the correction's cancel where u's direction moves), bounded
below over the box with each axis' g t + H t^2 minimised exactly and each mixed term at its worst.
A cell holds where that is positive; a level where every cell does (branch and bound: a cell not
proven is split along the axis whose halving raises its bound most, tried at its centre).

Rounding outward: every floating-point value is taken off by a bound of its rounding (gamma_m =
2 (2m + 4) u of the magnitudes it sums, u = 2^-53, as search.py's cells), the quadratic's
coefficients by 16 m u of theirs, and the cell's bound by 64 m u of its largest magnitude.

Measured (2 cores shared with other jobs): share 0.8 wherever it ends, i.e. 1.18-1.26 below the
least eigenvalue of Pinocchio's crba at 10^4-10^5 seeded states and the corners, none below it: rod3
in 0.2-0.4 s, random 4-joint chains in 0.2-0.7 s, random 5-joint robots (20 seeds no test uses,
the joints beyond the fifth locked, trees among them) in 1.2-36 s for 15 of 20, 5 not within 40-60 s.
UR5's levels 5..1 take 1,400 cells (1 s), its base level 10^5 cells and more (proven at 0.8 once
in 50 s, 92,000 cells; not within 500 s on a busier machine): no listed arm within a build's
seconds, which is why a build leaves the search out (floor.PIVOT_SECONDS).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .search import UNIT, _box, _Model, search_model

SHARES = (0.8, 0.5, 0.3, 0.15)  # mu tried as these shares of the smallest eigenvalue seen
MAX_SECONDS = 1.5  # wall time of the whole search at most [s]
BATCH = 512  # cells split at once (a few tenths of a second: the time is checked between batches)
SEEN = 2048  # states at which each block's smallest eigenvalue is looked at (the choice of the targets only)


@dataclass(frozen=True)
class Pivots:
    """What the pivots' proof found: `bound` [kg·m² or kg] (None where no share held in time), the
    smallest eigenvalue `seen` at the states looked at (an upper bound of the minimum), the share
    of it proven, the cells evaluated per level (tip first) and the wall time [s]."""

    bound: float | None
    seen: float
    share: float | None
    cells: tuple[int, ...]
    seconds: float


def pivot_floor(robot, model: _Model, max_seconds: float = MAX_SECONDS) -> Pivots:
    """The pivots' lower bound of lambda_min(M(q)) over the box of `model`'s axes (the exact M's search
    model, search.search_model, best with one axis per joint): the largest share of SHARES of the
    smallest eigenvalue seen whose every level held within `max_seconds`."""
    start = time.perf_counter()
    levels = [_level(robot, model, k) for k in range(model.n)]
    seen = _seen(robot, model)
    cells: list[int] = []
    for share in SHARES:
        mu = share * seen[0]
        if not mu > 0:
            break
        targets = [mu + (seen[k] - mu) * k / model.n for k in range(model.n)]
        held = _all_levels(levels, targets, start, max_seconds, cells)
        if held:
            return Pivots(float(mu), float(seen[0]), share, tuple(cells), time.perf_counter() - start)
        if time.perf_counter() - start > max_seconds:
            break
    return Pivots(None, float(seen[0]), None, tuple(cells), time.perf_counter() - start)


def pivot_search(robot, dyn, max_seconds: float | None = None):
    """The tip-first pivots' proof (pivots.pivot_floor: a pivots.Pivots) over the exact M's expansion
    with one axis per joint, or None where there is no exact expansion."""
    found = search_model(robot, dyn, chains=False)
    return None if found is None else pivot_floor(robot, found[0], MAX_SECONDS if max_seconds is None else max_seconds)


def _all_levels(levels, targets, start, max_seconds, cells: list[int]) -> bool:
    """Does every level hold at its target (tip first)? Each level's cells evaluated go to `cells`."""
    gap = np.inf
    for k in reversed(range(len(levels))):
        if k + 1 < len(levels):
            gap = targets[k + 1] - targets[k]
            if not gap > 0:
                return False
        held, count = _prove(*levels[k], targets[k], gap, start, max_seconds)
        cells.append(count)
        if not held:
            return False
    return True


def _level(robot, model: _Model, k: int):
    """(block k's model over the axes its entries depend on, their box's lower and upper ends)."""
    cols = np.flatnonzero((model.rows_i >= k) & (model.rows_j >= k))
    terms = np.flatnonzero(model.A[:, cols].any(axis=1))
    alpha = model.alpha[terms]
    axes = [a for a in range(len(model.bases)) if alpha[:, a].any()]
    bases = [model.bases[a] for a in axes]
    sub = _Model(bases, alpha[:, axes], model.A[np.ix_(terms, cols)], model.magnitude[np.ix_(terms, cols)],
                 model.residual[cols], model.n - k, model.rows_i[cols] - k, model.rows_j[cols] - k)
    lower, upper = _box(robot, bases)
    return sub, lower, upper


def _seen(robot, model: _Model) -> np.ndarray:
    """(n,) each block W_k's smallest eigenvalue at SEEN seeded states of the box and its centre (only
    what the targets are chosen from)."""
    lower, upper = _box(robot, model.bases)
    x = np.random.default_rng(0).uniform(lower, upper, (SEEN, len(model.bases)))
    x = np.vstack([x, (lower + upper)[None, :] / 2])
    values, _, _ = model.evaluate(x, np.zeros_like(x))
    m = model._matrix(values)
    return np.array([np.linalg.eigvalsh(m[:, k:, k:])[:, 0].min() for k in range(model.n)])


def _prove(sub: _Model, lower, upper, mu: float, gap: float, start: float, max_seconds: float) -> tuple[bool, int]:
    """Does W - mu I > 0 hold on the whole box (W_{k+1} - mu I >= gap I given), by branch and
    bound; and the cells evaluated. False at once where a cell's centre is not positive definite,
    or where the time runs out with a cell not proven."""
    centres = ((lower + upper) / 2)[None, :]  # the cells not proven yet, and their bounds
    halves = ((upper - lower) / 2)[None, :]
    bound, centre_ok = _cells(sub, centres, halves, mu, gap)
    cells = 1
    while True:
        if not np.all(centre_ok):
            return False, cells
        open_ = ~(bound > 0)
        centres, halves, bound = centres[open_], halves[open_], bound[open_]
        if not len(centres):
            return True, cells
        if time.perf_counter() - start > max_seconds or not halves.shape[1]:
            return False, cells
        pick = np.argsort(bound)[:BATCH]
        rest = np.setdiff1d(np.arange(len(bound)), pick)
        c, h = centres[pick], halves[pick].copy()
        axis = _split_axes(sub, c, h, mu, gap)
        rows = np.arange(len(pick))
        h[rows, axis] /= 2
        step = np.zeros_like(h)
        step[rows, axis] = h[rows, axis]
        children_c, children_h = np.vstack([c - step, c + step]), np.vstack([h, h])
        b, centre_ok = _cells(sub, children_c, children_h, mu, gap)
        cells += len(children_c)
        centres, halves = np.vstack([centres[rest], children_c]), np.vstack([halves[rest], children_h])
        bound = np.concatenate([bound[rest], b])


def _split_axes(sub: _Model, c: np.ndarray, h: np.ndarray, mu: float, gap: float) -> np.ndarray:
    """(N,) the axis of each cell c +- h (N, d) whose half-width halved raises its bound most (at the
    same centre: a child's bound to first order)."""
    d = h.shape[1]
    if d == 1:
        return np.zeros(len(c), int)
    narrower = np.repeat(h[None], d, axis=0)  # (d, N, d): axis j's half-width halved in the j-th copy
    narrower[np.arange(d), :, np.arange(d)] /= 2
    tried = _cells(sub, np.tile(c, (d, 1)), narrower.reshape(-1, d), mu, gap)[0]  # one batch: fewer array calls
    return np.argmax(tried.reshape(d, len(c)), axis=0)


def _taylor(sub: _Model, c: np.ndarray, h: np.ndarray):
    """(W (N, E), dW/dq (d, N, E), Q (d, d, N, E), remainder (N, E)) at cells c +- h (N, d): the numbers
    of search._Model.second_order (the same sums, its bound: _Model.second_order_terms), with the
    first-order remainder's bound beside it, the smaller taken."""
    N, d = c.shape
    a, s, _, prefix, suffix, value, grads, Q, kept, whole = sub.second_order_terms(c, h)
    terms = len(sub.A)
    once = np.ones((N, terms))  # the first-order expansion's product bound (search._Model.evaluate)
    linear = np.zeros((N, terms))
    for k in range(d):
        hk = h[:, k, None]
        once = once * (np.abs(a[k]) + np.abs(s[k]) * hk + 0.5 * sub.second[k] * hk ** 2)
        linear = linear + np.abs(s[k] * prefix[k] * suffix[k + 1]) * hk
    beyond = (np.maximum(whole - kept, 0.0) + 8 * (d + 2) ** 2 * UNIT * whole) @ sub.magnitude
    # or the first-order remainder (its product bound, or half the second derivatives' bound times h h) and the
    # second-order terms at their largest: the smaller holds too (on wide cells the third-order bound is the worse)
    first = np.minimum((np.maximum(once - np.abs(value) - linear, 0.0) + 4 * (d + 2) * UNIT * once) @ sub.magnitude,
                       0.5 * np.einsum("klE,Nk,Nl->NE", sub.curvature, h, h))
    hh = np.einsum("Nk,Nl->Nkl", h, h)
    first = first + sum(np.abs(Q[k, j]) * hh[:, k, j, None] for k in range(d) for j in range(k, d)) * (1 + 4 * d * d * UNIT)
    return value @ sub.A, grads, Q, np.minimum(beyond, first)


def _cells(sub: _Model, c: np.ndarray, h: np.ndarray, mu: float, gap: float):
    """(bound (N,), centre positive definite (N,)) of the pivot certificate of
    W - mu I on cells c +- h (N, d): a positive bound proves W(q) - mu I > 0 on the cell. W's entries
    to second order at the centre, W(c + t) = W(c) + sum_k G_k t_k + sum_{k<=l} Q_kl t_k t_l + R
    (search._Model.second_order's numbers: |R| a third-order remainder). phi(c + t) and r(c + t)'s
    linear part l_i(t) = r_i(c) + a_i . t in P(c)'s eigenbasis make one quadratic in t,
    phi(c) - sum_i r_i(c)^2 / den_i + (g - 2 sum_i r_i(c) a_i / den_i) . t + t^T (H_phi - sum_i a_i a_i^T / den_i) t,
    bounded below over the box (each axis' g t + H t^2 minimised exactly, each mixed term at its
    worst), less r's second-order part and remainder e_i: (l_i + e_i)^2 <= l_i^2 + 2 |l_i|max |e_i| + e_i^2."""
    N, d = c.shape
    m = sub.n
    gamma = 2 * (2 * m + 4) * UNIT
    values, grads, Qs, third = _taylor(sub, c, h)
    hh = np.einsum("Nk,Nl->Nkl", h, h)
    # each entry's radius: the third-order remainder, what is not branched on, the centre's, the gradient's and
    # the second-order terms' rounding
    Rc = sub._matrix(third + sub.residual + h @ sub.slope_error + sub.value_error
                     + np.einsum("klE,Nkl->NE", sub.curvature, hh) * sub.gamma)
    W = sub._matrix(values) - mu * np.eye(m)
    G = np.array([sub._matrix(g) for g in grads]).reshape(d, N, m, m)
    pairs = [(k, l) for k in range(d) for l in range(k, d)]
    Q = np.array([sub._matrix(Qs[k, l]) for k, l in pairs]).reshape(len(pairs), N, m, m)
    width = np.array([hh[:, k, l] for k, l in pairs]).reshape(len(pairs), N)  # h_k h_l
    size = np.abs(sub._matrix(values)) + abs(mu) * np.eye(m)  # the magnitudes W - mu I is formed from
    ok = np.ones(N, bool)
    if m > 1:
        P, b = W[:, 1:, 1:], W[:, 1:, 0]
        try:
            v = np.linalg.solve(P, b[:, :, None])[:, :, 0]
        except np.linalg.LinAlgError:  # a singular centre: any v is sound, and this cell fails below
            v = np.zeros((N, m - 1))
        v = np.where(np.isfinite(v), v, 0.0)
        u = np.concatenate([np.ones((N, 1)), -v], axis=1)
    else:
        u = np.ones((N, 1))
    au = np.abs(u)
    Wu = (W @ u[:, :, None])[:, :, 0]
    err_Wu = gamma * (size @ au[:, :, None])[:, :, 0]
    phi = np.einsum("Ni,Ni->N", u, Wu)
    err_phi = np.einsum("Ni,Ni->N", au, err_Wu) + gamma * np.abs(phi)
    Gu = np.einsum("dNij,Nj->dNi", G, u)  # (d, N, m)
    err_Gu = gamma * np.einsum("dNij,Nj->dNi", np.abs(G), au)
    Qu = np.einsum("pNij,Nj->pNi", Q, u)
    err_Qu = gamma * np.einsum("pNij,Nj->pNi", np.abs(Q), au)
    slope = np.einsum("Ni,dNi->dN", u, Gu)  # d phi / dq_k at the centre
    err_slope = np.einsum("Ni,dNi->dN", au, err_Gu) + gamma * np.abs(slope)
    curve = np.einsum("Ni,pNi->pN", u, Qu)  # phi's t_k t_l coefficients
    err_curve = np.einsum("Ni,pNi->pN", au, err_Qu) + gamma * np.abs(curve)
    Rcu = (Rc @ au[:, :, None])[:, :, 0]
    # what phi's quadratic may be off by: its rounding and remainder
    slack = err_phi + np.einsum("Ni,Ni->N", au, Rcu) + np.einsum("pN,pN->N", err_curve, width) \
        + np.einsum("dN,Nd->N", err_slope, h)
    if m == 1:
        bound = phi + _least(slope, curve, pairs, h, width) - slack
    else:
        Pc = W[:, 1:, 1:]
        _, V = np.linalg.eigh(Pc)
        absV = np.abs(V)
        T = lambda a: np.swapaxes(a, -1, -2)
        spread = lambda a: T(absV) @ a @ absV
        # r(c + t) = (W(c + t) u)[1:] in P(c)'s eigenbasis: l_i(t) = centre + a_i . t, and e_i its rest
        centre = np.einsum("Nji,Nj->Ni", V, Wu[:, 1:])
        a = np.einsum("Nji,dNj->dNi", V, Gu[:, :, 1:])  # (d, N, m - 1)
        err_a = np.einsum("Nji,dNj->dNi", absV, err_Gu[:, :, 1:])
        rest = np.einsum("Nji,Nj->Ni", absV, err_Wu[:, 1:] + Rcu[:, 1:]) + np.einsum("dNi,Nd->Ni", err_a, h)
        bend = np.abs(np.einsum("Nji,pNj->pNi", V, Qu[:, :, 1:])) + np.einsum("Nji,pNj->pNi", absV, err_Qu[:, :, 1:])
        rest = (rest + np.einsum("pNi,pN->Ni", bend, width)) * (1 + 4 * (m + d + 4) * UNIT)
        reach = (np.abs(centre) + np.einsum("dNi,Nd->Ni", np.abs(a), h)) * (1 + 4 * (d + 2) * UNIT)  # |l_i| at most
        # P(q) >= V^-T diag(q_i) V^-1 on the cell: Gershgorin on V^T P(q) V
        Gp = T(V) @ Pc @ V
        # |V^T (P(q) - P(c)) V| entry by entry: each first- and second-order term signed in the eigenbasis
        GP, QP = G[:, :, 1:, 1:], Q[:, :, 1:, 1:]
        turned = np.abs(T(V)[None] @ GP @ V[None]) + gamma * (T(absV)[None] @ np.abs(GP) @ absV[None])
        bent = np.abs(T(V)[None] @ QP @ V[None]) + gamma * (T(absV)[None] @ np.abs(QP) @ absV[None])
        moved = np.einsum("dNij,Nd->Nij", turned, h) + np.einsum("pNij,pN->Nij", bent, width) \
            + spread(Rc[:, 1:, 1:] + gamma * size[:, 1:, 1:]) + gamma * spread(np.abs(Pc))
        diag = np.arange(m - 1)
        off = np.abs(Gp)
        off[:, diag, diag] = 0.0
        # z^T A z >= sum_i (A_ii - sum_j!=i |A_ij| w_j / w_i) z_i^2 for any w > 0 (2|z_i z_j| <= t z_i^2 + z_j^2 / t):
        # w_i = 1 / sqrt(P(c)'s i-th eigenvalue) charges a small eigenvalue's couplings to the large ones
        lam = np.maximum(Gp[:, diag, diag], 1e-6 * np.abs(Gp[:, diag, diag]).max(axis=1, keepdims=True) + 1e-300)
        w = 1 / np.sqrt(lam)
        ratio = w[:, None, :] / w[:, :, None]  # w_j / w_i
        couple = off + moved
        couple[:, diag, diag] = 0.0
        q = Gp[:, diag, diag] - moved[:, diag, diag] - (couple * ratio).sum(axis=2) * (1 + 8 * m * UNIT)
        q = q - 16 * m * UNIT * (np.abs(Gp).sum(axis=2) + moved.sum(axis=2))
        defect = np.abs(T(V) @ V - np.eye(m - 1)).sum(axis=2).max(axis=1) \
            + gamma * (T(absV) @ absV).sum(axis=2).max(axis=1)
        floor = gap * (1 - defect) if np.isfinite(gap) else np.zeros(N)
        bound = np.full(N, -np.inf)
        for theta in (0.0, 0.25, 0.5, 0.75, 0.9, 1.0):
            if theta < 1 and not np.isfinite(gap):
                continue
            den = theta * q + (1 - theta) * floor[:, None]
            usable = np.all(den > 0, axis=1) & (defect < 0.5)  # a V far from orthogonal: V^-T V^-1 unbounded here
            inv = np.where(den > 0, 1.0 / np.where(den > 0, den, 1.0), 0.0) * (1 + 8 * UNIT)
            constant = phi - (centre ** 2 * inv).sum(axis=1) * (1 + 4 * m * UNIT)
            linear = slope - 2 * np.einsum("Ni,dNi,Ni->dN", centre, a, inv)
            quad = curve.copy()
            for p, (k, l) in enumerate(pairs):
                quad[p] -= (1 if k == l else 2) * np.einsum("Ni,Ni,Ni->N", a[k], a[l], inv)
            # the rounding of the combined coefficients: a relative 16 m u of their magnitudes
            spans = np.einsum("dNi,Nd->Ni", np.abs(a), h)  # sum_k |a_ik| h_k
            fuzz = 16 * m * UNIT * ((np.abs(centre) * spans * inv).sum(axis=1) + (spans ** 2 * inv).sum(axis=1))
            others = (2 * reach * rest + rest ** 2) * inv
            value = constant + _least(linear, quad, pairs, h, width) - slack - others.sum(axis=1) * (1 + 4 * m * UNIT) \
                - fuzz
            bound = np.maximum(bound, np.where(usable, value, -np.inf))
        ok = np.linalg.eigvalsh(Pc)[:, 0] > 0
    bound = bound - 64 * m * UNIT * (np.abs(phi) + slack + 1e-300)
    ok = ok & (phi > 0)
    return np.where(np.isfinite(bound), bound, -np.inf), ok


def _least(linear: np.ndarray, quad: np.ndarray, pairs, h: np.ndarray, width: np.ndarray) -> np.ndarray:
    """(N,) a lower bound of sum_k g_k t_k + sum_{k<=l} H_kl t_k t_l over |t_k| <= h_k: each axis'
    g t + H t^2 minimised exactly on [-h, h], each mixed term at its worst, -|H_kl| h_k h_l."""
    low = np.zeros(h.shape[0])
    for p, (k, l) in enumerate(pairs):
        if k != l:
            low = low - np.abs(quad[p]) * width[p]
            continue
        g, q, t = linear[k], quad[p], h[:, k]
        ends = q * t * t - np.abs(g) * t
        inside = (q > 0) & (np.abs(g) < 2 * q * t)
        low = low + np.where(inside, -g * g / (4 * np.where(q > 0, q, 1.0)), ends)
    return low - 8 * UNIT * np.abs(low)

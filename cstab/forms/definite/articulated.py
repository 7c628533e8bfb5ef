"""The mass matrix's smallest eigenvalue bounded from below along the articulated-body recursion [kg·m² or kg].

M(q) - mu I is the mass matrix of the same chain with an armature of -mu at every joint, and its
tip-first factorisation's pivots are the articulated-body algorithm's (Featherstone):

    D_k(q) = S_k^T I^A_k(q) S_k - mu,   I^a_k = I^A_k - U_k U_k^T / D_k,   U_k = I^A_k S_k,
    I^A_{k-1} = I_{k-1} + X_k(q_k)^T I^a_k X_k(q_k),

in each body's own frame (S_k joint k's axis, X_k(q_k) the motion transform from body k-1 to body k:
the joint's fixed placement, then its turn about S_k). M(q) - mu I > 0 for every q iff every D_k(q) > 0
for every q, so lambda_min(M(q)) >= mu wherever a constant lower bound (Loewner order) of each
I^A_k over all q has a positive pivot.

The recursion on bounds. Let A be a constant matrix with A <= I^a_k(q) for every q. A constant L
that is invariant under turns about joint k's axis (R^T L R = L) and L <= A gives, for every angle,
X_k^T I^a_k X_k >= X_k^T A X_k >= P_k^T R^T L R P_k = P_k^T L P_k (P_k the placement): the parent's
I^A_{k-1} >= I_{k-1} + P_k^T L P_k, a constant, whatever q_k is — a revolute joint's full turn, which
holds its range. The pivot is then at least S^T (that) S - mu, and the Schur complement
A -> A - (A S)(A S)^T / (S^T A S - mu) is monotone in the Loewner order (it is the minimum over the
joint's rate of a quadratic form linear in A), so the bound passes to the next level. No search
over q: a chain of n joints is n small matrix steps.

The choice of L. In coordinates where the axis is z, the turn-invariant symmetric matrices are
diag(L_z, L_p): any 2 x 2 L_z on (v_z, w_z) and L_p on the plane (v_x, v_y, w_x, w_y) commuting with
the quarter turn. Split A's plane block into its invariant part H and the rest K (which turns at twice
the angle, so |K| = (K^2)^(1/2) is invariant): L_p = H - |K| - tau P and
L_z = A_zz - A_zp (K + |K| + tau P)^-1 A_pz make A - L's Schur complement zero, so L <= A, for any
tau > 0 and invariant P = diag(I, l^2 I) (CANDIDATES: TAUS x LENGTHS, and A's own bound shifted,
min(0, lambda_min) of A in N's metric times N). Which L serves the ancestors best is chosen by a
coordinate ascent over one candidate per joint (SWEEPS passes), each policy's largest mu found by
bisection (SEARCH_BISECTIONS steps below the least eigenvalue seen at SEEN seeded states, BISECTIONS
for the policy chosen); every mu tested
is proven or not by the same outward-rounded recursion, so the bound is sound whatever the search
picks, only looser.

Measured (the least eigenvalue of crba at seeded states, the share of it proven, time on 2 shared
cores): UR5 0.999, Panda 0.78, Kinova 0.92, z1 0.98, xArm7 0.95, each in under a second; none of them had
a bound above 5e-8 of it before (search.chain_floor). The lengths scale with the chain's reach, so a
robot scaled in size gets the same shares. An adversary's search (11 named arms, 55 random revolute chains,
30 hand-made ones: thin rods, far-off-axis masses, tiny wrists, skew axes; 1.5 million crba evaluations,
local minimisation over whole turns) found no eigenvalue below a bound; random chains of oblique axes get
shares of 0.15-0.65, chains of point-like bodies far less.

Rounding outward: each step's float result is lowered by a bound of its rounding in the metric
N = diag(I, METRIC_LENGTH^2 I): a relative SLACK (2^-40, some 8,000 units of roundoff: ample for
6 x 6 products of a few terms and eigvalsh's backward error) of the magnitudes it is formed from,
subtracted as a multiple of N, whose turns about any axis leave it unchanged; a pivot is lowered
by SLACK of |S|^T |I^A| |S| + mu. Only serial chains of revolute joints (continuous ones too) are
bounded here (None otherwise: a prismatic joint's slide is not a turn).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

SLACK = 2.0**-40  # relative allowance for a step's rounding (see the module's docstring)
METRIC_LENGTH = 0.3  # N = diag(I, l^2 I), l this share of the chain's reach: the metric of the rounding allowances
TAUS = (1e-8, 1e-4, 1e-3, 1e-2, 0.1, 1.0)  # tau, a share of the plane block's largest entry (others never chosen)
LENGTHS = (0.03, 0.1, 0.3, 1.0, 3.0)  # P = diag(I, l^2 I) on the plane, l these shares of the chain's reach
REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned", "JointModelRUBX",
            "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned")  # one turn about an axis
SWEEPS = 3  # coordinate-ascent passes over the joints
BISECTIONS = 14  # the chosen policy's largest mu to 2^-14 of what the search left below the least eigenvalue seen
SEARCH_BISECTIONS = 7  # each candidate policy's, while searching: only whether and roughly how much it beats the best
SEEN = 2048  # seeded states the least eigenvalue is looked at (the bisection's upper end; and a check)
ORTHOGONAL = 2.0**-48  # an axis frame further from orthonormal than this is refused (its turns' defect)
_QUARTER = np.array([[0.0, -1.0], [1.0, 0.0]])


@dataclass(frozen=True)
class Articulated:
    """What the recursion proved: `bound` [kg·m² or kg] (None where no mu > 0 held), the least
    eigenvalue `seen` at the seeded states (an upper bound of the minimum), the share of it proven,
    the candidate chosen per joint below the base and the wall time [s]."""

    bound: float | None
    seen: float
    share: float | None
    policy: tuple[int, ...]
    seconds: float


def articulated_floor(robot) -> Articulated | None:
    """The recursion's lower bound of lambda_min(M(q)) over every q of a serial chain of revolute
    joints, or None for any other robot (a tree, a prismatic joint, a joint of several axes)."""
    start = time.perf_counter()
    chain = _Chain.of(robot.model)
    if chain is None:
        return None
    seen = _seen(robot)
    if not seen > 0:
        return Articulated(None, seen, None, (), time.perf_counter() - start)
    policy = [0] * (chain.n - 1)  # every joint's candidate: the shifted bound first
    best = _largest(chain, policy, 0.0, seen, SEARCH_BISECTIONS)
    for _ in range(SWEEPS):
        improved = False
        for k in range(chain.n - 1):
            for c in range(1, _candidates()):
                if c == policy[k]:
                    continue
                trial = policy[:k] + [c] + policy[k + 1 :]
                above = best + (seen - best) * 2.0**-SEARCH_BISECTIONS if best > 0 else 0.0
                if not chain.proves(above, trial):
                    continue  # cannot beat the best: no bisection
                found = _largest(chain, trial, above, seen, SEARCH_BISECTIONS)
                if found > best:
                    best, policy, improved = found, trial, True
        if not improved:
            break
    best = _largest(chain, policy, best, seen, BISECTIONS)  # the chosen policy's mu, finer
    bound = best if best > 0 else None
    return Articulated(bound, seen, None if bound is None else bound / seen, tuple(policy),
                       time.perf_counter() - start)


def _candidates() -> int:
    return 1 + len(TAUS) * len(LENGTHS)


def _largest(chain: _Chain, policy: list[int], low: float, high: float, steps: int) -> float:
    """The largest mu in [low, high) that `policy` proves, to 2^-steps of the interval (`low` proven or 0);
    0 if none."""
    if not chain.proves(low, policy):
        return 0.0
    for _ in range(steps):
        mid = (low + high) / 2
        if chain.proves(mid, policy):
            low = mid
        else:
            high = mid
    return low


def _seen(robot) -> float:
    """The least eigenvalue of Pinocchio's crba at SEEN seeded states of the ranges [kg·m² or kg]."""
    import pinocchio as pin

    from ...model.sampling import sample_states

    q, _, _ = sample_states(robot, SEEN, 0)
    model = robot.model
    data = model.createData()
    return float(min(np.linalg.eigvalsh(pin.crba(model, data, x))[0] for x in robot.configuration(q).T))


def _norm(metric_half: np.ndarray, a: np.ndarray) -> float:
    """||N^-1/2 a N^-1/2||_F of a matrix of magnitudes (an upper bound of its spectral norm in N's metric)."""
    return float(np.linalg.norm(metric_half[:, None] * a * metric_half[None, :]))


class _Chain:
    """A serial chain of revolute joints: each body's spatial inertia, joint axis and placement
    (from the model as built), the turn-invariant frame of each axis, and the metric N."""

    def __init__(self, inertias, axes, placements, frames, reach: float = 1.0):
        self.inertias, self.axes, self.placements, self.frames = inertias, axes, placements, frames
        self.n = len(inertias)
        self.reach = reach  # [m] the placements' lengths and the last link's centre of mass: the lengths' scale
        self.metric = np.array([1.0, 1.0, 1.0] + [(METRIC_LENGTH * reach) ** 2] * 3)
        self.n_matrix = np.diag(self.metric)  # N
        self.half = 1.0 / np.sqrt(self.metric)  # N^-1/2's diagonal
        self._passed: dict[tuple, np.ndarray | None] = {}  # (mu, policy[k-1:]) -> what level k passed on
        self._below: dict[int, tuple] = {}  # id(a bound) -> (it, every candidate below it, outward-rounded)

    @classmethod
    def of(cls, model) -> _Chain | None:
        import pinocchio as pin

        n = model.nv
        if model.njoints - 1 != n or any(model.parents[i] != i - 1 for i in range(1, model.njoints)):
            return None
        q0, inertias, axes, placements, frames = pin.neutral(model), [], [], [], []
        for i in range(1, n + 1):
            joint = model.joints[i]
            if joint.nv != 1 or joint.shortname() not in REVOLUTE:  # a slide, several axes, a composite joint
                return None
            jdata = joint.createData()
            joint.calc(jdata, q0, np.zeros(n))
            s = np.asarray(jdata.S).reshape(6)
            if np.any(s[:3]) or not np.linalg.norm(s[3:]) > 0:  # a slide, or no axis
                return None
            frame = _axis_frame(s[3:])
            if frame is None:
                return None
            inertias.append(np.array(model.inertias[i].matrix()))
            axes.append(s)
            placements.append(np.array(model.jointPlacements[i].inverse().action))  # body i-1 -> joint i at 0
            frames.append(frame)
        reach = sum(float(np.linalg.norm(model.jointPlacements[i].translation)) for i in range(1, n + 1))
        reach += float(np.linalg.norm(model.inertias[n].lever))
        return cls(inertias, axes, placements, frames, reach if reach > 0 else 1.0)

    def proves(self, mu: float, policy: list[int]) -> bool:
        """Is every pivot of M - mu I positive for every q, with `policy[k]` the candidate L of body
        k+1's bound (0-based, body 1 the base's child)? Rounded outward throughout. The bound each
        level passes on is kept by (mu, the policy from there to the tip): a search varies one joint's
        candidate at a time, so the levels beyond it are computed once."""
        bound = None  # A <= I^a of the body below the current one, for every q
        start = self.n - 1
        for k in range(self.n - 1):  # the longest suffix already computed
            key = (mu, tuple(policy[k:]))
            if key in self._passed:
                bound, start = self._passed[key], k
                if bound is None:
                    return False
                break
        for k in range(start, -1, -1):
            own, s = self.inertias[k], self.axes[k]
            if bound is None:
                whole = own
            else:
                low = self._invariant_below(bound, k + 1, policy[k])
                if low is None:
                    return False
                x = self.placements[k + 1]
                whole = own + x.T @ low @ x
                whole = whole - SLACK * _norm(self.half, np.abs(own) + np.abs(x).T @ np.abs(low) @ np.abs(x)) * self.n_matrix
            size = np.abs(s) @ np.abs(whole) @ np.abs(s) + mu
            pivot = s @ whole @ s - mu
            low_pivot = pivot - SLACK * size
            if not low_pivot > 0:
                self._keep(mu, policy, k, None)
                return False
            if k == 0:
                return True
            u = whole @ s
            schur = whole - np.outer(u, u) / pivot
            # the exact Schur complement of `whole` is within this of `schur` (its pivot in [low_pivot, pivot +
            # SLACK size], U within SLACK |whole| |s|), and the float operations within SLACK of what they sum
            # |U U^T / d - u u^T / pivot| <= (2 |u| e^T + e e^T) / d + |u| |u|^T |d - pivot| / (d pivot), d >= low_pivot
            e, m = SLACK * (np.abs(whole) @ np.abs(s)), np.abs(u)
            error = ((np.outer(m, e) + np.outer(e, m) + np.outer(e, e)) / low_pivot
                     + np.outer(m, m) * (SLACK * size / (low_pivot * pivot) + SLACK / pivot) + SLACK * np.abs(whole))
            bound = schur - _norm(self.half, error) * (1 + SLACK) * self.n_matrix
            if not np.all(np.isfinite(bound)):
                self._keep(mu, policy, k, None)
                return False
            self._keep(mu, policy, k, bound)
        return True

    def _keep(self, mu: float, policy: list[int], k: int, bound: np.ndarray | None) -> None:
        """What level k passes on (None: it failed), for mu and the policy from level k to the tip."""
        if k >= 1:
            self._passed[(mu, tuple(policy[k - 1:]))] = bound

    def _invariant_below(self, a: np.ndarray, k: int, choice: int) -> np.ndarray | None:
        """A matrix invariant under turns about body k's axis, below `a` (Loewner), rounded outward:
        candidate `choice` (module docstring) lowered by what it may exceed `a` by. Every candidate
        of one `a` is formed at once, the first time one is asked (a search tries them all)."""
        found = self._below.get(id(a))
        if found is None or found[0] is not a:  # the first asked of this bound: that one alone
            found = (a, {choice: self._all_below(a, k, [choice])[0]})
            self._below[id(a)] = found
        elif choice not in found[1]:  # a second: a search trying them all
            found[1].update(enumerate(self._all_below(a, k, range(_candidates()))))
        return found[1][choice]

    def _all_below(self, a: np.ndarray, k: int, choices) -> list[np.ndarray | None]:
        frame = self.frames[k]
        local = candidates(a, frame, self.metric, list(choices), self.reach)  # (C, 6, 6), NaN where not finite
        low = frame[None] @ local @ frame.T[None]  # body coordinates
        gap = self.half[None, :, None] * (a[None] - low) * self.half[None, None, :]
        ok = np.all(np.isfinite(gap), axis=(1, 2))
        least = np.full(len(low), -np.inf)
        least[ok] = np.linalg.eigvalsh(gap[ok])[:, 0]
        # eigvalsh's backward error, the frame's defect from orthonormal (its turns' invariance), and the
        # products forming `low`: SLACK of the magnitudes involved
        spread = np.abs(frame)[None] @ np.abs(np.where(np.isfinite(local), local, 0.0)) @ np.abs(frame).T[None]
        size = _norm(self.half, np.abs(a)) + np.linalg.norm(self.half[None, :, None] * spread * self.half[None, None, :],
                                                            axis=(1, 2))
        shift = np.maximum(0.0, -least) * (1 + SLACK) + SLACK * size
        lowered = low - (shift * (1 + SLACK))[:, None, None] * self.n_matrix[None]
        return [x if good else None for x, good in zip(lowered, ok)]


def _axis_frame(axis: np.ndarray) -> np.ndarray | None:
    """T (6 x 6): body motion coordinates = T @ local, local = (plane: v_x, v_y, w_x, w_y; axis: v_z, w_z)
    with z along `axis`; None where the computed frame is further than ORTHOGONAL from orthonormal."""
    a = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(helper, a)
    e1 = e1 / np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    q = np.column_stack([e1, e2, a])
    if not np.abs(q.T @ q - np.eye(3)).max() <= ORTHOGONAL:
        return None
    t = np.zeros((6, 6))
    t[:3, [0, 1]], t[3:, [2, 3]], t[:3, 4], t[3:, 5] = q[:, :2], q[:, :2], q[:, 2], q[:, 2]
    return t


def _invariant_part(plane: np.ndarray) -> np.ndarray:
    """The part of 4 x 4 plane blocks (..., 4, 4) that commutes with the quarter turn: each 2 x 2 block
    B's projection on span(I, J), ((B11 + B22) I + (B21 - B12) J) / 2."""
    out = np.zeros_like(plane)
    for i in (0, 2):
        for j in (0, 2):
            b = plane[..., i : i + 2, j : j + 2]
            c = (b[..., 0, 0] + b[..., 1, 1]) / 2
            d = (b[..., 1, 0] - b[..., 0, 1]) / 2
            out[..., i, j] = out[..., i + 1, j + 1] = c
            out[..., i + 1, j], out[..., i, j + 1] = d, -d
    return out


def candidates(a: np.ndarray, frame: np.ndarray, metric: np.ndarray, choices: list[int],
               reach: float = 1.0) -> np.ndarray:
    """(len(choices), 6, 6) those candidate turn-invariant matrices at most `a` (up to rounding) in the axis frame's
    local coordinates, NaN where one is not finite: 0 is a's own least eigenvalue in N's metric (or 0)
    times N, candidate 1 + i len(LENGTHS) + j diag(L_p, L_z) with L_p = H - |K| - tau_i s P_j,
    L_z = A_zz - A_zp (K + |K| + tau_i s P_j)^-1 A_pz (s: the plane block's largest |entry|)."""
    local = frame.T @ a @ frame
    out = np.full((len(choices), 6, 6), np.nan)
    if 0 in choices:
        half = 1.0 / np.sqrt(metric)
        least = float(np.linalg.eigvalsh(half[:, None] * a * half[None, :])[0])
        out[choices.index(0)] = min(0.0, least) * (frame.T @ np.diag(metric) @ frame)  # N in local coordinates
    others = [i for i, c in enumerate(choices) if c != 0]
    if not others:
        return out
    plane, cross, axial = local[:4, :4], local[:4, 4:], local[4:, 4:]
    invariant = _invariant_part(plane)
    rest = plane - invariant
    values, vectors = np.linalg.eigh(rest)
    magnitude = (vectors * np.abs(values)) @ vectors.T
    scale = float(np.abs(plane).max())
    if not scale > 0:
        return out
    taus = np.array([TAUS[(choices[i] - 1) // len(LENGTHS)] for i in others])
    lengths = reach * np.array([LENGTHS[(choices[i] - 1) % len(LENGTHS)] for i in others])
    weights = (taus * scale)[:, None, None] * np.eye(4)[None] * np.array([1.0, 1.0, 0.0, 0.0])[None, None, :]
    weights[:, 2, 2] = weights[:, 3, 3] = taus * scale * lengths**2  # P = diag(I, l^2 I) on (v_x, v_y, w_x, w_y)
    with np.errstate(all="ignore"):
        try:
            coupled = np.swapaxes(cross, 0, 1)[None] @ np.linalg.solve(rest[None] + magnitude[None] + weights, cross[None])
        except np.linalg.LinAlgError:
            return out
        planes = _invariant_part(invariant[None] - magnitude[None] - weights)  # |K| is invariant: drops only rounding
        body = np.zeros((len(others), 6, 6))
        body[:, :4, :4] = planes
        body[:, 4:, 4:] = axial[None] - (coupled + np.swapaxes(coupled, 1, 2)) / 2
        out[others] = body
    bad = ~np.all(np.isfinite(out), axis=(1, 2))
    out[bad] = np.nan
    return out

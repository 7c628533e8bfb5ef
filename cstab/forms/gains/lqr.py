"""The exact LQR gain of the arm linearised at rest at q (the memo's corrective feedback, figure 9).

At rest (q̇ = q̈ = 0) the torque τ = M(q) q̈ + c(q, q̇) + g(q) varies as δτ = M(q) δq̈ + ∂g/∂q δq, so
the state x = [δq; δq̇] obeys ẋ = A x + B δτ with

    A = [[0, I], [−M⁻¹ ∂g/∂q, 0]],   B = [[0], [M⁻¹]].

Bryson's weights: Q = diag(1/e_q², 1/e_qd²) from the position and velocity errors one accepts
[rad or m, rad/s or m/s], R = diag(1/(share · effort)²) from a share of each effort limit [N·m or N].
The gain K = R⁻¹ Bᵀ P (n × 2n), P from SciPy's continuous algebraic Riccati solver, makes the control
law τ = τ_ff + K [q_d − q; q̇_d − q̇]. M(q) is Pinocchio's crba and ∂g/∂q its analytic
computeGeneralizedGravityDerivatives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import GainsError

DEFAULT_POSITION_ERROR = 0.01  # [rad or m]
DEFAULT_VELOCITY_ERROR = 0.1  # [rad/s or m/s]
DEFAULT_TORQUE_SHARE = 0.25  # of each effort limit


@dataclass(frozen=True)
class Weights:
    """Bryson's rule: the errors and torques one accepts, per joint."""

    position_error: np.ndarray  # (n,) [rad or m]
    velocity_error: np.ndarray  # (n,) [rad/s or m/s]
    torque: np.ndarray  # (n,) share · effort limit [N·m or N]
    torque_share: float

    @classmethod
    def bryson(cls, robot, position_error: float = DEFAULT_POSITION_ERROR,
               velocity_error: float = DEFAULT_VELOCITY_ERROR, torque_share: float = DEFAULT_TORQUE_SHARE) -> Weights:
        """Weights of `robot` from one position and velocity error for all joints and a share of
        each joint's effort limit; a joint without an effort limit is refused (--effort sets one)."""
        for what, value in (("position error", position_error), ("velocity error", velocity_error),
                            ("torque share", torque_share)):
            if not (np.isfinite(value) and value > 0):
                raise GainsError(f"the {what} {value:g} must be positive")
        missing = [j.name for j in robot.joints if not j.effort]
        if missing:
            raise GainsError(f"no effort limit on {', '.join(missing)}: R weighs a share of each joint's effort limit; "
                             "give one with --effort JOINT=E (or all=E)")
        n = robot.dof
        effort = np.array([j.effort for j in robot.joints], dtype=float)
        return cls(np.full(n, float(position_error)), np.full(n, float(velocity_error)), torque_share * effort,
                   float(torque_share))

    @property
    def Q(self) -> np.ndarray:
        return np.diag(np.concatenate([1.0 / self.position_error**2, 1.0 / self.velocity_error**2]))

    @property
    def R(self) -> np.ndarray:
        return np.diag(1.0 / self.torque**2)


class Linearisation:
    """M(q) and ∂g/∂q from Pinocchio, and the (A, B) of the arm at rest at q."""

    def __init__(self, robot, model=None):
        self.robot = robot
        self.model = robot.model if model is None else model
        self.data = self.model.createData()

    def at(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(A (2n, 2n), B (2n, n)) at joint values q (n,) [rad or m]."""
        import pinocchio as pin

        n = self.robot.dof
        config = self.robot.configuration_of(np.asarray(q, dtype=float))
        mass = np.array(pin.crba(self.model, self.data, config))
        mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
        stiffness = np.array(pin.computeGeneralizedGravityDerivatives(self.model, self.data, config))
        inverse = np.linalg.inv(mass)
        zero, eye = np.zeros((n, n)), np.eye(n)
        return np.block([[zero, eye], [-inverse @ stiffness, zero]]), np.vstack([zero, inverse])


def lqr(A: np.ndarray, B: np.ndarray, weights: Weights) -> np.ndarray:
    """K = R⁻¹ Bᵀ P (n, 2n), P the stabilising solution of the continuous Riccati equation."""
    from scipy.linalg import solve_continuous_are

    R = weights.R
    try:
        P = solve_continuous_are(A, B, weights.Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise GainsError(f"the Riccati equation has no stabilising solution here ({exc})") from None
    return np.linalg.solve(R, B.T @ P)


def exact_gains(robot, weights: Weights, q: np.ndarray, progress=None, model=None) -> np.ndarray:
    """(N, n, 2n) the exact LQR gain at each row of q (N, n); progress(done, total) now and then."""
    lin = Linearisation(robot, model)
    q = np.atleast_2d(np.asarray(q, dtype=float))
    out = np.empty((len(q), robot.dof, 2 * robot.dof))
    for k, x in enumerate(q):
        out[k] = lqr(*lin.at(x), weights)
        if progress is not None and (k % 64 == 63 or k == len(q) - 1):
            progress(k + 1, len(q))
    return out


class ExactGains:
    """exact_gains with a memory: each state (its bytes) solved once, and the seconds a solve took
    (for the build's estimate of a table's time, the first solve left out: it loads SciPy)."""

    def __init__(self, robot, weights: Weights, model=None):
        self.robot, self.weights = robot, weights
        self.lin = Linearisation(robot, model)
        self.known: dict[bytes, np.ndarray] = {}
        self.solves, self.seconds = 0, 0.0

    def __call__(self, q: np.ndarray) -> np.ndarray:
        """(N, n, 2n) the exact LQR gain at each row of q (N, n) [rad or m]."""
        import time

        q = np.atleast_2d(np.asarray(q, dtype=float))
        out = np.empty((len(q), self.robot.dof, 2 * self.robot.dof))
        for k, x in enumerate(q):
            key = x.tobytes()
            if key not in self.known:
                start = time.perf_counter()
                self.known[key] = lqr(*self.lin.at(x), self.weights)
                if self.solves:
                    self.seconds += time.perf_counter() - start
                self.solves += 1
            out[k] = self.known[key]
        return out

    @property
    def per_solve(self) -> float:
        """Mean seconds of a Riccati solve here so far (with the linearisation) [s]."""
        return self.seconds / max(self.solves - 1, 1)


def closed_loop_margin(robot, q: np.ndarray, gains: np.ndarray, model=None) -> np.ndarray:
    """(N,) the largest real part of the eigenvalues of A(q) − B(q) K at each state [1/s]: the
    loop is stable where it is below zero."""
    lin = Linearisation(robot, model)
    out = np.empty(len(q))
    for k, (x, K) in enumerate(zip(np.atleast_2d(q), gains)):
        A, B = lin.at(x)
        out[k] = float(np.linalg.eigvals(A - B @ K).real.max())
    return out


def sampled_radius(robot, q: np.ndarray, K: np.ndarray, dt: float, model=None) -> float:
    """The spectral radius of the loop at q with K held over each control period dt [s] (zero-order
    hold): the sampled loop is stable where it is below 1."""
    from scipy.linalg import expm

    A, B = Linearisation(robot, model).at(q)
    n2, n = B.shape
    block = expm(np.block([[A, B], [np.zeros((n, n2 + n))]]) * dt)
    return float(np.abs(np.linalg.eigvals(block[:n2, :n2] - block[:n2, n2:] @ K)).max())


def stable_period(robot, q: np.ndarray, K: np.ndarray, dt: float, halvings: int, model=None) -> tuple[float, float]:
    """(dt / 2^k, its spectral radius): the longest of dt, dt/2, ... dt/2^halvings [s] at which the
    loop at q with K held over each period is stable (sampled_radius below 1), or the shortest and
    its radius when none is."""
    for k in range(halvings + 1):
        period = dt / 2**k
        radius = sampled_radius(robot, q, K, period, model)
        if radius < 1:
            break
    return period, radius


def row_errors(table: np.ndarray, exact: np.ndarray) -> np.ndarray:
    """(N, n) each row's largest |K_table − K| as a share of that row's largest |K| entry."""
    scale = np.maximum(np.abs(exact).max(axis=2), 1e-300)
    return np.abs(table - exact).max(axis=2) / scale

"""Derived worst-case bounds for the computed form: what dropping an inertial parameter can cost.

The torques are linear in the bodies' dynamic parameters (m, m c, I_o per body), so
setting parameter k of body j to zero changes joint i's torque by exactly pi_k Y_ik(q, qd,
qdd). |Y_ik| is bounded here by propagating norm bounds through RNEA's recursions:
rotations preserve lengths, so over every configuration, |qd| <= velocity and |qdd| <=
acceleration,

    |w_j| <= W_j, |v_j| <= V_j (linear), |dw_j| <= A_j, |a_j| <= L_j (linear, gravity included)

follow from the parent's bounds, the placement offsets and the joint's own bounds (RNEA's
forward pass, model/recursion.py, in this module's arithmetic `Norms`). A
parameter change delta of body j changes its force by delta (I a) + v x* (delta I v),
whose linear and angular parts are bounded from these, and moving that force to an
ancestor joint i adds at most |r_ij| times its linear part, where r_ij (the path between
the two joint origins) is bounded by the placement offsets along it. Nothing is sampled.
"""

from __future__ import annotations

import numpy as np

from ....model.recursion import Arithmetic, forward
from ..frames import PARAMETERS_PER_BODY, Link

# Index of each dynamic parameter: m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz.
MASS, FIRST_MOMENT, INERTIA = (0,), (1, 2, 3), (4, 5, 6, 7, 8, 9)


class Norms(Arithmetic):
    """The chain in bounds of |x| over the state box (model/recursion.py's arithmetic of the
    sensitivities and the value bounds): a vector or a scalar is a float bounding its length,
    a sum's bound the sum of the bounds, a cross product's the product; rotations keep lengths,
    so a rotation is nothing, and an inertia is its spectral norm [kg·m²]. A prismatic joint's
    q is anywhere in its range; |qd| <= velocity and |qdd| <= acceleration (default: the robot's
    state bounds)."""

    def __init__(self, robot, chain: tuple[Link, ...], velocity: np.ndarray | None = None,
                 acceleration: np.ndarray | None = None, gravity: bool = True, parameters: np.ndarray | None = None):
        self.links, self.joints, self.parameters = chain, robot.joints, parameters
        self.g = float(np.linalg.norm(robot.gravity)) if gravity else 0.0
        self.velocity = (np.array([j.velocity for j in robot.joints]) if velocity is None
                         else np.asarray(velocity, float))
        self.acceleration = (np.array([j.acceleration for j in robot.joints]) if acceleration is None
                             else np.asarray(acceleration, float))

    def zero(self):
        return 0.0

    def add(self, a, b):
        return a + b

    def sub(self, a, b):
        return a + b

    def cross(self, a, b):
        return a * b

    def scale(self, s, x):
        return s * x

    def turn(self, rotation, x):
        return x

    def turn_back(self, rotation, x):
        return x

    def placement(self, i: int) -> tuple:
        return None, float(np.linalg.norm(self.links[i].translation))

    def axis(self, i: int):
        return 1.0

    def displacement(self, i: int):
        joint = self.joints[i]
        return max(abs(joint.lower), abs(joint.upper))

    def joint_rotation(self, i: int):
        return None

    def rates(self, i: int) -> tuple:
        return float(self.velocity[i]), float(self.acceleration[i])

    def base_acceleration(self):
        return self.g

    def body(self, i: int) -> tuple:
        p = self.parameters[i]
        inertia = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
        return abs(float(p[0])), float(np.linalg.norm(p[1:4])), float(np.linalg.norm(inertia, 2))

    def inertia(self, inertia, x):
        return inertia * x

    def project(self, i: int, x):
        return x

    def offset(self, i: int) -> float:
        """A bound of the distance from body i's origin to its parent's [m]: the placement, and a
        prismatic joint's travel."""
        reach = self.placement(i)[1]
        return reach + self.displacement(i) if self.links[i].prismatic else reach


def motion_bounds(robot, chain: tuple[Link, ...], velocity: np.ndarray | None = None,
                  acceleration: np.ndarray | None = None,
                  gravity: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(W, V, A, L) per body: bounds of |angular velocity| [rad/s], |linear velocity| [m/s],
    |angular acceleration| [rad/s²] and |linear acceleration| [m/s², gravity included], for
    |qd| <= velocity and |qdd| <= acceleration (default: the robot's state bounds): RNEA's
    forward pass (model/recursion.forward) in `Norms`."""
    bodies = list(forward(Norms(robot, chain, velocity, acceleration, gravity)))
    return tuple(np.array([getattr(b, name) for b in bodies], dtype=float) for name in ("w", "v", "dw", "a"))


def force_bounds(w: float, v: float, a: float, lin: float) -> tuple[np.ndarray, np.ndarray]:
    """(linear, angular) bounds (10,) of the force change per unit change of each parameter."""
    f_lin = np.zeros(PARAMETERS_PER_BODY)
    f_ang = np.zeros(PARAMETERS_PER_BODY)
    f_lin[list(MASS)], f_ang[list(MASS)] = lin + w * v, v * v
    f_lin[list(FIRST_MOMENT)], f_ang[list(FIRST_MOMENT)] = a + w * w, lin + 2 * w * v
    f_ang[list(INERTIA)] = a + w * w  # a unit entry of a symmetric I_o has spectral norm 1
    return f_lin, f_ang


def parameter_weights(robot, chain: tuple[Link, ...], velocity: np.ndarray | None = None,
                      acceleration: np.ndarray | None = None, gravity: bool = True) -> np.ndarray:
    """(n, 10, n): bound of |d tau_i / d pi_jk| over the state bounds (or |qd| <= velocity,
    |qdd| <= acceleration, with or without gravity), for body j, parameter k (written in the
    frames of `chain`)."""
    n = robot.dof
    w, v, a, lin = motion_bounds(robot, chain, velocity, acceleration, gravity)
    norms = Norms(robot, chain)
    out = np.zeros((n, PARAMETERS_PER_BODY, n))
    for j in range(n):
        f_lin, f_ang = force_bounds(w[j], v[j], a[j], lin[j])
        reach = 0.0  # bound of the distance from joint i's origin to body j's origin
        i, child = j, None
        while i >= 0:
            if child is not None:  # moving up from `child` to i: the child's placement offset
                reach += norms.offset(child)
            out[j, :, i] = f_lin if chain[i].prismatic else f_ang + reach * f_lin
            child, i = i, chain[i].parent
    return out


def part_weights(robot, chain: tuple[Link, ...]) -> dict[str, np.ndarray]:
    """Part -> (n, 10, n) bound of how much parameter k of body j moves row i of the part's
    measure (forms/parts.py: Part.unit), from the torque's bounds at the part's states:
    gravity is rnea(q, 0, 0); sum_j |dM_ij| the most |dM qdd|_i reaches for |qdd_j| <= 1 without
    gravity; the Coriolis vector rnea(q, qd, 0) without gravity; and sum_j |dC_ij| at |qd| <= V,
    the most |dC(qd) x|_i for |x_j| <= 1, which is the bilinear form Gamma(x, qd) =
    (c(x + qd) - c(x - qd)) / 4, so at most half the Coriolis vector's bound at |qd| <= 1 + V."""
    n = robot.dof
    zero, one = np.zeros(n), np.ones(n)
    velocity = np.array([j.velocity for j in robot.joints])
    return {
        "gravity": parameter_weights(robot, chain, zero, zero, gravity=True),
        "mass_matrix": parameter_weights(robot, chain, zero, one, gravity=False),
        "coriolis": parameter_weights(robot, chain, velocity, zero, gravity=False),
        "coriolis_matrix": 0.5 * parameter_weights(robot, chain, 1.0 + velocity, zero, gravity=False),
    }

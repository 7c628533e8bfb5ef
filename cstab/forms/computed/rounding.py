"""A derived bound on the computed form's rounding error, from norms of RNEA's 3-vectors.

Magnitude arithmetic on the flat program (program.rounding_bound) forgets that rotations
preserve lengths, so along a chain its bounds grow by up to 2 per link. Here every vector
of the recursion (velocities, accelerations, forces) carries two numbers: N, a bound on the
2-norm of its exact value, and E, a bound on the 2-norm of the error of its computed value.
Each step of the program's recursion (model/recursion.py, in `Balls`), in the order the
program performs it, maps (N, E) with the standard model fl(a op b) = (a op b)(1 + d),
|d| <= u, and gamma_k = k u / (1 - k u) for a dot product of k terms:

    rotation R (entries off by rho in Frobenius norm): N' = N, E' = E + rho (N + E) + sqrt3 g3 (1 + rho)(N + E)
    a + b:  N' = Na + Nb,  E' = Ea + Eb + u (Na + Nb + Ea + Eb)
    a x b:  N' = Na Nb,    E' = Na Eb + Ea Nb + Ea Eb + sqrt3 g2 (Na + Ea)(Nb + Eb)
    M x (constant matrix): N' = |M|_2 N, E' = |M|_2 E + rho_M (N + E) + g3 |M|_F (N + E)

A fused multiply-add rounds once where this counts two roundings, so it only does better.
Constants are exact in double (the program's own numbers) and rounded once in float; cos
and sin enter with the sincos template's error. The bound holds for every q in the ranges
and every |qd|, |qdd| within the state bounds; compile.py keeps the smaller of this and the
flat program's bound, both derived.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...model.recursion import Arithmetic, Load, rnea
from .frames import SNAP, Frames, moved, snap
from .symbolic import link_placement

ROOT3 = math.sqrt(3.0)
REGROUPING = 64 * 2.0**-53  # relative error of a regrouped parameter, computed in float64


@dataclass(frozen=True)
class Ball:
    """A vector's exact norm bound N and computed-error bound E."""

    n: float
    e: float = 0.0


class Rounding:
    """The error model of one real type: unit roundoff u, and what constants and sincos cost."""

    def __init__(self, unit: float, constants_rounded: bool):
        self.u = unit
        self.const = unit if constants_rounded else 0.0  # relative error of a stored constant
        # inertial parameters: regrouped in float64 (a few rigid transforms), then stored
        self.param = self.const + REGROUPING
        self.g2 = 2 * unit / (1 - 2 * unit)
        self.g3 = 3 * unit / (1 - 3 * unit)

    def add(self, a: Ball, b: Ball) -> Ball:
        return Ball(a.n + b.n, a.e + b.e + self.u * (a.n + b.n + a.e + b.e))

    def sub(self, a: Ball, b: Ball) -> Ball:
        return self.add(a, b)

    def cross(self, a: Ball, b: Ball) -> Ball:
        return Ball(a.n * b.n, a.n * b.e + a.e * b.n + a.e * b.e + ROOT3 * self.g2 * (a.n + a.e) * (b.n + b.e))

    def rotate(self, x: Ball, rho: float) -> Ball:
        """An orthonormal matrix whose computed entries are off by rho (Frobenius) times x."""
        whole = x.n + x.e
        return Ball(x.n, x.e + rho * whole + ROOT3 * self.g3 * (1 + rho) * whole)

    def matrix(self, m: np.ndarray, x: Ball) -> Ball:
        """A constant matrix of inertial parameters times x."""
        frobenius = float(np.linalg.norm(m))
        return self.matrix_norms(float(np.linalg.norm(m, 2)), frobenius, self.param * frobenius, x)

    def matrix_norms(self, spectral: float, frobenius: float, entry_error: float, x: Ball) -> Ball:
        """A matrix of spectral norm <= `spectral` and Frobenius norm <= `frobenius`, its computed
        entries off by `entry_error` (Frobenius), times x."""
        whole = x.n + x.e
        return Ball(spectral * x.n, spectral * x.e + entry_error * whole + self.g3 * frobenius * whole)

    def scale(self, s: float, es: float, x: Ball) -> Ball:
        """Scalar s (|s| <= s, error <= es) times x."""
        whole = x.n + x.e
        return Ball(s * x.n, s * x.e + es * whole + self.u * (s + es) * whole)

    def constant(self, v, change: float = ROOT3 * SNAP) -> Ball:
        """A constant vector, rounded once, `change` [its units] from the model's (snapping: at
        most SNAP an entry)."""
        norm = float(np.linalg.norm(v))
        return Ball(norm, self.const * norm + change)

    def placement_rho(self, change: float = 3.0 * SNAP) -> float:
        """A constant rotation: entries rounded once (Frobenius sqrt3 const), and `change`
        (Frobenius) from the model's (snapping: at most SNAP an entry, 3 SNAP in all)."""
        return ROOT3 * self.const + change

    def joint_rho(self, axis: np.ndarray, trig_error: float) -> float:
        """The joint rotation from cos and sin off by trig_error: four entries about a coordinate
        axis; Rodrigues' nine entries, each within 2 e + 12 u, otherwise."""
        if np.count_nonzero(axis) == 1:
            return 2.0 * trig_error
        return 3.0 * (2.0 * trig_error + 12.0 * self.u)


def _bound(flag, i: int, limit: float) -> float:
    """Joint i's bound of |qd| or |qdd|: its state bound (flag True), 0 (False), or flag[i]."""
    if isinstance(flag, bool):
        return limit if flag else 0.0
    return float(flag[i])


class Balls(Arithmetic):
    """The chain in (N, E) balls under one error model `r` (model/recursion.py's arithmetic of
    this bound): a vector is a `Ball`, a scalar too (its bound and its error), a rotation rho (the
    Frobenius error of its computed entries); an inertia is (spectral norm, Frobenius norm,
    entries' error). A load is any in the payload's box: the inputs exact as given (|m| <= M,
    |c| <= R), and I_c positive semi-definite with trace <= 2 M R², so its spectral and
    Frobenius norms are <= 2 M R²."""

    def __init__(self, robot, frames: Frames, parameters: np.ndarray, held: dict[int, float], r: Rounding,
                 trig_errors: np.ndarray, payload=None, velocity=True, acceleration=True, gravity: bool = True):
        self.links, self.frames, self.parameters, self.held, self.r = frames.links, frames, parameters, held, r
        self.joints, self.trig_errors, self.payload = robot.joints, trig_errors, payload
        self.velocity, self.acceleration = velocity, acceleration
        self.g = r.constant(snap(robot.gravity), moved(robot.gravity, snap(robot.gravity))) if gravity else Ball(0.0)

    def zero(self):
        return Ball(0.0)

    def add(self, a, b):
        return self.r.add(a, b)

    def sub(self, a, b):
        return self.r.sub(a, b)

    def cross(self, a, b):
        return self.r.cross(a, b)

    def scale(self, s, x):
        return self.r.scale(s.n, s.e, x)

    def turn(self, rotation, x):
        return self.r.rotate(x, rotation)

    def turn_back(self, rotation, x):
        return self.r.rotate(x, rotation)

    def placement(self, i: int) -> tuple:
        link = self.links[i]
        return self.r.placement_rho(link.rotation_error), self.r.constant(link.translation, link.translation_error)

    def axis(self, i: int):
        return Ball(1.0, self.r.const + self.links[i].axis_error)

    def displacement(self, i: int):
        joint = self.joints[i]
        return Ball(abs(self.held[i]) if i in self.held else max(abs(joint.lower), abs(joint.upper)))

    def joint_rotation(self, i: int):
        # a snapped axis moves Rodrigues' I + s K + (1 - c) K^2 by at most 8 |d axis| (Frobenius)
        link = self.links[i]
        turn = self.r.placement_rho() if i in self.held else self.r.joint_rho(link.axis, float(self.trig_errors[i]))
        return turn + 8 * link.axis_error

    def rates(self, i: int) -> tuple:
        joint = self.joints[i]
        return Ball(_bound(self.velocity, i, joint.velocity)), Ball(_bound(self.acceleration, i, joint.acceleration))

    def base_acceleration(self):
        return self.g

    def body(self, i: int) -> tuple:
        params, r = self.parameters[i], self.r
        m = abs(float(params[0]))
        h = float(np.linalg.norm(params[1:4]))
        io = np.array([[params[4], params[5], params[7]], [params[5], params[6], params[8]],
                       [params[7], params[8], params[9]]])
        frobenius = float(np.linalg.norm(io))
        spectral = float(np.linalg.norm(io, 2))
        return Ball(m, r.param * m), Ball(h, r.param * h), (spectral, frobenius, r.param * frobenius)

    def inertia(self, inertia, x):
        return self.r.matrix_norms(*inertia, x)

    def load(self, i: int) -> Load | None:
        spec = self.payload
        if spec is None or i != spec.joint:
            return None
        rotation, translation = link_placement(self.frames, spec)
        max_mass, radius = spec.box
        trace = 2 * max_mass * radius**2
        return Load(Ball(max_mass), Ball(radius), (trace, trace, 0.0), self.r.placement_rho(),
                    self.r.constant(translation), not np.array_equal(rotation, np.eye(3)))

    def project(self, i: int, x):
        """The error of u . x: x's, the dot product's rounding and the stored axis's."""
        return x.e + self.r.g3 * (x.n + x.e) + self.r.const * (x.n + x.e)


def rounding_bound(robot, frames: Frames, parameters: np.ndarray, held: dict[int, float], unit: float,
                   constants_rounded: bool, trig_errors: np.ndarray, payload=None, velocity=True,
                   acceleration=True, gravity: bool = True) -> np.ndarray:
    """(n,) bound of |computed - exact| torque per joint [N·m or N] of the program that
    symbolic.rnea_expression builds from these frames and parameters (and flags, and `payload`:
    a PayloadSpec, its load anywhere in the box), evaluated with unit roundoff `unit`;
    trig_errors (n,) bounds the error of each joint's computed cos and sin. `velocity` and
    `acceleration` are True (the state bounds), False (0) or (n,) bounds of |qd| and |qdd|.
    With unit 0 it is the model's own error: what snapping placements within SNAP and
    regrouping the parameters in float64 change (model_error). The recursion is the program's
    own (model/recursion.rnea), in balls (`Balls`)."""
    balls = Balls(robot, frames, parameters, held, Rounding(unit, constants_rounded), trig_errors, payload,
                  velocity, acceleration, gravity)
    return np.array(rnea(balls))


def part_flags(robot, part: str) -> tuple[dict, float]:
    """(rounding_bound's flags, scale): each part as RNEA with these flags, its row measure
    (symbolic.row_measure) bounded by scale times the torque's at those state bounds. Gravity and
    the Coriolis vector are RNEA (their programs too: compile.BALL_PARTS); sum_j |dM_ij| is the
    most |dM x|_i reaches for |x_j| <= 1 (qdd bound 1, no velocity or gravity); sum_j |dC_ij| at
    |qd| <= V is half the Coriolis vector's at |qd| <= 1 + V (the bilinear form of
    parameters.part_weights)."""
    n = robot.dof
    velocity = np.array([j.velocity for j in robot.joints])
    return {
        "torque": ({}, 1.0),
        "gravity": ({"velocity": False, "acceleration": False}, 1.0),
        "mass_matrix": ({"velocity": False, "acceleration": np.ones(n), "gravity": False}, 1.0),
        "coriolis": ({"acceleration": False, "gravity": False}, 1.0),
        "coriolis_matrix": ({"velocity": 1.0 + velocity, "acceleration": False, "gravity": False}, 0.5),
    }[part]


def model_error(robot, frames: Frames, parameters: np.ndarray, held: dict[int, float], part: str = "torque",
                payload=None) -> np.ndarray:
    """(n,) derived bound of how far the program's exact arithmetic lies from Pinocchio's model in
    `part`'s row measure: placements snapped within SNAP (frames.py), parameters regrouped in
    float64 (REGROUPING). The flat running error bound counts rounding only, so this is added
    to it; the vector-norm bound counts both already."""
    flags, scale = part_flags(robot, part)
    return scale * rounding_bound(robot, frames, parameters, held, 0.0, False, np.zeros(robot.dof), payload, **flags)

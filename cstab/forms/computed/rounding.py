"""A derived bound on the computed form's rounding error, from norms of RNEA's 3-vectors.

Magnitude arithmetic on the flat program (program.rounding_bound) forgets that rotations
preserve lengths, so along a chain its bounds grow by up to 2 per link. Here every vector
of the recursion (velocities, accelerations, forces) carries two numbers: N, a bound on the
2-norm of its exact value, and E, a bound on the 2-norm of the error of its computed value.
Each step of symbolic.rnea_expression, in the order the program performs it, maps (N, E)
with the standard model fl(a op b) = (a op b)(1 + d), |d| <= u, and gamma_k = k u / (1 - k u)
for a dot product of k terms:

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


def payload_force(r: Rounding, spec, rotation: np.ndarray, translation: np.ndarray, v: Ball, w: Ball, a: Ball,
                  dw: Ball) -> tuple[Ball, Ball]:
    """(f_lin, f_ang) of symbolic.payload_force, step by step, for any load in spec's box: the
    inputs are exact as given (|m| <= M, |c| <= R), and I_c positive semi-definite with trace
    <= 2 M R², so its spectral and Frobenius norms are <= 2 M R²."""
    turned = not np.array_equal(rotation, np.eye(3))
    max_mass, radius = spec.box
    c = r.add(r.rotate(Ball(radius), r.placement_rho()) if turned else Ball(radius),
              r.constant(translation))
    acc = r.add(r.add(r.add(a, r.cross(w, v)), r.cross(dw, c)), r.cross(w, r.cross(w, c)))
    force = r.scale(max_mass, 0.0, acc)
    if turned:
        w, dw = r.rotate(w, r.placement_rho()), r.rotate(dw, r.placement_rho())
    trace = 2 * max_mass * radius**2
    moment = r.add(r.matrix_norms(trace, trace, 0.0, dw), r.cross(w, r.matrix_norms(trace, trace, 0.0, w)))
    if turned:
        moment = r.rotate(moment, r.placement_rho())
    return force, r.add(moment, r.cross(c, force))


def body_force(r: Rounding, params: np.ndarray, v: Ball, w: Ball, a: Ball, dw: Ball) -> tuple[Ball, Ball]:
    """(f_lin, f_ang) of symbolic.body_force, step by step."""
    m = abs(float(params[0]))
    h = Ball(float(np.linalg.norm(params[1:4])), r.param * float(np.linalg.norm(params[1:4])))
    io = np.array([[params[4], params[5], params[7]], [params[5], params[6], params[8]],
                   [params[7], params[8], params[9]]])
    em = r.param * m
    h_w = r.cross(h, w)
    f_lin = r.add(r.sub(r.scale(m, em, a), r.cross(h, dw)), r.cross(w, r.sub(r.scale(m, em, v), h_w)))
    spin = r.add(r.matrix(io, w), r.cross(h, v))
    f_ang = r.sub(r.add(r.add(r.matrix(io, dw), r.cross(h, a)), r.cross(w, spin)), r.cross(v, h_w))
    return f_lin, f_ang


def _bound(flag, i: int, limit: float) -> float:
    """Joint i's bound of |qd| or |qdd|: its state bound (flag True), 0 (False), or flag[i]."""
    if isinstance(flag, bool):
        return limit if flag else 0.0
    return float(flag[i])


def rounding_bound(robot, frames: Frames, parameters: np.ndarray, held: dict[int, float], unit: float,
                   constants_rounded: bool, trig_errors: np.ndarray, payload=None, velocity=True,
                   acceleration=True, gravity: bool = True) -> np.ndarray:
    """(n,) bound of |computed - exact| torque per joint [N·m or N] of the program that
    symbolic.rnea_expression builds from these frames and parameters (and flags, and `payload`:
    a PayloadSpec, its load anywhere in the box), evaluated with unit roundoff `unit`;
    trig_errors (n,) bounds the error of each joint's computed cos and sin. `velocity` and
    `acceleration` are True (the state bounds), False (0) or (n,) bounds of |qd| and |qdd|.
    With unit 0 it is the model's own error: what snapping placements within SNAP and
    regrouping the parameters in float64 change (model_error)."""
    r = Rounding(unit, constants_rounded)
    chain = frames.links
    n = robot.dof
    zero = Ball(0.0)
    g = r.constant(snap(robot.gravity), moved(robot.gravity, snap(robot.gravity))) if gravity else zero
    vel, ang, acc, dang, fl, fa, rho = [], [], [], [], [], [], []
    for i, link in enumerate(chain):
        joint = robot.joints[i]
        if link.parent < 0:
            pv, pw, pa, pdw = zero, zero, g, zero
        else:
            p = link.parent
            pv, pw, pa, pdw = vel[p], ang[p], acc[p], dang[p]
        pp = r.constant(link.translation, link.translation_error)
        rp = r.placement_rho(link.rotation_error)
        v, w = r.rotate(r.sub(pv, r.cross(pp, pw)), rp), r.rotate(pw, rp)
        a, dw = r.rotate(r.sub(pa, r.cross(pp, pdw)), rp), r.rotate(pdw, rp)
        qd, qdd = _bound(velocity, i, joint.velocity), _bound(acceleration, i, joint.acceleration)
        axis = Ball(1.0, r.const + link.axis_error)
        if link.prismatic:
            slide = abs(held[i]) if i in held else max(abs(joint.lower), abs(joint.upper))
            t = r.scale(slide, 0.0, axis)
            v, a = r.sub(v, r.cross(t, w)), r.sub(a, r.cross(t, dw))
            a = r.add(r.add(a, r.scale(qdd, 0.0, axis)), r.scale(qd, 0.0, r.cross(w, axis)))
            v = r.add(v, r.scale(qd, 0.0, axis))
            rho.append(0.0)
        else:
            # a snapped axis moves Rodrigues' I + s K + (1 - c) K^2 by at most 8 |d axis| (Frobenius)
            turn = r.placement_rho() if i in held else r.joint_rho(link.axis, float(trig_errors[i]))
            rj = turn + 8 * link.axis_error
            v, w, a, dw = r.rotate(v, rj), r.rotate(w, rj), r.rotate(a, rj), r.rotate(dw, rj)
            a = r.add(a, r.scale(qd, 0.0, r.cross(v, axis)))
            dw = r.add(r.add(dw, r.scale(qdd, 0.0, axis)), r.scale(qd, 0.0, r.cross(w, axis)))
            w = r.add(w, r.scale(qd, 0.0, axis))
            rho.append(rj)
        f, t = body_force(r, parameters[i], v, w, a, dw)
        if payload is not None and i == payload.joint:
            pf, pt = payload_force(r, payload, *link_placement(frames, payload), v, w, a, dw)
            f, t = r.add(f, pf), r.add(t, pt)
        vel.append(v), ang.append(w), acc.append(a), dang.append(dw), fl.append(f), fa.append(t)
    tau = np.zeros(n)
    for i in reversed(range(n)):
        link = chain[i]
        f, t = fl[i], fa[i]
        own = f if link.prismatic else t
        tau[i] = own.e + r.g3 * (own.n + own.e) + r.const * (own.n + own.e)
        if link.parent < 0:
            continue
        if link.prismatic:
            joint = robot.joints[i]
            slide = abs(held[i]) if i in held else max(abs(joint.lower), abs(joint.upper))
            t = r.add(t, r.cross(r.scale(slide, 0.0, Ball(1.0, r.const + link.axis_error)), f))
        else:
            f, t = r.rotate(f, rho[i]), r.rotate(t, rho[i])
        rp = r.placement_rho(link.rotation_error)
        pl = r.rotate(f, rp)
        pa = r.add(r.rotate(t, rp), r.cross(r.constant(link.translation, link.translation_error), pl))
        p = link.parent
        fl[p], fa[p] = r.add(fl[p], pl), r.add(fa[p], pa)
    return tau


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

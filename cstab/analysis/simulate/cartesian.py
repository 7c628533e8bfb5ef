"""Cartesian impedance control on a built-in circle at the tool frame (issue 33), on Pinocchio's aba.

The law, per control period, from the tool frame's pose T (rotation R [1], origin p [m]), its
world-aligned Jacobian J (6, n) and J̇ q̇ (6,) [m/s², rad/s²], and the inverse dynamics
tau(q, qd, qdd) = M qdd + c + g [N·m or N]:

    e    = (p_d - p, 1/2 sum_i r_i x r_d,i)            position [m] and orientation [rad] error
    F    = K e + D (xd_d - J qd)                         the impedance's wrench [N, N·m]
    qdd* = J^T (J J^T)^-1 (xdd_d - J̇ q̇)                 the task acceleration's least-norm joint one
    tau  = J^T F + tau(q, qd, qdd*) + (I - J^T (J J^T)^-1 J) (-D_n qd)

(r_i, r_d,i: the columns of R and R_d; the orientation error is sin(angle) times the axis of
R_d R^T, with no trigonometry.) The feed-forward M qdd* + c + g is the form's own inverse
dynamics of the task acceleration; it needs no operational-space inertia Lambda (for a
6-joint arm M J^-1 = J^T Lambda, the same term). The null-space damping, last, acts on
redundant arms only (n > 6). K and D (6, 6) are constant, from the operational-space inertia
at the start pose: K = w^2 Lambda, D = 2 w Lambda (a double pole at -w there, in every task
direction); D_n = 2 w m (m: M's smallest eigenvalue there), a scalar, so that the projected
damping D_n (I - J^T (J J^T)^-1 J) is symmetric, only dissipates, and is stable sampled
(a joint damping per joint, projected, is neither: it drives the light wrist with the heavy
shoulder's rate).

`cartesian` reads pose, J, J̇ q̇ and the torque from the form; `cartesian-exact` from Pinocchio
(updateFramePlacements, getFrameJacobian, getFrameClassicalAcceleration, rnea).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...forms.computed.kinematics.check import reference
from ...model.robots import Robot
from .closed_loop import (
    KNOWN,
    PLAUSIBLE_SPEED,
    exact_inverse,
    min_jerk,
    step,
    table_inverse,
    torques,
)

CARTESIAN = ("cartesian", "cartesian-exact")
RADIUS = 0.05  # [m] the circle's radius
LAP = 2.0  # [s] one lap at --speed 1
REST = 0.5  # [s] held at the end at --speed 1
CANDIDATES = 64  # seeded start poses tried; the best-conditioned one is the circle's start
SEED = 33
SPACE = 6  # task dimensions: vx vy vz wx wy wz


@dataclass(frozen=True)
class CartesianPath:
    """Desired tool-frame motion sampled at the control instants t [s]: one lap of a circle in the
    base x-y plane from the start pose q0, the orientation held at the start pose's."""

    frame: str
    t: np.ndarray  # (N,) [s]
    position: np.ndarray  # (N, 3) [m]
    velocity: np.ndarray  # (N, 6) [m/s, rad/s]
    acceleration: np.ndarray  # (N, 6) [m/s², rad/s²]
    rotation: np.ndarray  # (3, 3) held
    q0: np.ndarray  # (n,) the start pose [rad or m], at rest
    radius: float  # [m]
    lap: float  # [s]


@dataclass(frozen=True)
class Gains:
    """The impedance: stiffness (6, 6) [N/m, N·m/rad], damping (6, 6) [N·s/m, N·m·s/rad], the
    null-space damping D_n [N·m·s/rad] (zero on an arm of at most 6 joints)."""

    stiffness: np.ndarray
    damping: np.ndarray
    null_damping: float


Kinematics = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]  # (T, J, J̇q̇)


def pinocchio_kinematics(robot: Robot, frame: str) -> Kinematics:
    """(q, qd) -> (T (4, 4), J (6, n), J̇ q̇ (6,)) of `frame` by Pinocchio, world-aligned."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    fid = model.getFrameId(frame)
    zero = np.zeros(model.nv)

    def kinematics(q, qd):
        config = robot.configuration_of(q)
        pin.forwardKinematics(model, data, config, qd, zero)
        pin.updateFramePlacement(model, data, fid)
        pin.computeJointJacobians(model, data, config)
        jac = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
        return data.oMf[fid].homogeneous.copy(), np.array(jac), np.array(acc)

    return kinematics


def form_kinematics(form, frame: str) -> Kinematics:
    """The same from the form's frame programs (form.pose, .jacobian, .jacobian_dot_qd), as its header computes them."""
    return lambda q, qd: (form.pose(q, frame), form.jacobian(q, frame), form.jacobian_dot_qd(q, qd, frame))


def start_pose(robot: Robot, frame: str) -> np.ndarray:
    """The circle's start: of seeded poses in the middle half of every joint's range, the one whose
    Jacobian's smallest singular value is largest (far from a singularity), by Pinocchio."""
    if robot.dof < SPACE:
        raise InputError(f" {robot.name} has {robot.dof} joints: Cartesian impedance on pose and orientation needs at "
                         f"least {SPACE}", "controllers")
    rng = np.random.default_rng(SEED)
    lower = np.array([j.lower for j in robot.joints])
    upper = np.array([j.upper for j in robot.joints])
    centre, half = 0.5 * (lower + upper), 0.25 * np.minimum(upper - lower, 2 * math.pi)
    q = centre + half * rng.uniform(-1.0, 1.0, (CANDIDATES, robot.dof))
    jac = reference(robot, frame, q, np.zeros_like(q))["jacobian"]
    return q[int(np.argmax(np.linalg.svd(jac, compute_uv=False)[:, -1]))]


def circle(robot: Robot, frame: str, speed: float = 1.0, dt: float = 1e-3, radius: float = RADIUS) -> CartesianPath:
    """One lap of a circle of `radius` [m] in the base x-y plane through the frame's origin at the
    start pose, LAP / speed seconds (a minimum-jerk angle: at rest at both ends), then REST / speed
    seconds held; the orientation the start pose's."""
    if not speed > 0:
        raise InputError(f" {speed}: must be positive", "speed")
    q0 = start_pose(robot, frame)
    pose = reference(robot, frame, q0[None], np.zeros((1, robot.dof)))["pose"][0]
    lap = LAP / speed
    t = np.arange(0.0, lap + REST / speed + dt / 2, dt)
    s = np.array([min_jerk(x / lap) for x in t])  # (N, 3): s, ds/dx, d²s/dx²
    phi, dphi, ddphi = 2 * math.pi * s[:, 0], 2 * math.pi * s[:, 1] / lap, 2 * math.pi * s[:, 2] / lap**2
    cos, sin, zero = np.cos(phi), np.sin(phi), np.zeros_like(phi)
    position = pose[:3, 3] + radius * np.stack([cos - 1.0, sin, zero], axis=1)
    velocity = np.zeros((len(t), SPACE))
    acceleration = np.zeros((len(t), SPACE))
    velocity[:, :3] = radius * dphi[:, None] * np.stack([-sin, cos, zero], axis=1)
    acceleration[:, :3] = (radius * ddphi[:, None] * np.stack([-sin, cos, zero], axis=1)
                           - radius * dphi[:, None] ** 2 * np.stack([cos, sin, zero], axis=1))
    return CartesianPath(frame, t, position, velocity, acceleration, pose[:3, :3].copy(), q0, radius, lap)


def gains(robot: Robot, path: CartesianPath, omega: float) -> Gains:
    """Gains of a double pole at -omega [rad/s] for the start pose's operational-space inertia
    Lambda = (J M^-1 J^T)^-1 (K = omega^2 Lambda, D = 2 omega Lambda: the task's closed loop
    (s + omega)^2 there, in every direction alike however Lambda couples them), and the null
    space's damping 2 omega m (m: M's smallest eigenvalue there)."""
    import pinocchio as pin

    jac = reference(robot, path.frame, path.q0[None], np.zeros((1, robot.dof)))["jacobian"][0]
    minv = np.asarray(pin.computeMinverse(robot.model, robot.model.createData(), robot.configuration_of(path.q0)))
    minv = np.triu(minv) + np.triu(minv, 1).T
    lam = np.linalg.inv(jac @ minv @ jac.T)
    lam = 0.5 * (lam + lam.T)
    null = 2 * omega * float(np.linalg.eigvalsh(np.linalg.inv(minv))[0]) if robot.dof > SPACE else 0.0
    return Gains(omega**2 * lam, 2 * omega * lam, null)


def orientation_error(rotation: np.ndarray, desired: np.ndarray) -> np.ndarray:
    """1/2 sum_i r_i x r_d,i (3,): sin(angle) times the axis of R_d R^T, in base axes [rad for small angles]."""
    return 0.5 * np.cross(rotation.T, desired.T).sum(axis=0)


def control(q, qd, kinematics: Kinematics, inverse, path: CartesianPath, k: int, g: Gains) -> np.ndarray:
    """The law of the module docstring at instant k of the path: the torque [N·m or N] (n,)."""
    pose, jac, jdqd = kinematics(q, qd)
    error = np.concatenate([path.position[k] - pose[:3, 3], orientation_error(pose[:3, :3], path.rotation)])
    wrench = g.stiffness @ error + g.damping @ (path.velocity[k] - jac @ qd)
    gram = jac @ jac.T
    qdd = jac.T @ np.linalg.solve(gram, path.acceleration[k] - jdqd)
    damped = g.null_damping * qd
    null = -(damped - jac.T @ np.linalg.solve(gram, jac @ damped))  # (I - J^T (J J^T)^-1 J) (-D_n qd)
    return jac.T @ wrench + np.asarray(inverse(q, qd, qdd)) + null


def simulate(robot: Robot, kinematics: Kinematics, inverse, path: CartesianPath, plant, omega: float = 20.0,
             substeps: int = 4) -> dict:
    """Run the Cartesian impedance controller along the path from rest at q0; return the tool frame's
    position error [m] (rms, max of its norm), orientation error [rad] (rms, max of the angle of
    R_d R^T), the peak torques and their time series. The errors are measured by Pinocchio's pose
    of the arm's actual q, whichever kinematics the controller reads."""
    g = gains(robot, path, omega)
    truth = pinocchio_kinematics(robot, path.frame)
    data = plant.model.createData()
    n, count = robot.dof, len(path.t)
    dt = float(path.t[1] - path.t[0])
    q, v = path.q0.copy(), np.zeros(n)
    position = np.full((count, 3), np.nan)  # rows after a divergence stay NaN
    angle = np.full(count, np.nan)
    torque = np.full((count, n), np.nan)
    speed = np.array([j.velocity for j in robot.joints])
    for k in range(count):
        tau = control(q, v, kinematics, inverse, path, k, g)
        pose = truth(q, v)[0]
        position[k] = pose[:3, 3] - path.position[k]
        angle[k] = rotation_angle(path.rotation @ pose[:3, :3].T)
        torque[k] = tau
        q, v = step(robot, plant, data, q, v, tau, dt, substeps)
        if not (np.all(np.isfinite(q)) and np.all(np.abs(v) <= PLAUSIBLE_SPEED * speed)
                and np.linalg.norm(position[k]) <= PLAUSIBLE_DISTANCE):
            break  # diverged
    distance = np.linalg.norm(position, axis=1)
    finite = bool(np.all(np.isfinite(distance)))
    return {
        "position_rms": float(np.sqrt(np.mean(distance**2))) if finite else math.inf,
        "position_max": float(distance.max()) if finite else math.inf,
        "orientation_rms": float(np.sqrt(np.mean(angle**2))) if finite else math.inf,
        "orientation_max": float(angle.max()) if finite else math.inf,
        **torques(robot, torque, finite),
        "_position_error": position,
        "_orientation_error": angle,
    }


PLAUSIBLE_DISTANCE = 10.0  # [m] a tool this far from its circle has diverged


def rotation_angle(rotation: np.ndarray) -> float:
    """The angle [rad] of a rotation matrix, from its trace (clipped: rounding may leave [-1, 1])."""
    return float(np.arccos(np.clip(0.5 * (np.trace(rotation) - 1.0), -1.0, 1.0)))


def describe(path: CartesianPath, speed: float) -> str:
    """One line saying the path: its frame, radius, lap and start pose."""
    return (f"circle of {path.radius * 100:g} cm radius in the base x-y plane at {path.frame}, {path.lap:g} s a lap "
            f"(speed {speed:g}), from q0 = [{', '.join(f'{x:.3f}' for x in path.q0)}] at rest")


def run_all(robot: Robot, table, path: CartesianPath, plant, controllers=CARTESIAN, progress=None, load=None,
            omega: float = 20.0, substeps: int = 4) -> dict:
    """The Cartesian controllers on the same path and plant, keyed by controller; progress(done, total).
    cartesian reads the table's frame `path.frame` and its torque, cartesian-exact Pinocchio's; with
    `load` (closed_loop.plant_load), each again knowing it: <controller>+load (the table's loaded
    torque; rnea with the load attached)."""
    from ...model.payload import attached

    runs = [(name, None) for name in controllers]
    if load is not None:
        runs += [(name + KNOWN, load) for name in controllers]
    out = {}
    for done, (name, known) in enumerate(runs, start=1):
        if name.removesuffix(KNOWN) == "cartesian-exact":
            kinematics = pinocchio_kinematics(robot, path.frame)
            inverse = exact_inverse(robot, None if known is None else attached(robot, table.payload, known))
        else:
            kinematics, inverse = form_kinematics(table, path.frame), table_inverse(table, robot, known)
        out[name] = simulate(robot, kinematics, inverse, path, plant, omega=omega, substeps=substeps)
        if progress is not None:
            progress(done, len(runs))
    return out

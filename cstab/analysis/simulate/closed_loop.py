"""Closed-loop tracking with table-based inverse dynamics (memo figures 4, 9 and 10), on Pinocchio's aba."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import DataError, GainsError, InputError
from ...fit.motion import check_units
from ...model.dynamics import Dynamics
from ...model.robots import Robot

CONTROLLERS = ("pd", "feedforward", "inverse", "exact")
GAIN_CONTROLLERS = ("lqr", "scheduled")  # figure 9 with LQR gains: a gains table's (forms/gains), simulate --gains


@dataclass(frozen=True)
class Trajectory:
    """Desired q(t), qd(t), qdd(t) sampled at the control instants t [s]."""

    t: np.ndarray  # (N,)
    q: np.ndarray  # (N, n) [rad or m]
    qd: np.ndarray  # (N, n)
    qdd: np.ndarray  # (N, n)


@dataclass(frozen=True)
class Plant:
    """The simulated arm: Pinocchio model with optional payload and friction the controllers do not know."""

    model: object
    viscous: np.ndarray  # (n,) [N·m·s/rad or N·s/m]
    coulomb: np.ndarray  # (n,) [N·m or N]
    friction: object = None  # a fitted robot's identified friction (friction.Friction): the arm has it too
    form: object = None  # a form whose forward dynamics plays the arm instead of aba (simulate --plant)
    load: object = None  # the load (model.payload.Payload) that form carries, where it takes one


def point_to_point(robot: Robot, speed: float = 1.0, dt: float = 1e-3, move: float = 2.0) -> Trajectory:
    """Minimum-jerk moves of every joint out and back across its range, each `move / speed` seconds."""
    if not speed > 0:
        raise InputError(f" {speed}: must be positive", "speed")
    span = move / speed
    t = np.arange(0.0, 2 * span + 0.5 / speed + dt / 2, dt)
    start, end = [], []
    for j in robot.joints:
        if j.periodic:
            centre, half = 0.5 * (j.lower + j.upper), 1.0
        else:
            centre, half = 0.5 * (j.lower + j.upper), 0.3 * (j.upper - j.lower)
        start.append(centre - half)
        end.append(centre + half)
    start, end = np.array(start), np.array(end)
    q = np.empty((len(t), robot.dof))
    qd = np.empty_like(q)
    qdd = np.empty_like(q)
    for k, time in enumerate(t):
        if time <= span:
            s, sd, sdd, sign, base = *min_jerk(time / span), 1.0, start
        elif time <= 2 * span:
            s, sd, sdd, sign, base = *min_jerk((time - span) / span), -1.0, end
        else:
            s, sd, sdd, sign, base = 0.0, 0.0, 0.0, 1.0, start
        q[k] = base + sign * s * (end - start)
        qd[k] = sign * sd / span * (end - start)
        qdd[k] = sign * sdd / span**2 * (end - start)
    return Trajectory(t, q, qd, qdd)


def min_jerk(x: float) -> tuple[float, float, float]:
    """s(x), ds/dx, d²s/dx² of the minimum-jerk profile 10x³ - 15x⁴ + 6x⁵ on [0, 1] (x clipped to it)."""
    x = min(max(x, 0.0), 1.0)
    return 10 * x**3 - 15 * x**4 + 6 * x**5, 30 * x**2 - 60 * x**3 + 30 * x**4, 60 * x - 180 * x**2 + 120 * x**3


def from_csv(path: Path, robot: Robot, dt: float) -> Trajectory:
    """Rows t, q1..qn [, qd1..qdn, qdd1..qddn] (schemas/csv.md: an optional header names them);
    missing derivatives by central differences; resampled at dt."""
    from ...files.columns import names, read_rows

    n = robot.dof
    rows = read_rows(path, "--trajectory", (1 + n, 1 + 3 * n), f": t, q1..q{n}[, qd1..qd{n}, qdd1..qdd{n}]")
    if rows.header is None:
        data = rows.data
    else:
        if not rows.has("t", *names("q", n)):
            missing = [c for c in ("t", *names("q", n)) if c not in rows.header]
            raise DataError(f" {path}: the header names no column {', '.join(missing)} "
                            f"(t, q1..q{n}[, qd1..qd{n}, qdd1..qdd{n}])", "trajectory")
        blocks = [rows.column("t")[:, None], rows.block("q", n)]
        if rows.has(*names("qd", n), *names("qdd", n)):
            blocks += [rows.block("qd", n), rows.block("qdd", n)]
        data = np.hstack(blocks)
    if len(data) < 3:
        raise DataError(f"{path}: need >= 3 rows of t, q1..q{n} (or t, q, qd, qdd: {1 + 3 * n} columns)")
    if not np.all(np.isfinite(data)) or np.any(np.diff(data[:, 0]) <= 0):
        raise DataError(f"{path}: times must increase and values be finite")
    check_units(Path(path), robot, data[:, 1 : 1 + n], np.gradient(data[:, 1 : 1 + n], data[:, 0], axis=0)
                if data.shape[1] == 1 + n else data[:, 1 + n : 1 + 2 * n], "--trajectory")
    t = np.arange(data[0, 0], data[-1, 0] + dt / 2, dt)
    q = np.stack([np.interp(t, data[:, 0], data[:, 1 + i]) for i in range(n)], axis=1)
    if data.shape[1] == 1 + 3 * n:
        qd = np.stack([np.interp(t, data[:, 0], data[:, 1 + n + i]) for i in range(n)], axis=1)
        qdd = np.stack([np.interp(t, data[:, 0], data[:, 1 + 2 * n + i]) for i in range(n)], axis=1)
    else:
        qd = np.gradient(q, t, axis=0)
        qdd = np.gradient(qd, t, axis=0)
    return Trajectory(t, q, qd, qdd)


SPHERE = 0.02  # [m] radius of the simulated payload: a solid sphere at the last joint's origin


def plant_load(spec, mass: float):
    """The simulated payload (a solid sphere of `mass` [kg] at the last joint's origin) as the
    load a form built with `spec` (model.payload.PayloadSpec) takes: com and inertia in LINK's frame."""
    from ...model.payload import Payload

    moment = 0.4 * mass * SPHERE**2  # a sphere's inertia is the same in any axes
    com = -np.asarray(spec.rotation).T @ np.asarray(spec.translation)  # the joint's origin, seen from LINK
    return Payload(mass, tuple(com), (moment, 0.0, moment, 0.0, 0.0, moment))


def make_plant(robot: Robot, payload: float = 0.0, viscous: float = 0.0, coulomb: float = 0.0) -> Plant:
    """Pinocchio's model with `payload` [kg] at the last joint's origin and friction on every joint."""
    import pinocchio as pin

    for name, value in (("--load", payload), ("--viscous", viscous), ("--coulomb", coulomb)):
        if not (math.isfinite(value) and value >= 0):
            raise InputError(f"{name} {value}: must be zero or positive")
    model = robot.model.copy()
    if payload > 0:
        last = model.njoints - 1
        model.inertias[last] = model.inertias[last] + pin.Inertia.FromSphere(payload, SPHERE)
    n = robot.dof
    return Plant(model=model, viscous=np.full(n, viscous), coulomb=np.full(n, coulomb), friction=robot.friction)


PLANT = "@plant"  # suffix of a controller run on the --plant form instead of Pinocchio's aba


def form_plant(plant: Plant, form, robot: Robot, mass: float) -> Plant:
    """`plant` with `form`'s forward dynamics playing the arm (the same friction the controllers do not
    know; a load of `mass` [kg] as the form takes it, plant_load, where it was built with --payload)."""
    from dataclasses import replace

    if list(form.joint_names) != robot.joint_names:
        raise InputError(f"the plant form's joints {form.joint_names} are not the robot's {robot.joint_names}; "
                         "build it from the same robot (and --lock options)", "plant")
    if mass > 0 and form.payload is None:
        raise InputError(f": the form plays the arm without a load, and --load {mass:g} kg asks for one; build it "
                         "with --payload LINK (on the last moving body), or give no --load", "plant")
    return replace(plant, form=form, load=plant_load(form.payload, mass) if mass > 0 else None)


def plant_deviation(pinocchio: dict, form: dict) -> dict:
    """Per controller run on both plants: max |q_form - q_pinocchio| per joint over the run [rad or m]
    (inf where either run diverged), what the form's forward dynamics changes in the arm's motion."""
    out = {}
    for name, res in form.items():
        base = pinocchio.get(name.removesuffix(PLANT))
        if base is None or "_actual" not in res:
            continue
        gap = np.abs(res["_actual"] - base["_actual"])
        out[name] = ([float(x) for x in gap.max(axis=0)] if np.all(np.isfinite(gap)) else
                     [math.inf] * gap.shape[1])
    return out


def pd_gains(robot: Robot, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Figure 4: alpha = I_jj omega^2, beta = 2 sqrt(alpha I_jj), I_jj at the nominal configuration."""
    from ...reduce.economies import reference_values

    dyn = Dynamics(robot)
    values = dyn.evaluate(reference_values(robot)[None])[0]
    ids = dyn.coefficients.ids
    inertia = np.array([values[(ids[:, 0] == 1) & (ids[:, 1] == j) & (ids[:, 2] == j)][0] for j in range(robot.dof)])
    alpha = inertia * omega**2
    return alpha, 2 * np.sqrt(alpha * inertia)


def step(robot: Robot, plant: Plant, data, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float,
         substeps: int) -> tuple[np.ndarray, np.ndarray]:
    """The arm's state (q, v) after `dt` [s] under torque `tau` held constant, Pinocchio's aba with the
    plant's friction integrated by RK4 in `substeps` steps (`data`: plant.model.createData())."""
    import pinocchio as pin

    def accel(qq, vv):
        net = tau - plant.viscous * vv - plant.coulomb * np.tanh(vv / 1e-2)
        if plant.friction is not None:
            net = net - plant.friction.torque(vv)
        if plant.form is not None:  # the form's own M, c and g, factorised (forms/inverse.py)
            return plant.form.forward_dynamics(qq, vv, net, payload=plant.load)
        return np.asarray(pin.aba(plant.model, data, robot.configuration_of(qq), vv, net))

    h = dt / substeps
    for _ in range(substeps):
        a1 = accel(q, v)
        a2 = accel(q + 0.5 * h * v, v + 0.5 * h * a1)
        a3 = accel(q + 0.5 * h * (v + 0.5 * h * a1), v + 0.5 * h * a2)
        a4 = accel(q + h * (v + 0.5 * h * a2), v + h * a3)
        q = q + h * v + h * h / 6 * (a1 + a2 + a3)
        v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    return q, v


PLAUSIBLE_ERROR = 10.0  # a tracking error beyond 10 joint ranges is a divergence, not an error
PLAUSIBLE_SPEED = 100.0  # as is a speed of 100 times the velocity bound


def simulate(
    robot: Robot,
    inverse: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
    trajectory: Trajectory,
    plant: Plant,
    controller: str,
    omega: float = 20.0,
    feedback_share: float = 0.25,
    substeps: int = 4,
    q0: np.ndarray | None = None,
    gains=None,
) -> dict:
    """Run one controller along the trajectory; return actual q, torques and their errors.

    inverse(q, qd, qdd) -> torques is the table (or, for "exact", rnea). Control is held
    constant over each control period and the plant integrated with RK4 `substeps` times.
    `gains` (lqr and scheduled, figure 9 with LQR feedback): (K0 (n, 2n), K(q) -> (n, 2n)), the
    constant gain of the nominal pose and the table's look-up.
    """
    if controller not in CONTROLLERS + GAIN_CONTROLLERS:
        raise InputError(f"controller {controller!r}: choose from {', '.join(CONTROLLERS + GAIN_CONTROLLERS)}")
    if controller in GAIN_CONTROLLERS and gains is None:
        raise GainsError(f"controller {controller}: needs a gains table (simulate --gains G.h5)")
    data = plant.model.createData()
    n = robot.dof
    alpha, beta = pd_gains(robot, omega)
    small_alpha, small_beta = pd_gains(robot, omega * feedback_share)
    poles_alpha, poles_beta = omega**2, 2 * omega  # s^2 + beta s + alpha with a double pole at -omega
    t = trajectory.t
    dt = float(t[1] - t[0]) if len(t) > 1 else 1e-3
    q = (trajectory.q[0] if q0 is None else np.asarray(q0, float)).copy()
    v = trajectory.qd[0].copy() if q0 is None else np.zeros(n)
    actual = np.full_like(trajectory.q, np.nan)  # rows after a divergence stay NaN
    torque = np.full_like(trajectory.q, np.nan)
    span = np.array([j.upper - j.lower for j in robot.joints])
    speed = np.array([j.velocity for j in robot.joints])

    for k in range(len(t)):
        qd_des, q_des, qdd_des = trajectory.qd[k], trajectory.q[k], trajectory.qdd[k]
        e, ed = q_des - q, qd_des - v
        if controller == "pd":  # figure 4: the servo alone
            tau = alpha * e + beta * ed
        elif controller == "feedforward":  # figure 9: inverse torque plus small corrections
            tau = inverse(q, v, qdd_des) + small_alpha * e + small_beta * ed
        elif controller in GAIN_CONTROLLERS:  # figure 9 with the LQR gain: constant, or looked up at q
            K = gains[0] if controller == "lqr" else gains[1](q)
            tau = inverse(q, v, qdd_des) + K @ np.concatenate([e, ed])
        else:  # figure 10: errors fed into the inverse system
            tau = inverse(q, v, qdd_des + poles_beta * ed + poles_alpha * e)
        actual[k], torque[k] = q, tau
        q, v = step(robot, plant, data, q, v, tau, dt, substeps)
        if not (np.all(np.isfinite(q)) and np.all(np.abs(q_des - q) <= PLAUSIBLE_ERROR * span)
                and np.all(np.abs(v) <= PLAUSIBLE_SPEED * speed)):
            break  # diverged: the arm left any plausible region (or the numbers their range)
    err = trajectory.q - actual
    finite = bool(np.all(np.isfinite(err)))  # False after a divergence: its rows are NaN
    return {
        "rms": [float(x) for x in np.sqrt(np.mean(err**2, axis=0))] if finite else [math.inf] * n,
        "max": [float(x) for x in np.abs(err).max(axis=0)] if finite else [math.inf] * n,
        **torques(robot, torque, finite),
        "_actual": actual,
        "_error": err,
    }


def torques(robot: Robot, torque: np.ndarray, finite: bool) -> dict:
    """A run's peak torque per joint [N·m or N], whether it exceeds the joint's effort limit, whether
    the run diverged (not `finite`), and the torques (N, n) themselves (_torque)."""
    effort = np.array([j.effort if j.effort else np.inf for j in robot.joints])
    peak = np.abs(torque).max(axis=0)
    return {"peak_torque": [float(x) for x in peak], "effort_exceeded": [bool(p > e) for p, e in zip(peak, effort)],
            "diverged": not finite, "_torque": torque}


def exact_inverse(robot, model=None):
    """rnea at one state (Pinocchio's serial call: no thread pool for a single state), with a
    fitted robot's friction; of `model` (the robot's with a known load) where given."""
    import pinocchio as pin

    model = robot.model if model is None else model
    data = model.createData()
    friction = robot.friction

    def inverse(q, qd, qdd):
        tau = np.asarray(pin.rnea(model, data, robot.configuration_of(q), qd, qdd))
        return tau if friction is None else tau + friction.torque(qd)

    return inverse


def table_inverse(table, robot, load=None):
    """The table's torque at one state (carrying `load`, a Payload, where given), after checking
    it was built for this robot."""
    if list(table.joint_names) != robot.joint_names:
        raise InputError(
            f"the table's joints {table.joint_names} are not the robot's {robot.joint_names}; "
            "build the table from the same robot (and --lock options)"
        )
    return lambda q, qd, qdd: table.torque(q, qd, qdd, payload=load, native=False)


KNOWN = "+load"  # suffix of a controller whose inverse system knows the payload (simulate --load-known)


def table_gains(gains, robot) -> tuple[np.ndarray, Callable]:
    """(K0, K(q)) of a gains table (forms/gains) for the lqr and scheduled controllers: the exact
    LQR gain of the nominal pose (the reference, as pd's gains) for the table's weights, and the
    table's look-up; after checking it was built for this robot."""
    from ...forms.gains.lqr import exact_gains
    from ...reduce.economies import reference_values

    if list(gains.joint_names) != robot.joint_names:
        raise GainsError(f"the gains table's joints {gains.joint_names} are not the robot's {robot.joint_names}; "
                          "build it from the same robot (and --lock options)")
    nominal = exact_gains(robot, gains.weights, reference_values(robot)[None])[0]
    return nominal, lambda q: gains.gains(q)[0]


def run_all(robot, table, trajectory: Trajectory, plant: Plant, controllers=CONTROLLERS, progress=None,
            load=None, gains=None, **options) -> dict:
    """Every controller on the same trajectory and plant, keyed by controller; progress(done, total).
    With `load` (the plant's payload as the table takes it, plant_load), the model-based ones run
    again with their inverse system knowing it: <controller>+load (the table's loaded torque; rnea
    with the load attached for exact). `gains` (table_gains) drives lqr and scheduled."""
    from ...model.payload import attached

    runs = [(name, table_inverse(table, robot), exact_inverse(robot)) for name in controllers]
    if load is not None:
        known = exact_inverse(robot, attached(robot, table.payload, load))
        runs += [(name + KNOWN, table_inverse(table, robot, load), known) for name in controllers if name != "pd"]
    out = {}
    for done, (name, inverse, exact) in enumerate(runs, start=1):
        controller = name.removesuffix(KNOWN)
        out[name] = simulate(robot, exact if controller == "exact" else inverse, trajectory, plant, controller,
                             gains=gains, **options)
        if progress is not None:
            progress(done, len(runs))
    return out

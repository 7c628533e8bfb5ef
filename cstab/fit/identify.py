"""`cstab fit`: the robot's inertial parameters and joint friction, identified from its own motion.

The torques are linear in the parameters: tau = Y(q, qd, qdd) pi + F(qd) phi, with Y
Pinocchio's joint-torque regressor (10 dynamic parameters per body) and F the friction
columns (friction.py). Only some combinations of pi, the base parameters, act on the
torques at all; the data excite some of those better than others. cstab therefore fits

    min  sum_k |W (Y_k pi + F_k phi - tau_k)|^2 / N  +  lambda |(pi - pi_prior) / s|^2
         over pi (10 per body) and phi = (viscous >= 0, coulomb >= 0, offset)

with every body physically consistent (positive mass, positive-definite inertia, triangle
inequalities: consistency.py), so the mass matrix stays positive definite. Where the data
say nothing (unidentifiable or unexcited directions) the small lambda keeps the prior's
values; s is the size of a change that matters per parameter. W weighs each joint by the
inverse of its measured RMS torque, so every joint counts. The normal equations are formed
once; the convex solution is kept where it is consistent, and otherwise Levenberg-Marquardt
over log-Cholesky parameters (pi(theta) consistent by construction) finds the best that is,
each step a 13n x 13n solve.

The result is a robot like any other: the prior's model with the fitted inertias, and its
friction, which every form then carries (form.Provenance) into HDF5 and C.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np

from ..errors import CstabError, DataError, InputError
from ..model.dynamics import Dynamics
from ..model.friction import Friction
from ..model.identification import Identification
from ..model.robots import Robot
from . import consistency
from .motion import Log

REGULARIZATION = 1e-8  # lambda: per unit of the weighted mean squared residual (~1 at a poor prior), per scale
SMOOTHING = 0.01  # [rad/s or m/s] eps of the Coulomb term's smooth sign
MAX_CONDITION = 1e8  # of the scaled base regressor; above it the trajectory excites too little
WEAK = 1e-3  # singular values below WEAK * the largest: directions the data hardly excite
NAMES = ("m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz")


def regressor(robot: Robot, log: Log) -> np.ndarray:
    """(N, n, 10n) joint-torque regressor at the log's states."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    config = robot.configuration(log.q)
    out = np.empty((len(log), robot.dof, 10 * robot.dof))
    for k in range(len(log)):
        out[k] = pin.computeJointTorqueRegressor(model, data, config[:, k], log.qd[k], log.qdd[k])
    return out


def body_parameters(robot: Robot) -> np.ndarray:
    """(n, 10) the model's dynamic parameters per body."""
    return np.array([robot.model.inertias[j].toDynamicParameters() for j in range(1, robot.model.njoints)])


def with_parameters(robot: Robot, parameters: np.ndarray, friction: Friction | None, **changes) -> Robot:
    """A copy of `robot` whose bodies have `parameters` (n, 10) and whose joints have `friction`."""
    import pinocchio as pin

    model = pin.Model(robot.model)
    for j, pi in enumerate(parameters, start=1):
        model.inertias[j] = pin.Inertia.FromDynamicParameters(np.asarray(pi, dtype=float))
    return dataclasses.replace(robot, model=model, friction=friction, **changes)


def _structural_rank(robot: Robot, seed: int = 0) -> tuple[int, np.ndarray]:
    """(rank, basis (10n, r) of the identifiable directions): from the regressor at random states."""
    from ..model.sampling import sample_states

    q, qd, qdd = sample_states(robot, max(40, 4 * robot.dof), seed)
    log = Log(np.arange(len(q)), q, qd, qdd, np.zeros_like(q), "", "")
    Y = regressor(robot, log).reshape(-1, 10 * robot.dof)
    _, s, vt = np.linalg.svd(Y, full_matrices=False)
    rank = int((s > 1e-10 * s[0]).sum())
    return rank, vt[:rank].T


def fit(prior: Robot, log: Log, holdout: float = 0.3, prior_spec: dict | None = None,
        progress=None) -> tuple[Robot, Identification]:
    """The identified robot and its record; see the module docstring."""
    if not 0.0 < holdout < 1.0:
        raise InputError(f" {holdout}: give a fraction between 0 and 1, e.g. 0.3", "holdout")
    n = prior.dof
    train, test = log.split(holdout)
    if len(test) < 1 or len(train) < 13 * n:
        raise DataError(f" {log.source}: {len(log)} rows leave {len(train)} for training and {len(test)} "
                        f"held out; a fit of {13 * n} parameters needs many more", "data")
    say = progress or (lambda message: None)
    say(f"regressor at {len(train)} training states")
    weight = 1.0 / np.maximum(np.sqrt(np.mean(train.tau**2, axis=0)), 1e-9)  # (n,)
    A = (_columns(prior, train) * weight[None, :, None]).reshape(-1, 13 * n)
    b = (train.tau * weight).reshape(-1)
    rows = len(b)
    G, g = A.T @ A / rows, A.T @ b / rows
    rank, identifiable = _structural_rank(prior)
    condition, unexcited = _excitation(A, identifiable, n)
    if condition > MAX_CONDITION:
        raise DataError(
            f" {log.source}: the trajectory excites too little: the condition number of its base regressor "
            f"is {condition:.3g} (limit {MAX_CONDITION:.0e}); move every joint through its range at varied speeds "
            "(a sum of sinusoids per joint does)", "data")
    prior_pi = body_parameters(prior)
    z0 = np.concatenate([prior_pi.reshape(-1), np.zeros(3 * n)])
    say("fitting physically consistent parameters and friction")
    z = _solve(G, g, z0, _scales(prior_pi), n)
    pi = z[: 10 * n].reshape(n, 10)
    for body, p in enumerate(pi):
        if not consistency.consistent(p):
            raise CstabError(f"internal error: body {body + 1} came out physically inconsistent; please report it")
    friction = Friction(z[10 * n: 11 * n], z[11 * n: 12 * n], z[12 * n:], np.full(n, SMOOTHING))
    lstsq = np.linalg.lstsq(A, b, rcond=None)[0]  # the unconstrained least-squares baseline
    fitted = with_parameters(prior, pi, friction)
    rms = {
        "train": _rms(fitted, train),
        "held_out": _rms(fitted, test),
        "prior_held_out": _rms(prior, test),
        "least_squares_held_out": [float(x) for x in np.sqrt(np.mean((_columns(prior, test) @ lstsq - test.tau) ** 2,
                                                                     axis=0))],
    }
    record = Identification(
        prior=prior_spec or {"robot": prior.source}, prior_sha256=prior.sha256, parameters=pi, friction=friction,
        log=str(log.source), filtering=log.filtering, holdout=float(holdout),
        rows={"train": len(train), "held_out": len(test)}, rms=rms, base_parameters=rank + 3 * n,
        condition=float(condition), unexcited=unexcited,
    )
    digest = hashlib.sha256((prior.sha256 + json.dumps(record.summary(), sort_keys=True)).encode()).hexdigest()
    return dataclasses.replace(fitted, source=f"fit:{Path(log.source).name} (prior {prior.source})", sha256=digest,
                               identified=record), record


def _excitation(A: np.ndarray, identifiable: np.ndarray, n: int) -> tuple[float, list[str]]:
    """(condition number, weakly excited directions) of the data's regressor over the
    identifiable inertial directions and the friction terms, columns scaled to unit norm."""
    basis = np.zeros((13 * n, identifiable.shape[1] + 3 * n))
    basis[: 10 * n, : identifiable.shape[1]] = identifiable
    basis[10 * n:, identifiable.shape[1]:] = np.eye(3 * n)
    M = A @ basis
    norms = np.maximum(np.linalg.norm(M, axis=0), 1e-300)
    _, s, vt = np.linalg.svd(M / norms, full_matrices=False)
    condition = float(s[0] / max(s[-1], 1e-300))
    weak = []
    for value, v in zip(s, vt):
        if value >= WEAK * s[0]:
            continue
        direction = basis @ (v / norms)
        top = np.argsort(-np.abs(direction))[:2]
        weak.append(" + ".join(_parameter_name(int(k), n) for k in top))
    return condition, weak


def _parameter_name(k: int, n: int) -> str:
    if k < 10 * n:
        return f"body {k // 10 + 1} {NAMES[k % 10]}"
    term = ("viscous", "coulomb", "offset")[(k - 10 * n) // n]
    return f"joint {(k - 10 * n) % n + 1} {term}"


def _scales(prior_pi: np.ndarray) -> np.ndarray:
    """(13n,) the size of a change that matters, per parameter: each body's mass (at least 0.1 kg),
    its mass times 0.1 m for first moments, times (0.1 m)^2 for inertias; 1 N·m for friction."""
    n = len(prior_pi)
    mass = np.maximum(np.abs(prior_pi[:, 0]), 0.1)
    length = 0.1
    body = np.stack([mass] + [mass * length] * 3 + [mass * length**2] * 6, axis=1)
    return np.concatenate([body.reshape(-1), np.ones(3 * n)])


def _solve(G: np.ndarray, g: np.ndarray, z0: np.ndarray, scale: np.ndarray, n: int) -> np.ndarray:
    """z = (pi, phi) minimising z^T G z - 2 g^T z plus a pull toward the prior z0, with every body
    consistent and viscous, Coulomb >= 0. The convex solution (pull lambda |(z - z0) / scale|^2)
    where it is consistent; else Levenberg-Marquardt over log-Cholesky parameters theta (pull
    lambda |theta - theta0|^2, which keeps each body inside) from its nearest consistent point."""
    D = REGULARIZATION * np.diag(1.0 / scale**2)
    H = G + D
    rhs = g + D @ z0
    z = np.linalg.solve(H, rhs)
    bodies = z[: 10 * n].reshape(n, 10)
    if all(consistency.consistent(p, 1e-12) for p in bodies) and np.all(z[10 * n: 12 * n] >= 0):
        return z

    def thetas(pis: np.ndarray) -> np.ndarray:
        return np.concatenate([consistency.to_theta(consistency.nearest_consistent(p, 1e-6)) for p in pis])

    kappa = REGULARIZATION  # the pull toward the prior, now in log-Cholesky terms: it keeps every body inside
    target = np.r_[thetas(z0[: 10 * n].reshape(n, 10)), z0[10 * n:]]  # the prior, and the prior's friction

    def cost(x, z):
        return float(z @ G @ z - 2 * g @ z + kappa * np.sum((x - target) ** 2))

    def point(x):
        return np.concatenate([np.concatenate([consistency.from_theta(x[10 * j: 10 * j + 10]) for j in range(n)]),
                               x[10 * n:]])

    def jac(x):
        J = np.eye(13 * n)
        for j in range(n):
            J[10 * j: 10 * j + 10, 10 * j: 10 * j + 10] = consistency.jacobian(x[10 * j: 10 * j + 10])
        return J

    def project(x):
        x = x.copy()
        x[10 * n: 12 * n] = np.maximum(x[10 * n: 12 * n], 0.0)  # viscous and Coulomb friction are not negative
        return x

    x = project(np.r_[thetas(bodies), z[10 * n:]])
    z = point(x)
    now, mu = cost(x, z), 1e-6
    pull = np.full(13 * n, kappa)
    for _ in range(500):
        J = jac(x)
        grad = J.T @ (G @ z - g) + pull * (x - target)
        hess = J.T @ G @ J + np.diag(pull)
        step = np.linalg.solve(hess + mu * np.diag(np.maximum(np.diag(hess), 1e-300)), -grad)
        trial = project(x + step)
        with np.errstate(over="ignore", invalid="ignore"):
            z2 = point(trial)
            new = cost(trial, z2) if np.all(np.isfinite(z2)) else np.inf
        if new < now:
            small = now - new <= 1e-15 * abs(now) + 1e-300
            x, z, now, mu = trial, z2, new, max(mu / 4, 1e-12)
            if small:
                break
        else:
            mu *= 4
            if mu > 1e12:
                break
    return z


def _rms(robot: Robot, log: Log) -> list[float]:
    """Per joint, the RMS of what `robot` (with its friction, if it has one) misses of the log's torques."""
    predicted = Dynamics(robot).torque(log.q, log.qd, log.qdd)
    return [float(x) for x in np.sqrt(np.mean((predicted - log.tau) ** 2, axis=0))]


def _columns(robot: Robot, log: Log) -> np.ndarray:
    """(N, n, 13n) the linear model's columns at the log's states: the joint-torque regressor, then
    the friction terms (viscous, Coulomb, offset per joint): tau = columns @ (pi, phi)."""
    return np.concatenate([regressor(robot, log), Friction.zero(robot.dof, SMOOTHING).columns(log.qd)], axis=2)


FITTED_SUFFIXES = (".h5", ".hdf5")


def load_any(arg: str, params=(), lock=(), ranges=(), max_velocity=(), max_acceleration=(), *, effort=(),
             repair_inertia: bool = False, fixed_base: bool = False) -> Robot:
    """A robot argument: a URDF, a name, a built-in model (robots.load_robot), or the HDF5 file of
    a fitted robot's form (`cstab fit -o FILE.h5`), which is that robot."""
    from ..model.robots import load_robot

    if Path(arg).suffix.lower() in FITTED_SUFFIXES:
        given = [name for name, v in (("--param", params), ("--lock", lock), ("--range", ranges),
                                      ("--max-velocity", max_velocity), ("--max-acceleration", max_acceleration),
                                      ("--effort", effort), ("--repair-inertia", repair_inertia),
                                      ("--fixed-base", fixed_base)) if v]
        if given:
            raise InputError(f"{', '.join(given)}: a fitted robot ({arg}) keeps the options it was fitted with; "
                             "fit again to change them")
        return load_fitted(Path(arg))
    return load_robot(arg, params, lock, ranges, max_velocity, max_acceleration, effort=effort,
                      repair_inertia=repair_inertia, fixed_base=fixed_base)


def prior_spec(arg: str, params=(), lock=(), ranges=(), max_velocity=(), max_acceleration=(), *, effort=(),
               repair_inertia: bool = False, fixed_base: bool = False) -> dict:
    """How to rebuild a prior robot: its argument and options, as load_any takes them."""
    return {"robot": str(arg), "params": list(params), "lock": list(lock), "ranges": list(ranges),
            "max_velocity": list(max_velocity), "max_acceleration": list(max_acceleration), "effort": list(effort),
            "repair_inertia": bool(repair_inertia), "fixed_base": bool(fixed_base)}


def load_fitted(path: Path) -> Robot:
    """The fitted robot whose form `path` holds: its prior, rebuilt, with the fitted parameters and friction."""
    from ..errors import RobotError
    from ..files.hdf5 import read

    form = read(path)
    record = form.provenance.identified
    if record is None:
        raise RobotError(f"{path}: a cstab form, but not of a fitted robot (`cstab fit` makes those); give the "
                         "robot itself (URDF, name or built-in model)")
    spec = record.prior
    prior = load_any(spec["robot"], spec["params"], spec["lock"], spec["ranges"], spec["max_velocity"],
                     spec["max_acceleration"], effort=spec.get("effort", []),  # absent in fits before these options
                     repair_inertia=bool(spec.get("repair_inertia", False)),
                     fixed_base=bool(spec.get("fixed_base", False)))
    if prior.sha256 != record.prior_sha256:
        raise RobotError(f"{path}: its prior {spec['robot']} has changed since the fit (sha256 "
                         f"{prior.sha256[:12]}…, fitted to {record.prior_sha256[:12]}…); fit again")
    return with_parameters(prior, record.parameters, record.friction, name=form.robot, source=form.source,
                           sha256=form.sha256, identified=record)

"""`cstab fit --payload LINK`: a payload's 10 inertial parameters identified from the arm's motion.

The torques are linear in the load's parameters, tau = tau_arm(q, qd, qdd) + Y_p(q, qd, qdd)
pi_p, so with the arm held as it is (its model, or a fitted robot with its friction) the load
is a 10-parameter least-squares problem on the residual torques:

    min  sum_k |W (Y_p,k pi_p - (tau_k - tau_arm,k))|^2   over pi_p physically consistent

Y_p is Pinocchio's joint-torque regressor of the body LINK rides on, its 10 columns turned to
parameters in LINK's frame (m, m c, I about LINK's origin). W weighs each joint by the inverse
of its measured RMS torque. The unconstrained solution is kept where it is physically consistent
(fit/consistency.py), otherwise Gauss-Newton over the log-Cholesky parameters finds the best
that is. Uncertainties are one sigma from the residual's variance and the normal equations
(the mass's directly, the com's and the inertia's through their Jacobians), not sampled.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np

from ..errors import DataError, InputError
from ..model.dynamics import Dynamics
from ..model.identification import Identification
from ..model.payload import Payload, PayloadSpec, attached, inertia_entries, with_parameters_added
from ..model.robots import Robot
from . import consistency
from .identify import MAX_CONDITION, NAMES, WEAK, _rms, body_parameters, with_parameters
from .motion import Log

ITERATIONS = 60  # Gauss-Newton steps at most, where the unconstrained fit is not consistent


def link_map(spec: PayloadSpec) -> np.ndarray:
    """(10, 10): a load's dynamic parameters in LINK's frame -> in the carrying joint's frame."""
    from ..forms.computed.frames import express_map

    return express_map(spec.rotation, spec.translation)


def columns(robot: Robot, spec: PayloadSpec, log: Log) -> np.ndarray:
    """(N, n, 10) Y_p: each torque's change per unit of the load's parameters in LINK's frame."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    config = robot.configuration(log.q)
    body = slice(10 * spec.joint, 10 * spec.joint + 10)
    area = link_map(spec)
    out = np.empty((len(log), robot.dof, 10))
    for k in range(len(log)):
        out[k] = np.asarray(pin.computeJointTorqueRegressor(model, data, config[:, k], log.qd[k], log.qdd[k]))[:, body]
    return out @ area


def as_load(pi: np.ndarray) -> Payload:
    """The Payload (mass, com, inertia about the com in LINK's axes) of parameters about LINK's origin."""
    m = float(pi[0])
    c = pi[1:4] / m
    about = np.array([[pi[4], pi[5], pi[7]], [pi[5], pi[6], pi[8]], [pi[7], pi[8], pi[9]]])
    i_c = about - m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
    return Payload(m, tuple(c), inertia_entries(i_c))


def _solve(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(consistent parameters, unconstrained least-squares ones) of min |A pi - b|²."""
    free = np.linalg.lstsq(A, b, rcond=None)[0]
    if consistency.consistent(free):
        return free, free
    theta = consistency.to_theta(consistency.nearest_consistent(free))
    cost = float(np.sum((A @ consistency.from_theta(theta) - b) ** 2))
    damping = 1e-3
    for _ in range(ITERATIONS):
        J = A @ consistency.jacobian(theta)
        r = A @ consistency.from_theta(theta) - b
        step = np.linalg.solve(J.T @ J + damping * np.diag(np.diag(J.T @ J) + 1e-12), -J.T @ r)
        trial = theta + step
        new = float(np.sum((A @ consistency.from_theta(trial) - b) ** 2))
        if new < cost:
            theta, damping = trial, damping / 3
            if cost - new <= 1e-12 * cost:
                cost = new
                break
            cost = new
        else:
            damping *= 10
    return consistency.from_theta(theta), free


def _uncertainty(pi: np.ndarray, covariance: np.ndarray) -> dict:
    """One sigma of mass, com and inertia about the com, through each one's Jacobian in pi."""
    def flat(p):
        load = as_load(p)
        return np.array([load.mass, *load.com, *load.inertia])

    step = 1e-7 * np.maximum(np.abs(pi), 1e-6)
    J = np.column_stack([(flat(pi + e * h) - flat(pi - e * h)) / (2 * h) for e, h in zip(np.eye(10), step)])
    sigma = np.sqrt(np.maximum(np.diag(J @ covariance @ J.T), 0.0))
    return {"mass": float(sigma[0]), "com": [float(x) for x in sigma[1:4]], "inertia": [float(x) for x in sigma[4:]]}


def fit_payload(prior: Robot, spec: PayloadSpec, log: Log, holdout: float = 0.3, prior_spec: dict | None = None,
                progress=None) -> tuple[Robot, Identification]:
    """(`prior` carrying the identified load, the fit's record); see the module docstring."""
    if not 0.0 < holdout < 1.0:
        raise InputError(f" {holdout}: give a fraction between 0 and 1, e.g. 0.3", "holdout")
    n = prior.dof
    train, test = log.split(holdout)
    if len(test) < 1 or len(train) < 10 * n:
        raise DataError(f" {log.source}: {len(log)} rows leave {len(train)} for training and {len(test)} "
                        f"held out; a payload's 10 parameters need many more", "data")
    say = progress or (lambda message: None)
    say(f"payload regressor at {len(train)} training states")
    arm = Dynamics(prior)
    weight = 1.0 / np.maximum(np.sqrt(np.mean(train.tau**2, axis=0)), 1e-9)
    A = (columns(prior, spec, train) * weight[None, :, None]).reshape(-1, 10)
    b = ((train.tau - arm.torque(train.q, train.qd, train.qdd)) * weight).reshape(-1)
    singular = np.linalg.svd(A / np.maximum(np.linalg.norm(A, axis=0), 1e-300), compute_uv=False)
    condition = float(singular[0] / max(singular[-1], 1e-300))
    if condition > MAX_CONDITION:
        raise DataError(f" {log.source}: the motion excites the payload too little (condition number "
                        f"{condition:.3g}, limit {MAX_CONDITION:.0e}); turn the last joints through their ranges "
                        "at varied speeds (`cstab excite` writes such a trajectory)", "data")
    pi, free = _solve(A, b)
    load = as_load(pi)
    residual = A @ pi - b
    dof = max(len(b) - 10, 1)
    covariance = float(residual @ residual) / dof * np.linalg.inv(A.T @ A)
    uncertainty = _uncertainty(pi, covariance)
    fitted_model = attached(prior, spec, load)
    fitted = dataclasses.replace(prior, model=fitted_model)
    direction = np.linalg.svd(A / np.maximum(np.linalg.norm(A, axis=0), 1e-300), full_matrices=False)[2][-1]
    weak = [NAMES[k] for k in np.flatnonzero(np.abs(direction) > 0.5)] if singular[-1] < WEAK * singular[0] else []
    rms = {
        "train": _rms(fitted, train),
        "held_out": _rms(fitted, test),
        "prior_held_out": _rms(prior, test),
        "least_squares_held_out": _rms(dataclasses.replace(prior, model=with_parameters_added(
            prior, spec, link_map(spec) @ free)), test),
    }
    summary = {"frame": spec.frame, "mass": load.mass, "com": list(load.com), "inertia": list(load.inertia),
               "uncertainty": uncertainty}
    record = Identification(
        prior=prior_spec or {"robot": prior.source}, prior_sha256=prior.sha256, parameters=body_parameters(fitted),
        friction=prior.friction, log=str(log.source), filtering=log.filtering, holdout=float(holdout),
        rows={"train": len(train), "held_out": len(test)}, rms=rms, base_parameters=10, condition=condition,
        unexcited=weak, payload=summary,
    )
    digest = hashlib.sha256((prior.sha256 + json.dumps(record.summary(), sort_keys=True)).encode()).hexdigest()
    robot = with_parameters(prior, record.parameters, prior.friction, source=f"fit:{Path(log.source).name} (payload on "
                            f"{spec.frame}, prior {prior.source})", sha256=digest, identified=record)
    return robot, record

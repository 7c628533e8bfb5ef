"""The memo's economies: drop joints the dynamics do not depend on, prune negligible coefficients."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.coefficients import CoefficientSet
from ..model.expansion import EXACT
from ..model.robots import Robot
from .stages import say_done

TABULATED, CONSTANT, PRUNED = 0, 1, 2
STATUS_NAMES = ("tabulated", "constant", "pruned")


@dataclass(frozen=True)
class DroppedJoint:
    """A joint the table does not index: why, and its worst torque change per joint."""

    joint: int
    name: str
    reason: str
    bound: np.ndarray  # (n,) [N·m or N] largest torque change as the joint sweeps its range


def cheapest_first(key: np.ndarray) -> np.ndarray:
    """Indices of `key` (flattened) in ascending order, the order greedy pruning spends a budget in.

    Keys are compared to 30 significant bits: fitted values differ in their last bits between CPUs
    (BLAS picks its kernels by the processor), and equal terms (a symmetric model has many) must
    not swap places with them, or the same build prunes a different term on another machine.
    Ties keep index order."""
    mantissa, exponent = np.frexp(np.asarray(key, dtype=float).ravel())
    return np.argsort(np.ldexp(np.round(mantissa * 2.0**30), exponent - 30), kind="stable")


def is_exact(dropped: DroppedJoint) -> bool:
    """Is the dropped joint's bound derived (structural independence, or bounded from the exact
    expansion), not the largest change seen at sampled configurations?"""
    return not dropped.reason.startswith(NUMERICAL)


NUMERICAL = "numerically"  # a sampled effect
DERIVED = "bounded"  # an effect derived from the exact expansion (derived.derived_effects)


@dataclass(frozen=True)
class JointEffects:
    """Measured effect of sweeping each joint on every joint's torque."""

    effect: np.ndarray  # (n, n): effect[j, i] [N·m or N], joint j swept, torque of joint i
    peak: np.ndarray  # (n,) largest torque bound seen at the sampled configurations
    samples: int
    derived: bool = False  # effect is a derived bound over the whole range, not a sampled maximum


def reference_values(robot: Robot) -> np.ndarray:
    """Value [rad or m] at which a dropped joint is held: 0 if in range, else mid-range."""
    return np.array(
        [0.0 if j.lower <= 0.0 <= j.upper else 0.5 * (j.lower + j.upper) for j in robot.joints]
    )


def state_bounds(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """(velocity, acceleration) bounds (n,) [rad/s, rad/s² or m/s, m/s²]."""
    return (
        np.array([j.velocity for j in robot.joints]),
        np.array([j.acceleration for j in robot.joints]),
    )


def coefficient_weights(robot: Robot) -> np.ndarray:
    """(K, n): torque of joint i per unit of coefficient c at the worst state in the bounds."""
    cset = CoefficientSet(robot.dof)
    fbound = cset.feature_bounds(*state_bounds(robot))
    return cset.contribution_bounds(cset.ids, np.ones(cset.size), fbound)


# why structural_independence drops a joint; structural_bound reads which
PRISMATIC_BASE = "prismatic base joint: moving the whole arm along it changes no coefficient"
PARALLEL_BASE = "base joint axis parallel to gravity"
SYMMETRIC_LAST = "last link's mass is symmetric about its joint axis"


def _rotation_axis(robot: Robot, jid: int) -> np.ndarray:
    """(3,) the rotation part of joint `jid`'s motion subspace S, in its own frame (0 for a slide)."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    return np.asarray(data.joints[jid].S).reshape(6)[3:]


def structural_independence(robot: Robot) -> dict[int, str]:
    """Joints the dynamics cannot depend on, from the model's structure alone."""
    model = robot.model
    gravity = robot.gravity
    found: dict[int, str] = {}
    children = {model.parents[j] for j in range(1, model.njoints)}
    for idx, joint in enumerate(robot.joints):
        jid = idx + 1
        if model.parents[jid] == 0:
            if joint.type == "prismatic":
                found[idx] = PRISMATIC_BASE
                continue
            axis = model.jointPlacements[jid].rotation @ _rotation_axis(robot, jid)
            if np.linalg.norm(np.cross(axis, gravity)) <= 1e-9 * max(np.linalg.norm(gravity), 1.0):
                found[idx] = PARALLEL_BASE
                continue
        carries_load = robot.payload is not None and robot.payload.joint == idx  # a load need not be symmetric
        if jid not in children and joint.type != "prismatic" and not carries_load:
            if _symmetric_about(model.inertias[jid], _rotation_axis(robot, jid)):
                found[idx] = SYMMETRIC_LAST
    return found


def _symmetric_about(inertia, axis: np.ndarray) -> bool:
    """Is a spatial inertia unchanged by rotation about `axis` through the joint origin?"""
    axis = axis / np.linalg.norm(axis)
    com = np.asarray(inertia.lever)
    rot = np.asarray(inertia.inertia)  # about the centre of mass
    scale = max(float(np.trace(rot)), 1e-30)
    length = max(float(np.linalg.norm(com)), 1e-30)
    skew = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    com_on_axis = np.linalg.norm(np.cross(com, axis)) <= 1e-9 * max(length, 1.0)
    return bool(com_on_axis and np.abs(rot @ skew - skew @ rot).max() <= 1e-9 * scale)


EFFECT_SAMPLES = 48  # random configurations each joint is swept from
EFFECT_EVALUATIONS = 2_000_000  # RNEA evaluations the sweeps may take; a robot of many joints gets fewer samples
MIN_EFFECT_SAMPLES = 8


def effect_samples(dynamics, robot: Robot, sweep: int = 9) -> int:
    """How many configurations joint_effects sweeps each joint from: EFFECT_SAMPLES, fewer (not below
    MIN_EFFECT_SAMPLES) where they would take over EFFECT_EVALUATIONS RNEA evaluations (a 48-joint
    tree: 8, each configuration 510 evaluations; every chain of up to 19 joints: 48). The first of
    them are the same configurations either way (the same seeded draw)."""
    per_sample = (sweep + 1) * robot.dof * dynamics.evaluations
    return int(min(EFFECT_SAMPLES, max(MIN_EFFECT_SAMPLES, EFFECT_EVALUATIONS // max(per_sample, 1))))


def joint_effects(dynamics, robot: Robot, samples: int | None = None, sweep: int = 9, seed: int = 0,
                  batch_bytes: int = 64 * 2**20) -> JointEffects:
    """Largest torque change [N·m or N] when each joint sweeps its range, others random, from
    `samples` random configurations (effect_samples).

    The samples of a joint's sweep are evaluated a few at a time (`batch_bytes` of coefficients
    at once: a 48-joint tree has 57,672), and torques are summed over each row's own
    coefficients (torque_bounds), so memory stays flat and no dense K x n product is formed."""
    n = robot.dof
    samples = effect_samples(dynamics, robot, sweep) if samples is None else samples
    rng = np.random.default_rng(seed)
    lower = np.array([j.lower for j in robot.joints])
    upper = np.array([j.upper for j in robot.joints])
    ref = reference_values(robot)
    base = rng.uniform(lower, upper, (samples, n))
    weights = coefficient_weights(robot)
    rows = row_weights(weights)
    effect, peak = np.zeros((n, n)), np.zeros(n)
    size = CoefficientSet(n).size
    batch = max(1, batch_bytes // ((sweep + 1) * size * 8))
    for j, joint in enumerate(robot.joints):  # a joint at a time: memory ~ samples x sweep x coefficients
        for start in range(0, samples, batch):
            part = base[start : start + batch]
            configs = np.repeat(part[:, None, :], sweep + 1, axis=1)
            configs[:, 0, j] = ref[j]
            configs[:, 1:, j] = np.linspace(joint.lower, joint.upper, sweep, endpoint=not joint.periodic)
            values = dynamics.evaluate(configs.reshape(-1, n)).reshape(len(part), sweep + 1, -1)
            change = torque_bounds(np.abs(values[:, 1:, :] - values[:, :1, :]).reshape(-1, size), rows)
            effect[j] = np.maximum(effect[j], change.max(axis=0))
            peak = np.maximum(peak, torque_bounds(np.abs(values).reshape(-1, size), rows).max(axis=0))
        say_done(j + 1, n)
    return JointEffects(effect=effect, peak=peak, samples=samples)


def row_weights(weights: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per torque row i, (coefficients, their weights) where weights[:, i] (K, n) is not 0: a
    coefficient moves one row (two for I_ij, i != j)."""
    return [(np.flatnonzero(w), w[w != 0]) for w in np.asarray(weights).T]


def torque_bounds(magnitude: np.ndarray, rows: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """(N, n) magnitude (N, K) @ weights, summed over each row's own coefficients (row_weights)."""
    out = np.empty((magnitude.shape[0], len(rows)))
    for i, (cols, w) in enumerate(rows):
        out[:, i] = (magnitude[:, cols] * w).sum(axis=1)
    return out


def structural_drops(robot: Robot) -> tuple[DroppedJoint, ...]:
    """The structurally independent joints as dropped joints, held at their reference: exactly
    (bound 0) where the structure is exact, else within structural_bound."""
    return tuple(DroppedJoint(j, robot.joints[j].name, reason, structural_bound(robot, j, reason))
                 for j, reason in sorted(structural_independence(robot).items()))


def structural_bound(robot: Robot, joint: int, reason: str) -> np.ndarray:
    """(n,) derived bound [N·m or N] of what holding a structurally independent joint costs where
    the structure holds only to 1e-9 (a base axis that far from gravity, a last link that far
    from symmetric), over the ranges and state bounds; 0 where it is exact.

    - Base axis at angle e from gravity: turning about it moves the gravity vector, in the
      arm's frame, by at most 2 |g| sin e, and the torque is linear in it: joint i's torque moves
      by at most |dg| times the sum over the bodies it carries of m_k r_ik (revolute i; r_ik
      bounds the distance from i's origin to body k's com: the placements along the path, the
      com's offset, prismatic travel) or of m_k (prismatic i).
    - A prismatic base joint moves the whole arm along a line: exact, always.
    - A last link whose mass is symmetric about its axis to 1e-9: its parameters are those of
      their average over turns about the axis plus an asymmetric part d (the com off the axis,
      the inertia's part that turning changes), which turning moves by at most 2 |d|; the
      parameters' sensitivity (the same lever arms, with the body's motion bounds) bounds that.
    """
    model = robot.model
    jid = joint + 1
    out = np.zeros(robot.dof)
    if reason == PRISMATIC_BASE:  # exact, always
        return out
    axis = _rotation_axis(robot, jid)
    axis = axis / np.linalg.norm(axis)
    if reason == PARALLEL_BASE:
        gravity = np.asarray(robot.gravity, dtype=float)
        world_axis = model.jointPlacements[jid].rotation @ axis
        tilt = float(np.linalg.norm(np.cross(world_axis, gravity / max(np.linalg.norm(gravity), 1e-300))))
        if tilt == 0.0:
            return out
        moved = 2.0 * tilt * float(np.linalg.norm(gravity))
        for k in range(1, model.njoints):  # body k's weight, moved, at its lever arm to each ancestor
            mass = float(model.inertias[k].mass)
            for i, reach in _reaches(robot, k, float(np.linalg.norm(model.inertias[k].lever))):
                out[i] += moved * mass * (1.0 if robot.joints[i].type == "prismatic" else reach)
        return out
    inertia = model.inertias[jid]
    mass, com = float(inertia.mass), np.asarray(inertia.lever)
    rot = np.asarray(inertia.inertia)
    along = np.outer(axis, axis)
    across = np.eye(3) - along
    average = along @ rot @ along + 0.5 * np.trace(across @ rot @ across) * across  # over turns about the axis
    off_axis = float(np.linalg.norm(across @ com))
    asymmetry = float(np.linalg.norm(rot - average, 2))
    if off_axis == 0.0 and asymmetry == 0.0:
        return out
    w = sum(j.velocity for j in robot.joints)  # |angular velocity|, |angular acceleration| of any body
    dw = sum(j.acceleration for j in robot.joints) + w * w
    g = float(np.linalg.norm(robot.gravity))
    slide = [j for j in robot.joints if j.type == "prismatic"]  # |linear acceleration| of any point of it:
    v = w * _span(robot) + sum(j.velocity for j in slide)  # gravity, dw x r, w x (w x r), 2 w x v, slides
    linear = g + 2 * dw * _span(robot) + 2 * w * v + sum(j.acceleration for j in slide)
    force = 2.0 * mass * off_axis * (dw + w * w)  # m (dw x d + w x (w x d)), d turning through 2 |d|
    moment = 2.0 * (mass * off_axis * linear + asymmetry * (dw + w * w))
    for i, reach in _reaches(robot, jid, 0.0):
        out[i] += force if robot.joints[i].type == "prismatic" else moment + reach * force
    return out


def _span(robot: Robot) -> float:
    """A bound of any body's origin's distance from the base [m]: every placement and travel."""
    model = robot.model
    travel = sum(max(abs(j.lower), abs(j.upper)) for j in robot.joints if j.type == "prismatic")
    return sum(float(np.linalg.norm(model.jointPlacements[k].translation)) for k in range(1, model.njoints)) + travel


def _reaches(robot: Robot, body: int, own: float) -> list[tuple[int, float]]:
    """(i, r): each joint i carrying Pinocchio body `body`, and a bound r [m] of the distance from
    i's origin to a point `own` from body's origin (placements along the path, prismatic travel)."""
    model = robot.model
    out, reach, k = [], own, body
    while k > 0:
        out.append((k - 1, reach))
        reach += float(np.linalg.norm(model.jointPlacements[k].translation))
        joint = robot.joints[k - 1]
        if joint.type == "prismatic":
            reach += max(abs(joint.lower), abs(joint.upper))
        k = model.parents[k]
    return out


def choose_dropped(
    robot: Robot, effects: JointEffects, structural: dict[int, str], tolerance: np.ndarray
) -> list[DroppedJoint]:
    """Structurally independent joints, then those whose measured effect fits the budget."""
    dropped = [  # derived, not sampled: 0 where the structure is exact
        DroppedJoint(j, robot.joints[j].name, reason, np.maximum(effects.effect[j], structural_bound(robot, j, reason)))
        for j, reason in structural.items()
    ]
    used = sum((d.bound for d in dropped), np.zeros(robot.dof))
    safe_tol = np.where(tolerance > 0, tolerance, np.inf)
    order = sorted(
        (j for j in range(robot.dof) if j not in structural),
        key=lambda j: float((effects.effect[j] / safe_tol).max()),
    )
    for j in order:
        noise = effects.effect[j] <= EXACT * np.maximum(effects.peak, 1e-300)
        if np.all(noise) or np.all(used + effects.effect[j] <= tolerance):
            worst = float(effects.effect[j].max())
            how = DERIVED if effects.derived else NUMERICAL
            reason = (
                f"{how}: no coefficient changes as it sweeps its range"
                if np.all(noise)
                else f"{how}: sweeping it changes a torque by at most {worst:.3g}"
                + (" (derived from the exact expansion)" if effects.derived else " (largest seen at samples)")
            )
            dropped.append(DroppedJoint(j, robot.joints[j].name, reason, effects.effect[j]))
            used = used + effects.effect[j]
    return sorted(dropped, key=lambda d: d.joint)


@dataclass(frozen=True)
class Pruning:
    """What happens to each coefficient, and what it costs."""

    status: np.ndarray  # (K,) TABULATED, CONSTANT or PRUNED
    value: np.ndarray  # (K,) stored constant (mid-range) where CONSTANT, else NaN
    cost: np.ndarray  # (K, n) worst torque error per joint the choice adds [N·m or N]


def diagonal_inertia(ids: np.ndarray) -> np.ndarray:
    """(K,) True for the coefficients I_ii: each joint's own inertia, never pruned."""
    ids = np.asarray(ids)
    return (ids[:, 0] == 1) & (ids[:, 1] == ids[:, 2])


def prune(
    minimum: np.ndarray, maximum: np.ndarray, weights: np.ndarray, budget: np.ndarray, peak: np.ndarray,
    keep: np.ndarray | None = None,
) -> Pruning:
    """Drop or freeze coefficients (min/max over the grid) within a per-joint error budget;
    coefficients marked in `keep` (a joint's own inertia I_ii) may be frozen, never dropped."""
    size = len(minimum)
    magnitude = np.maximum(np.abs(minimum), np.abs(maximum))
    drop_cost = magnitude[:, None] * weights  # (K, n)
    const_cost = 0.5 * (maximum - minimum)[:, None] * weights
    noise = EXACT * np.maximum(peak, 1e-300)
    status = np.full(size, TABULATED)
    cost = np.zeros_like(drop_cost)
    zero = np.all(drop_cost <= noise, axis=1)
    status[zero], cost[zero] = PRUNED, drop_cost[zero]
    flat = ~zero & np.all(const_cost <= noise, axis=1)
    status[flat], cost[flat] = CONSTANT, const_cost[flat]
    left = budget - cost.sum(axis=0)
    safe = np.where(budget > 0, budget, np.inf)
    protected = np.zeros(size, dtype=bool) if keep is None else np.asarray(keep, dtype=bool)
    for action, costs in ((PRUNED, drop_cost), (CONSTANT, const_cost)):
        for c in cheapest_first((costs / safe).max(axis=1)):
            if action == PRUNED and protected[c]:
                continue
            if status[c] == TABULATED and np.all(costs[c] <= left):
                status[c], cost[c] = action, costs[c]
                left = left - costs[c]
    value = np.where(status == CONSTANT, 0.5 * (minimum + maximum), np.nan)
    return Pruning(status=status, value=value, cost=cost)


def per_coefficient_cost(cost: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(K,) what each coefficient's pruning or freezing changes it by, from its torque cost (K, n),
    which is that change times the coefficient's torque weights (prune)."""
    safe = np.where(weights > 0, weights, np.inf)
    return np.max(np.where(weights > 0, cost / safe, 0.0), axis=1, initial=0.0)

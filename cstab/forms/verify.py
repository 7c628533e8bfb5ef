"""Every form's derived bound, checked against rnea where it was built: a miss is a bug in cstab.

The bound is derived, never sampled (grid/certify.py, computed/pruning/parameters.py, computed/rounding.py); this check
only makes a wrong derivation fail loudly at build time instead of printing a false number.
The slack is rnea's own rounding, 1e-12 of the largest torque.
"""

from __future__ import annotations

import numpy as np

from ..errors import IndefiniteAtSample, RefutedBound
from ..model.sampling import sample_states

SLACK = 1e-12  # relative: rnea's own rounding, and the double evaluation of the form


def check_against_rnea(form, dyn, robot, bound: np.ndarray, sets: dict[str, int], samples: int,
                       mode: str | None = None, what: str = "form") -> dict[str, list[float]]:
    """{set name: max |form - rnea| per joint} over `samples` seeded states per set (name -> seed);
    a joint beyond `bound` [N·m or N] raises an internal error naming it."""
    out = {}
    for name, seed in sets.items():
        q, qd, qdd = sample_states(robot, samples, seed)
        truth = dyn.torque(q, qd, qdd)
        err = np.abs(form.torque(q, qd, qdd, mode, native=False) - truth).max(axis=0)
        slack = SLACK * np.abs(truth).max(axis=0) + SLACK
        if np.any(err > bound + slack):
            worst = int(np.argmax(err - bound))
            raise RefutedBound(f"the {what} misses {robot.joints[worst].name} by {err[worst]:.3g} on the "
                               f"{name.replace('_', '-')} states, over its bound {bound[worst]:.3g}")
        out[name] = [float(x) for x in err]
    return out


def check_parts(form, dyn, robot, samples: int, seed: int, mode: str | None = None, what: str = "form",
                definite: bool = True) -> None:
    """Each part of the dynamics (gravity, mass matrix, Coriolis vector and matrix) against rnea's
    exact coefficients at `samples` seeded states (a derived part against its Pinocchio reference:
    M^-1 against computeMinverse, the forward dynamics against aba at seeded torques within the
    effort limits, sample_torques), within the part's derived bound
    (Form.certified_parts), and (`definite`) the mass matrix positive definite there, no eigenvalue
    below its derived lower bound (Form.mass_matrix_eigenvalue_bound, the promise: the samples test it); a miss
    raises an internal error naming the part and the joint. Nothing to check without a derived
    bound. Grids prove their mass matrix positive definite at every node instead (a cubic
    interpolant, whose weights can be negative, need not stay so between nodes)."""
    from . import parts as registry

    bounds = form.certified_parts(mode)
    if bounds is None:
        return
    q, qd, _ = sample_states(robot, samples, seed)
    tau = sample_torques(robot, samples, seed)
    values, ids = dyn.evaluate(q), dyn.coefficients.ids
    truths = {}
    for part in registry.names()[1:]:
        p = registry.part(part)
        if part not in bounds or (p.derived and not np.any(np.isfinite(bounds[part]))):
            continue  # nothing claimed (M⁻¹ of a mass matrix not proven positive definite): nothing to check
        extra = {"tau": tau} if "tau" in p.inputs else {}
        if p.derived:  # Pinocchio's own (aba, computeMinverse), else from the exact parts
            truth = (p.reference(robot, q, qd, tau if extra else None) if p.reference is not None
                     else p.combine(truths, q, qd, np.float64, **extra))
        else:
            truth = dyn.coefficients.part(part, values, ids, qd)
        truths[part] = truth
        err = p.measure(form.part(part, q, qd, mode, native=False, **extra) - truth).max(axis=0)
        worst = _refuted_row(err, bounds[part], truth)
        if worst is not None:
            raise RefutedBound(f"the {what}'s {part} misses row {p.row_names(robot.joints)[worst]} by "
                               f"{err[worst]:.3g}, over its bound {bounds[part][worst]:.3g}")
    smallest = np.linalg.eigvalsh(form.mass_matrix(q, mode, native=False)).min(axis=1) if definite else np.ones(1)
    floor = form.mass_matrix_eigenvalue_bound(mode) if definite else None
    if floor is not None and smallest.min() < floor - SLACK * np.abs(smallest).max():  # the derived bound, refuted
        raise RefutedBound(f"the {what}'s mass matrix has an eigenvalue {smallest.min():.6g} at a seeded state, "
                           f"below its derived lower bound {floor:.6g}")
    if np.any(smallest <= 0):
        raise IndefiniteAtSample(f"the {what}'s mass matrix is not positive definite at a seeded state "
                                   f"(smallest eigenvalue {smallest.min():.3g})", float(smallest.min()))


def _refuted_row(err: np.ndarray, bound: np.ndarray, truth: np.ndarray) -> int | None:
    """The row (the worst) whose measured error `err` is over its derived `bound` by more than SLACK of
    the truth's largest |value| (and SLACK): a part's bound refuted; None where every row holds."""
    if np.any(err > bound + SLACK * np.abs(truth).max() + SLACK):
        return int(np.argmax(err - bound))
    return None


def sample_torques(robot, samples: int, seed: int) -> np.ndarray:
    """(samples, n) seeded torques [N·m or N] within the joints' effort limits (the box the forward
    dynamics' bound holds over), the first at the limits' corners; 1 where a joint has none."""
    limit = np.array([j.effort if j.effort else 1.0 for j in robot.joints])
    rng = np.random.default_rng(seed + 7)
    tau = rng.uniform(-1.0, 1.0, (samples, robot.dof))
    corners = min(samples, 8)
    tau[:corners] = np.where(rng.integers(0, 2, (corners, robot.dof)).astype(bool), 1.0, -1.0)
    return tau * limit


def check_loaded(form, robot, payloads: int, samples: int, seed: int, mode: str | None = None,
                 what: str = "form") -> list[float]:
    """Each loaded part (`form.certified_loaded`) against rnea, crba and the Coriolis probes of the
    robot with the load attached (payload.attached; the derived ones against computeMinverse and aba), for `payloads` seeded loads in the form's
    payload box (its corners first) at `samples` seeded states each; a miss beyond the part's
    derived bound raises an internal error. Returns max |torque error| per joint."""
    from dataclasses import replace

    from ..model.dynamics import Dynamics
    from ..model.payload import attached, sample_payloads
    from . import parts as registry

    bounds = form.certified_loaded(mode)
    worst = np.zeros(form.dof)
    for k, load in enumerate(sample_payloads(form.payload, payloads, seed)):
        truth_dyn = Dynamics(replace(robot, model=attached(robot, form.payload, load)), threads=1)
        q, qd, qdd = sample_states(robot, samples, seed + 1 + k)
        values, ids = truth_dyn.evaluate(q), truth_dyn.coefficients.ids
        for part in registry.loadable():
            if part == "torque":
                truth = truth_dyn.torque(q, qd, qdd)
                err = np.abs(form.torque(q, qd, qdd, mode, payload=load, native=False) - truth).max(axis=0)
                worst = np.maximum(worst, err)
            else:
                truth = truth_dyn.coefficients.part(part, values, ids, qd)
                err = np.abs(form.part(part, q, qd, mode, payload=load, native=False) - truth)
                err = registry.part(part).measure(err).max(axis=0)
            j = _refuted_row(err, bounds[part], truth)
            if j is not None:
                raise RefutedBound(f"the {what}'s loaded {part} misses row {robot.joints[j].name} by "
                                   f"{err[j]:.3g} with a {load.mass:.3g} kg payload, over its bound "
                                   f"{bounds[part][j]:.3g}")
        _check_derived_loaded(form, truth_dyn.robot, load, q, qd, seed + 1 + k, bounds, mode, what)
    return [float(x) for x in worst]


def _check_derived_loaded(form, truth, load, q, qd, seed: int, bounds: dict, mode, what: str) -> None:
    """The derived parts' loaded values (M⁻¹, the forward dynamics at seeded torques within the effort
    limits) against Pinocchio's computeMinverse and aba of `truth` (the robot with the load attached),
    where a bound is claimed."""
    from . import parts as registry

    tau = sample_torques(truth, len(q), seed)
    for part in registry.derived_loaded(bounds):
        p = registry.part(part)
        if not np.any(np.isfinite(bounds[part])):
            continue
        extra = {"tau": tau} if "tau" in p.inputs else {}
        want = p.reference(truth, q, qd, tau if extra else None)
        err = p.measure(form.part(part, q, qd, mode, payload=load, native=False, **extra) - want).max(axis=0)
        j = _refuted_row(err, bounds[part], want)
        if j is not None:
            raise RefutedBound(f"the {what}'s loaded {part} misses row {p.row_names(truth.joints)[j]} by {err[j]:.3g} "
                               f"with a {load.mass:.3g} kg payload, over its bound {bounds[part][j]:.3g}")

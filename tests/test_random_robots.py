"""Certified on robots no one wrote by hand: seeded random chains and trees (random_robots.py),
each built at 0.1%, 1% and 5% as `cstab build --max-error` builds it (auto: every candidate the
choice compiled, the plan and the computed form), every mode and every part checked against
Pinocchio at random states, at corner states, and at states a local search drove towards the
largest error / bound. A failure names the seed: `random_robots.random_urdf(seed)` rebuilds it.

`make test` tries ROBOTS seeds from 1000; `make fuzz` sets CSTAB_RANDOM_ROBOTS=100 (CSTAB_RANDOM_AUTO_JOINTS=8 builds
plans on 7 and 8 joints too); CSTAB_RANDOM_FIRST moves the first seed.
"""

from __future__ import annotations

import functools
import os

import fuzz_record
import numpy as np
import pytest
from random_robots import is_tree, random_urdf_file

from cstab.errors import UnmetTarget
from cstab.forms.choose import choose
from cstab.forms.parts import part as part_named
from cstab.forms.parts import primitive
from cstab.model.dynamics import Dynamics
from cstab.model.robots import load_robot
from cstab.model.sampling import sample_states
from cstab.reduce.target import Target

ROBOTS = int(os.environ.get("CSTAB_RANDOM_ROBOTS", "6"))  # 1000-1005: four chains, two trees
FIRST = int(os.environ.get("CSTAB_RANDOM_FIRST", "1000"))  # another first seed: robots the suite never tried
SEEDS = list(range(FIRST, FIRST + ROBOTS))
TARGETS = ("0.1%", "1%", "5%")
SLACK = 1e-12  # relative: Pinocchio's own rounding (verify.SLACK)


@functools.cache
def robot(seed: int):
    return load_robot(random_urdf_file(seed))


AUTO_JOINTS = int(os.environ.get("CSTAB_RANDOM_AUTO_JOINTS", "6"))  # auto (plan too) up to this many joints


@functools.cache
def built(seed: int, target: str) -> dict[str, object]:
    """Method -> form: every candidate `cstab build --max-error target` compiled (auto, on robots
    of up to AUTO_JOINTS joints: a plan of 7 or 8 takes a minute to expand; `--method compute`
    beyond). Where float's rounding alone exceeds the target, the build refuses with its fix
    (--real double), and is built in double, as a user would."""
    method = "auto" if robot(seed).dof <= AUTO_JOINTS else "compute"
    try:
        _, candidates = choose(robot(seed), Target.parse(target), None, method)
    except UnmetTarget as error:
        assert "--real double" in str(error), f"seed {seed} at {target}: {error}"
        _, candidates = choose(robot(seed), Target.parse(target), None, method, real="double")
    return {c.method: c.form for c in candidates if c.form is not None}


def box(r):
    lower = np.array([j.lower for j in r.joints])
    upper = np.array([j.upper for j in r.joints])
    return lower, upper, np.array([j.velocity for j in r.joints]), np.array([j.acceleration for j in r.joints])


def corner_states(r, count: int, seed: int):
    """q at its range's ends, |qd| at its limits with aligned and mixed signs, |qdd| at its maximum."""
    rng = np.random.default_rng(seed)
    lower, upper, vel, acc = box(r)
    q = np.where(rng.integers(0, 2, (count, r.dof)).astype(bool), lower, upper)
    aligned = np.where(rng.integers(0, 2, (count, 1)).astype(bool), 1.0, -1.0) * np.ones((1, r.dof))
    mixed = np.where(rng.integers(0, 2, (count, r.dof)).astype(bool), 1.0, -1.0)
    signs = np.where(np.arange(count)[:, None] % 2 == 0, aligned, mixed)
    return q, signs * vel, np.where(rng.integers(0, 2, (count, r.dof)).astype(bool), 1.0, -1.0) * acc


def torque_errors(form, dyn, mode, q, qd, qdd) -> tuple[np.ndarray, np.ndarray]:
    """(N, n) |form - rnea| at the states, and (n,) what it must stay under: the bound and slack."""
    truth = dyn.torque(q, qd, qdd)
    err = np.abs(form.torque(q, qd, qdd, mode) - truth)
    return err, form.certified_error(mode) + SLACK * np.abs(truth).max() + SLACK


def torque_ratio(form, dyn, mode, q, qd, qdd) -> np.ndarray:
    """(N,) the largest |form - rnea| / (bound + slack) over the joints, per state."""
    err, limit = torque_errors(form, dyn, mode, q, qd, qdd)
    return (err / limit).max(axis=1)


def check_torque(name: str, target: str, method: str, form, dyn, mode, q, qd, qdd) -> float:
    """The largest |form - rnea| / (bound + slack) at the states, recorded (fuzz_record) under name."""
    err, limit = torque_errors(form, dyn, mode, q, qd, qdd)
    fuzz_record.record(name, target, method, mode, "torque", len(q), err.max(axis=0), limit,
                       form.certified_error(mode))
    return float((err / limit).max())


def seed_name(seed: int) -> str:
    return f"random seed {seed} ({'tree' if is_tree(seed) else 'chain'}, {robot(seed).dof} joints)"


def searched(form, dyn, mode, q, qd, qdd, seed: int, rounds: int = 8, width: int = 48):
    """The states a local search reached from the worst of (q, qd, qdd), each step keeping the
    better of a state and a random move of it within the box (error / bound, ascending)."""
    r = dyn.robot
    lower, upper, vel, acc = box(r)
    rng = np.random.default_rng(seed)
    worst = np.argsort(torque_ratio(form, dyn, mode, q, qd, qdd))[-4:]
    q, qd, qdd = (np.repeat(x[worst], width // 4, axis=0) for x in (q, qd, qdd))
    score = torque_ratio(form, dyn, mode, q, qd, qdd)
    for k in range(rounds):
        step = 0.3 * 0.6**k
        nq = np.clip(q + step * (upper - lower) * rng.normal(size=q.shape), lower, upper)
        nqd = np.clip(qd + step * vel * rng.normal(size=q.shape), -vel, vel)
        nqdd = np.clip(qdd + step * acc * rng.normal(size=q.shape), -acc, acc)
        trial = torque_ratio(form, dyn, mode, nq, nqd, nqdd)
        better = trial > score
        q[better], qd[better], qdd[better], score[better] = nq[better], nqd[better], nqdd[better], trial[better]
    return q, qd, qdd


def by_seed(seeds):
    """Each seed's tests on one worker (pytest-xdist --dist loadgroup), so its builds are made once."""
    return [pytest.param(seed, marks=pytest.mark.xdist_group(f"random{seed}")) for seed in seeds]


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("seed", by_seed(SEEDS))
def test_random_robot_builds_and_its_torque_stays_within_its_bound(seed, target):
    """The build succeeds (no internal error), and no state found, random, corner or searched,
    gives a torque error above the certified bound, in any mode of any candidate."""
    r = robot(seed)
    forms = built(seed, target)
    assert "compute" in forms, f"seed {seed} ({'tree' if is_tree(seed) else 'chain'}): no computed form at {target}"
    dyn = Dynamics(r, threads=1)
    q, qd, qdd = sample_states(r, 300, seed)
    cq, cqd, cqdd = corner_states(r, 300, seed + 1)
    q, qd, qdd = np.vstack([q, cq]), np.vstack([qd, cqd]), np.vstack([qdd, cqdd])
    for method, form in forms.items():
        for mode in form.modes:
            if form.certified_error(mode) is None:
                continue
            sq, sqd, sqdd = searched(form, dyn, mode, q, qd, qdd, seed + 2)
            ratio = check_torque(seed_name(seed), target, method, form, dyn, mode, np.vstack([q, sq]),
                                 np.vstack([qd, sqd]), np.vstack([qdd, sqdd]))
            assert ratio <= 1.0, (f"seed {seed} at {target}: the {method} form in {mode} exceeds its "
                                  f"certified torque bound {ratio:.3g}x")


@pytest.mark.parametrize("seed", by_seed(SEEDS))
def test_random_robot_parts_stay_within_their_bounds(seed):
    """Every part (gravity, mass matrix, Coriolis vector and matrix) of the 1% forms, in every
    mode, within its certified bound of Pinocchio's coefficients at random and corner states."""
    r = robot(seed)
    dyn = Dynamics(r, threads=1)
    q, qd, _ = sample_states(r, 200, seed + 3)
    cq, cqd, _ = corner_states(r, 200, seed + 4)
    q, qd = np.vstack([q, cq]), np.vstack([qd, cqd])
    values, ids = dyn.evaluate(q), dyn.coefficients.ids
    for method, form in built(seed, "1%").items():
        for mode in form.modes:
            bounds = form.certified_parts(mode)
            if bounds is None:
                continue
            for part in primitive()[1:]:
                truth = dyn.coefficients.part(part, values, ids, qd)
                err = np.abs(form.part(part, q, qd, mode) - truth)
                err = part_named(part).measure(err).max(axis=0)
                limit = bounds[part] + SLACK * np.abs(truth).max() + SLACK
                fuzz_record.record(seed_name(seed), "1%", method, mode, part, len(q), err, limit, bounds[part])
                assert np.all(err <= limit), (f"seed {seed}: the {method} form's {part} in {mode} exceeds its bound "
                                              f"{(err / limit).max():.3g}x")

"""The articulated-body recursion's lower bound of lambda_min(M) (forms/articulated.py) against Pinocchio's crba."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import robot
from random_robots import is_tree, random_urdf_file
from scipy.optimize import minimize
from test_definite import crba_smallest, seeded_and_corners

from cstab.forms.definite import articulated, floor
from cstab.forms.definite import search as definite
from cstab.model.dynamics import Dynamics
from cstab.model.robots import load_robot

ARMS = ["ur5", "panda", "kinova", "z1", "xarm7"]
# every joint revolute or continuous, a chain (tests/random_robots.py): robots no name in the suite tunes on
REVOLUTE_CHAINS = [s for s in range(200, 260) if not is_tree(s)][:40]


def _revolute_chain(seed: int, folder) -> bool:
    text = Path(random_urdf_file(seed, folder)).read_text()
    return 'type="prismatic"' not in text


@functools.cache
def arm_floor(name: str):
    """articulated_floor of a listed arm, once a run (each takes about a second)."""
    return articulated.articulated_floor(robot(name))


def unclipped_minimum(r, starts: int = 4, seed: int = 3) -> float:
    """The least eigenvalue of crba a local minimiser (Nelder-Mead) reaches from the lowest of a few
    thousand states over whole turns, not only the ranges (the bound holds for every angle)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (1500, r.dof))
    values = crba_smallest(r, q)
    best = float(values.min())
    for start in q[np.argsort(values)[:starts]]:
        found = minimize(lambda x: crba_smallest(r, x[None, :])[0], start, method="Nelder-Mead",
                         options={"maxfev": 600, "xatol": 1e-7, "fatol": 1e-13})
        best = min(best, float(found.fun))
    return best


@pytest.mark.parametrize("name", ARMS)
def test_the_arms_bound_is_within_the_least_seeded_eigenvalue_and_never_above_a_minimised_one(name):
    r = robot(name)
    found = arm_floor(name)
    assert found is not None and found.bound is not None
    assert 0 < found.bound <= crba_smallest(r, seeded_and_corners(r, 2000, 5)).min()
    assert found.bound <= unclipped_minimum(r)
    assert found.bound <= found.seen and found.share == pytest.approx(found.bound / found.seen)
    assert found.share >= 0.6  # measured 0.78 (Panda) to 0.999 (UR5); the chain bound's was below 1e-5
    assert found.bound > 1e4 * definite.chain_floor(r)


def test_ur5s_bound_is_nearly_its_least_eigenvalue():
    assert arm_floor("ur5").share > 0.99


def test_random_revolute_chains_bounds_are_never_above_a_minimised_eigenvalue(tmp_path):
    chains = [s for s in REVOLUTE_CHAINS if _revolute_chain(s, tmp_path)][:4]
    assert len(chains) == 4
    for seed in chains:
        r = load_robot(random_urdf_file(seed, tmp_path))
        found = articulated.articulated_floor(r)
        assert found is not None, seed
        if found.bound is not None:
            assert found.bound <= unclipped_minimum(r, starts=2), seed


def test_a_tree_a_slide_and_no_axis_have_no_recursion_bound(tmp_path):
    tree = next(s for s in range(100) if is_tree(s))
    assert articulated.articulated_floor(load_robot(random_urdf_file(tree, tmp_path))) is None
    slide = next(s for s in range(100) if not is_tree(s) and not _revolute_chain(s, tmp_path))
    assert articulated.articulated_floor(load_robot(random_urdf_file(slide, tmp_path))) is None


def _turn(axis: np.ndarray, angle: float) -> np.ndarray:
    """The 6 x 6 motion transform of a turn about `axis` through the origin."""
    rotation = pin.AngleAxis(angle, axis / np.linalg.norm(axis)).matrix()
    return np.asarray(pin.SE3(rotation, np.zeros(3)).action)


def test_every_candidate_is_unchanged_by_a_turn_about_its_axis_and_below_the_matrix_it_bounds():
    rng = np.random.default_rng(1)
    chain = articulated._Chain.of(robot("ur5").model)
    for trial in range(8):
        root = rng.normal(size=(6, 6))
        a = root @ root.T - (0.3 if trial % 2 else 0.0) * np.eye(6)  # indefinite too: M - mu I's bounds are
        axis = rng.normal(size=3)
        chain.frames[1] = articulated._axis_frame(axis)
        chain._below.clear()
        for choice in range(articulated._candidates()):
            low = chain._invariant_below(a, 1, choice)
            if low is None:
                continue
            assert np.linalg.eigvalsh(a - low)[0] >= 0  # below a, rounding included
            for angle in (0.3, 2.0, -1.1):
                x = _turn(axis, angle)
                assert np.allclose(x.T @ low @ x, low, rtol=0, atol=1e-12 * np.abs(low).max())


def test_robot_floor_takes_the_recursions_bound_without_a_search_and_calls_it_tight(monkeypatch):
    r = robot("ur5")
    monkeypatch.setattr(floor, "_FOUND", {})
    monkeypatch.setattr(floor, "exact_floor", lambda *a, **k: pytest.fail("searched"))
    bound, tight = floor.robot_floor(r, Dynamics(r, threads=1))
    assert bound == arm_floor("ur5").bound and tight


def test_a_pivot_the_recursion_proves_positive_is_a_pivot_of_m_minus_mu_i():
    """The recursion's exact counterpart: with each bound replaced by the articulated inertia at one q,
    the pivots are M(q) - mu I's tip-first LDL^T pivots (what the proof rests on)."""
    r = robot("ur5")
    model, data = r.model, r.model.createData()
    chain = articulated._Chain.of(model)
    q = np.random.default_rng(2).uniform(-3, 3, r.dof)
    mu = 0.01
    pin.forwardKinematics(model, data, q)
    pivots, above = [], None
    for k in reversed(range(chain.n)):
        whole = chain.inertias[k].copy()
        if above is not None:
            x = np.asarray(data.liMi[k + 2].inverse().action)  # body k -> body k+1 at q
            whole = whole + x.T @ above @ x
        s = chain.axes[k]
        d = s @ whole @ s - mu
        pivots.append(d)
        above = whole - np.outer(whole @ s, whole @ s) / d
    m = pin.crba(model, data, q) - mu * np.eye(r.dof)
    m = np.triu(m) + np.triu(m, 1).T
    expected = []  # tip-first: Schur complements from the last joint
    block = m.copy()
    for k in reversed(range(r.dof)):
        expected.append(block[k, k])
        block = block[:k, :k] - np.outer(block[:k, k], block[:k, k]) / block[k, k]
    assert np.allclose(pivots, expected, rtol=1e-10, atol=1e-12)

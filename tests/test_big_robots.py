"""Big and tree-shaped robots stay fast: a tree's unrelated pairs are not probed, what the forms share
is computed once, a plan too large or too long to win is refused before it is expanded or pruned,
and every stage is timed with -v."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import random_states, robot, run_cli
from random_robots import is_tree, random_urdf_file

from cstab.errors import ModelError
from cstab.forms.plan import compile as plan_compile
from cstab.model import memo
from cstab.model.coefficients import C
from cstab.model.dynamics import Dynamics
from cstab.model.expansion import MAX_NODES
from cstab.model.robots import load_robot
from cstab.reduce import step
from cstab.reduce.economies import JointEffects, row_weights, torque_bounds
from cstab.reduce.target import Target

TREE_SEED = 2  # random_urdf(2): 8 joints, a tree


def chain_urdf(joints: int) -> str:
    """A chain of `joints` revolute joints about alternating axes, each link a box of 1 kg."""
    parts = ['<?xml version="1.0"?><robot name="long"><link name="l0"/>']
    for i in range(1, joints + 1):
        axis = "0 1 0" if i % 2 else "1 0 0"  # none parallel to gravity
        parts.append(f'<link name="l{i}"><inertial><origin xyz="0.1 0.02 0.05"/><mass value="1"/>'
                     '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>'
                     f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
                     f'<origin xyz="0.2 0 0.1"/><axis xyz="{axis}"/>'
                     '<limit lower="-2" upper="2" effort="100" velocity="2"/></joint>')
    return "".join(parts) + "</robot>"


def test_a_trees_pairs_on_different_branches_are_exactly_zero_and_the_torque_is_rneas(tmp_path):
    assert is_tree(TREE_SEED)
    r = load_robot(random_urdf_file(TREE_SEED, tmp_path))
    dyn = Dynamics(r)
    assert 0 < len(dyn._probed) < r.dof * (r.dof + 1) // 2  # some pairs are on different branches
    q, qd, qdd = random_states(r, 100, seed=4)
    values = dyn.evaluate(q)
    ids = dyn.coefficients.ids
    carried = {(j, k) for p, (j, k) in enumerate([(j, k) for j in range(r.dof) for k in range(j, r.dof)])
               if p in set(dyn._probed)}
    unrelated = np.array([kind == C and (j, k) not in carried for kind, _, j, k in ids.tolist()])
    assert unrelated.any() and np.all(values[:, unrelated] == 0.0)
    tau = dyn.coefficients.torque(values, ids, qd, qdd)
    ref = dyn.torque(q, qd, qdd)
    assert np.all(np.abs(tau - ref) <= 1e-9 * np.abs(ref).max(axis=1, keepdims=True))


def test_torque_bounds_are_the_weighted_sums_of_the_dense_product():
    rng = np.random.default_rng(0)
    weights = np.zeros((40, 5))
    weights[np.arange(40), rng.integers(0, 5, 40)] = rng.uniform(0.1, 3, 40)
    weights[::7, 0] += 1.5  # a coefficient in two rows, as I_ij is
    magnitude = np.abs(rng.normal(size=(9, 40)))
    assert np.allclose(torque_bounds(magnitude, row_weights(weights)), magnitude @ weights, rtol=1e-14, atol=0)


def test_the_joint_effects_are_computed_once_per_robot_and_shared_by_every_form(monkeypatch):
    calls = []
    original = step.joint_effects
    monkeypatch.setattr(step, "joint_effects", lambda dyn, r: calls.append(r) or original(dyn, r))
    fresh = dataclasses.replace(robot("rod3"))  # a new robot object: nothing known of it yet
    first = step.reduce_robot(fresh, Target.parse("1%"), drop_share=None)
    second = step.reduce_robot(fresh, Target.parse("1%"), drop_share=0.5)
    assert len(calls) == 1 and first.effects.peak is second.effects.peak  # the derived effects replace only effect


def test_a_plan_whose_undroppable_joints_exceed_the_samples_limit_is_refused_before_its_expansion(tmp_path):
    path = tmp_path / "long.urdf"
    path.write_text(chain_urdf(10))
    r = load_robot(str(path))
    n = r.dof
    assert 5**n > MAX_NODES
    target = np.full(n, 0.01)
    moving = JointEffects(effect=np.full((n, n), 1.0), peak=np.full(n, 50.0), samples=1)
    with pytest.raises(ModelError, match=r"at least 10 joints .* needs at least 9,765,625 samples \(over"):
        plan_compile._within_size(r, moving, target)
    still = JointEffects(effect=np.full((n, n), 0.004), peak=np.full(n, 50.0), samples=1)
    plan_compile._within_size(r, still, target)  # every joint may be dropped: no refusal


def test_the_count_of_never_pruned_terms_is_the_one_of_the_terms_by_joints_array():
    rng = np.random.default_rng(1)
    coef = rng.normal(size=(30, 12)) * (rng.random((30, 12)) < 0.6)
    alpha = rng.integers(0, 3, (30, 2)) * (rng.random((30, 1)) < 0.8)
    weights = rng.uniform(0, 2, (12, 3)) * (rng.random((12, 3)) < 0.5)
    for limit in (np.array([0.5, 1.0, 0.2]), np.array([0.5, -1.0, 0.2])):  # a joint over its target: all terms
        rows, cols = np.nonzero(coef)
        bound = np.abs(coef[rows, cols])[:, None] * weights[cols]
        dense = int(np.count_nonzero(np.any(bound > limit, axis=1) & alpha[rows].any(axis=1)))
        assert plan_compile._never_pruned(coef, alpha, weights, limit, block_bytes=100) == dense


def test_build_with_v_times_every_stage_on_stderr(tmp_path, monkeypatch):
    monkeypatch.setattr(memo, "FORMS_KEPT", 0)  # a form another test compiled would be copied, no stage run
    result = run_cli("-v", "build", "rod3", "--max-error", "1%", "-o", tmp_path / "rod3.h", ok=True)
    for stage in ("joint effects at sampled configurations", "computed form", "plan", "exact expansion",
                  "the grid the target would need"):
        assert any(stage in line and line.rstrip().endswith(" s") for line in result.stderr.splitlines()), stage
    assert "rod3: computed form: " not in result.stdout and "\033[" not in result.stderr  # no status line off a terminal


def test_a_plans_fit_over_the_reductions_joints_is_the_reductions_read_back(monkeypatch):
    from cstab.model import expansion

    calls = []
    original = expansion.fit
    monkeypatch.setattr(memo, "FORMS_KEPT", 0)  # compiled here, not copied from a form another test compiled
    monkeypatch.setattr(expansion, "fit", lambda *a: calls.append(a[2]) or original(*a))
    fresh = dataclasses.replace(robot("rod1"))  # one joint, no chain: the plan's bases are the expansion's
    plan = plan_compile.compile_plan(fresh, Target.parse("1%"))
    assert len(calls) == 1  # the reduction's expansion; the plan's fit is read back
    other = dataclasses.replace(robot("rod1"))
    monkeypatch.setattr(step, "robot_expansion", lambda dyn, r: None)  # no expansion before: the plan fits itself
    alone = plan_compile.compile_plan(other, Target.parse("1%"))
    assert len(calls) == 2 and np.array_equal(plan.value, alone.value) and plan.terms == alone.terms

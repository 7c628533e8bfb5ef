"""Joint independence (structural and numerical), pruning budgets and error bounds, and a pruned
grid's mass matrix positive definite at every node."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import exact, random_states, robot, table

from cstab.forms.grid.build import build
from cstab.forms.parts import part as part_named
from cstab.forms.parts import primitive
from cstab.model.coefficients import I
from cstab.model.dynamics import Dynamics
from cstab.model.robots import load_robot
from cstab.reduce.economies import CONSTANT, PRUNED, TABULATED, structural_independence
from cstab.reduce.target import Target

# One worker runs this module (pytest-xdist --dist loadgroup): its grids are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("reduce")

SYMMETRIC_WRIST = """<?xml version="1.0"?>
<robot name="wrist">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0 0 0.3"/><mass value="2"/>
      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="roll" type="revolute">
    <parent link="arm"/><child link="disc"/><origin xyz="0 0 0.6"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="5" velocity="4"/>
  </joint>
  <link name="disc">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.003"/></inertial>
  </link>
</robot>
"""


def test_ur5_first_joint_is_structurally_independent():
    t = table("ur5", ("3",), "0")
    assert [d.name for d in t.dropped] == ["shoulder_pan_joint"]
    assert t.dropped[0].reason == "base joint axis parallel to gravity"
    assert np.max(t.dropped[0].bound) < 1e-9


def test_symmetric_last_link_is_detected(tmp_path):
    path = tmp_path / "wrist.urdf"
    path.write_text(SYMMETRIC_WRIST)
    r = load_robot(str(path))
    assert structural_independence(r) == {1: "last link's mass is symmetric about its joint axis"}
    t, _ = build(r, resolution=["8"], tolerance=Target.parse("0"))
    assert t.grid.joints == [0]
    asym = SYMMETRIC_WRIST.replace('iyy="0.002"', 'iyy="0.0025"')
    path.write_text(asym)
    assert structural_independence(load_robot(str(path))) == {}


def test_tilted_base_axis_is_dropped_numerically():
    """so101's base axis is a hair off vertical: only the numerical test catches it, with a bound
    derived from the exact expansion (not sampled)."""
    r = robot("so101")
    assert 0 not in structural_independence(r)
    t = table("so101", ("2",), "0.1%")
    dropped = {d.name: d for d in t.dropped}
    assert "shoulder_pan" in dropped and dropped["shoulder_pan"].reason.startswith("bounded")
    assert 0 < np.max(dropped["shoulder_pan"].bound) < 1e-4


def test_tolerance_zero_drops_only_exact_independence():
    t = table("so101", ("2",), "0")
    assert t.dropped == ()


def test_error_bound_holds_within_the_tolerance_per_joint():
    """The reduction's bound is within tolerance, and measured errors at nodes stay within the bound."""
    t = table("ur5", ("6",), "0.5%")
    assert np.all(t.error_bound <= t.tolerance * (1 + 1e-12))
    assert t.counts["pruned"] > 20 and t.counts["constant"] >= 1
    q, qd, qdd = random_states(robot("ur5"), 400, seed=10, on_nodes_of=t)
    err = np.abs(t.torque(q, qd, qdd, "nearest") - exact("ur5", q, qd, qdd))
    assert np.all(err.max(axis=0) <= t.error_bound + 1e-9)


def test_pruned_costs_are_recorded_and_sum_to_the_bound():
    t = table("ur5", ("6",), "0.5%")
    dropped = sum(d.bound for d in t.dropped)
    assert t.error_bound == pytest.approx(dropped + t.cost.sum(axis=0))
    assert np.all(t.cost[t.status == TABULATED] == 0)
    assert np.all(np.isnan(t.constant[t.status != CONSTANT]))
    assert (t.status == PRUNED).sum() == t.counts["pruned"]


def test_absolute_tolerance_is_per_joint_in_newton_metres():
    t = table("rod3", ("8",), "0.5")
    assert t.tolerance.tolist() == [0.5, 0.5, 0.5]
    assert np.all(t.error_bound <= 0.5)


def test_dropping_reduces_storage_against_the_memo_formula():
    t = table("rod3", ("16",), "0")
    assert t.memo_entries() == 30 * 16**3  # [n(n+1)(n+2)/2] m^n, n = 3
    assert t.data.size == 17 * 16**2  # theta1 dropped; 17 coefficients vary


URDFS = Path(__file__).parent / "urdf"


@pytest.mark.parametrize("urdf, target", [("tilted_base.urdf", "0"), ("tilted_base.urdf", "1%"),
                                          ("nearly_symmetric_last.urdf", "0"), ("nearly_symmetric_last.urdf", "1%")])
def test_a_joint_held_by_a_structure_true_to_1e_9_carries_a_derived_bound_that_holds(urdf, target):
    """A base axis 5e-10 rad from gravity, a last link 9e-10 m from symmetric (heavy links, where
    that shows): the joint is still held, its bound is no longer 0, and every candidate's torque
    and parts stay within their bounds at random and corner states (before, the build stopped on
    an internal error, or printed a bound below what it did)."""
    from test_random_robots import corner_states, torque_ratio

    from cstab.forms.choose import choose

    r = load_robot(str(URDFS / urdf))
    form, candidates = choose(r, Target.parse(target), None)
    assert form.dropped and max(float(d.bound.max()) for d in form.dropped) > 0
    dyn = Dynamics(r, threads=1)
    q, qd, qdd = corner_states(r, 300, 4)
    values, ids = dyn.evaluate(q), dyn.coefficients.ids
    for c in (c for c in candidates if c.form is not None):
        for mode in c.form.modes:
            assert torque_ratio(c.form, dyn, mode, q, qd, qdd).max() <= 1.0, (c.method, mode)
            bounds = c.form.certified_parts(mode)
            for part in primitive()[1:]:
                truth = dyn.coefficients.part(part, values, ids, qd)
                err = np.abs(c.form.part(part, q, qd, mode) - truth)
                err = part_named(part).measure(err).max(axis=0)
                assert np.all(err <= bounds[part] + 1e-12 * np.abs(truth).max() + 1e-12), (c.method, mode, part)


def test_pruning_never_leaves_an_indefinite_mass_matrix_at_any_grid_node():
    """so101 at M = 8 pruned I_01 and I_03 into 3 indefinite nodes of 59,049; now every node's
    M is positive definite, so everywhere under nearest and linear look-up."""
    t = table("so101", ("8",), "0.1%")
    n = t.dof
    rows = np.asarray(t.data).reshape(t.grid.size, -1)
    tab = np.flatnonzero(t.status == 0)
    m = np.zeros((t.grid.size, n, n))
    for col, k in enumerate(tab):
        kind, i, j, _ = t.ids[k]
        if kind == I:
            m[:, i, j] = m[:, j, i] = rows[:, col]
    for k in np.flatnonzero((t.status == 1) & (t.ids[:, 0] == I)):
        _, i, j, _ = t.ids[k]
        m[:, i, j] = m[:, j, i] = t.constant[k]
    assert np.linalg.eigvalsh(m).min() > 0

"""The coefficient engine against Pinocchio's rnea, crba and gravity, at seeded random states."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_states, robot

from cstab.model.coefficients import C, CoefficientSet, G, I
from cstab.model.dynamics import Dynamics

ROBOTS = ["rod1", "rod3", "ur5", "ur3", "ur10", "panda", "z1", "so101", "xarm7", "double_pendulum"]


@pytest.mark.parametrize("name", ROBOTS)
def test_memo_form_reproduces_rnea(name):
    """G + I qdd + sum_{j<=k} C_ijk qd_j qd_k == rnea(q, qd, qdd) to 1e-9 relative."""
    r = robot(name)
    dyn = Dynamics(r)
    q, qd, qdd = random_states(r, 300, seed=1)
    qd, qdd = 3 * qd, 3 * qdd  # beyond the bounds too: the identity holds for any state
    values = dyn.evaluate(q)
    tau = dyn.coefficients.torque(values, dyn.coefficients.ids, qd, qdd)
    ref = dyn.torque(q, qd, qdd)
    scale = np.abs(ref).max(axis=1, keepdims=True)
    assert np.all(np.abs(tau - ref) <= 1e-9 * scale)


@pytest.mark.parametrize("name", ["rod3", "ur5", "panda", "xarm7"])
def test_inertia_and_gravity_match_crba_and_generalized_gravity(name):
    """I from RNEA probes equals CRBA's mass matrix; G equals computeGeneralizedGravity."""
    r = robot(name)
    dyn = Dynamics(r)
    cset = CoefficientSet(r.dof)
    q, _, _ = random_states(r, 20, seed=2)
    values = dyn.evaluate(q)
    data = r.model.createData()
    ids = cset.ids
    for row, angles in zip(values, q):
        config = r.configuration(angles[None])[:, 0]
        mass = pin.crba(r.model, data, config)
        mass = np.triu(mass) + np.triu(mass, 1).T
        gravity = pin.computeGeneralizedGravity(r.model, data, config)
        for value, (kind, i, j, _) in zip(row, ids):
            if kind == G:
                assert value == pytest.approx(gravity[i], abs=1e-10 * max(1, abs(gravity).max()))
            elif kind == I:
                assert value == pytest.approx(mass[i, j], abs=1e-10 * max(1, abs(mass).max()))


def test_coriolis_coefficients_match_pinocchio_christoffel_form():
    """C_ijk from probes equals the quadratic form of Pinocchio's Coriolis matrix."""
    r = robot("ur5")
    dyn = Dynamics(r)
    cset = CoefficientSet(r.dof)
    q, qd, _ = random_states(r, 10, seed=3)
    values = dyn.evaluate(q)
    data = r.model.createData()
    c_ids = cset.ids[cset.ids[:, 0] == C]
    for row, angles, v in zip(values, q, qd):
        config = r.configuration(angles[None])[:, 0]
        coriolis = pin.computeCoriolisMatrix(r.model, data, config, v) @ v
        ours = np.zeros(r.dof)
        for value, (_, i, j, k) in zip(row[cset.ids[:, 0] == C], c_ids):
            ours[i] += value * v[j] * v[k]
        assert ours == pytest.approx(coriolis, abs=1e-9 * max(1.0, np.abs(coriolis).max()))


def test_coefficient_counts_follow_the_memo():
    """Per joint: 1 G, n I's and n(n+1)/2 C's; stored: n + n(n+1)/2 + n^2(n+1)/2."""
    for n in range(1, 8):
        cset = CoefficientSet(n)
        assert cset.size == n + n * (n + 1) // 2 + n * n * (n + 1) // 2
        assert (cset.ids[:, 0] == C).sum() == n * n * (n + 1) // 2
        upper = cset.ids[cset.ids[:, 0] == I]
        assert np.all(upper[:, 1] <= upper[:, 2])

"""The one chain recursion (cstab/model/recursion.py) in an arithmetic cstab does not ship: numpy floats.

An arithmetic defined here, outside the package, runs the same forward pass, RNEA and composite-
rigid-body algorithm the computed form's programs and bounds run, and gives Pinocchio's
`rnea`, `crba` and body motion (`forwardKinematics`) at random states, revolute and prismatic
joints, chains and trees, in both frame conventions.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import robot
from random_robots import random_urdf_file

from cstab.forms.computed.frames import CONVENTIONS, frames
from cstab.model.recursion import Arithmetic, crba, forward, rnea

TOLERANCE = 1e-9  # relative to the largest value: snapped placements (1e-12) and float64 rounding


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class Floats(Arithmetic):
    """The chain at one state (q, qd, qdd) in numpy float64: a vector is (3,), a rotation (3, 3)."""

    def __init__(self, r, chosen, q, qd, qdd, gravity: bool = True):
        self.links, self.parameters = chosen.links, chosen.parameters
        self.q, self.qd, self.qdd = q, qd, qdd
        self.g = np.asarray(r.gravity, dtype=float) if gravity else np.zeros(3)

    def zero(self):
        return np.zeros(3)

    def add(self, a, b):
        return a + b

    def sub(self, a, b):
        return a - b

    def cross(self, a, b):
        return np.cross(a, b)

    def scale(self, s, x):
        return s * x

    def turn(self, rotation, x):
        return rotation @ x

    def turn_back(self, rotation, x):
        return rotation.T @ x

    def placement(self, i):
        return self.links[i].rotation, self.links[i].translation

    def axis(self, i):
        return self.links[i].axis

    def displacement(self, i):
        return self.q[i]

    def joint_rotation(self, i):
        k = skew(self.links[i].axis)
        angle = self.q[i] + self.links[i].offset
        return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * k @ k

    def rates(self, i):
        return self.qd[i], self.qdd[i]

    def base_acceleration(self):
        return -self.g

    def body(self, i):
        p = self.parameters[i]
        return p[0], p[1:4], np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])

    def inertia(self, inertia, x):
        return inertia @ x

    def project(self, i, x):
        return float(self.links[i].axis @ x)

    def turn_inertia(self, rotation, inertia):
        return rotation @ inertia @ rotation.T

    def shift_inertia(self, inertia, m, h, p):
        moved = (p @ p) * np.eye(3) - np.outer(p, p)
        return inertia + 2 * (p @ h) * np.eye(3) - np.outer(h, p) - np.outer(p, h) + m * moved

    def add_inertia(self, a, b):
        return a[0] + b[0], a[1] + b[1], a[2] + b[2]


def subjects(tmp_path_factory) -> list:
    folder = tmp_path_factory.mktemp("recursion")
    return [robot("rod3"), robot("double_pendulum"), *(robot(random_urdf_file(seed, folder)) for seed in (1, 2, 4))]


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    return subjects(tmp_path_factory)


def states(r, count: int, seed: int):
    rng = np.random.default_rng(seed)
    lower = np.array([j.lower for j in r.joints])
    upper = np.array([j.upper for j in r.joints])
    velocity = np.array([j.velocity for j in r.joints])
    for _ in range(count):
        yield (rng.uniform(lower, upper), rng.uniform(-velocity, velocity), rng.uniform(-10.0, 10.0, r.dof))


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_the_recursion_in_numpy_floats_gives_pinocchios_rnea_and_crba(robots, convention):
    for r in robots:
        chosen = frames(r, convention)
        data = r.model.createData()
        kinds = {j.type for j in r.joints}
        for q, qd, qdd in states(r, 4, r.dof):
            config = r.configuration_of(q)
            truth = pin.rnea(r.model, data, config, qd, qdd)
            tau = np.array(rnea(Floats(r, chosen, q, qd, qdd)))
            assert np.allclose(tau, truth, rtol=0, atol=TOLERANCE * np.abs(truth).max()), (r.name, kinds, convention)
            mass = pin.crba(r.model, data, config)
            upper = crba(Floats(r, chosen, q, qd, qdd))
            got = np.zeros((r.dof, r.dof))
            for (i, j), value in upper.items():
                got[i, j] = got[j, i] = value
            assert np.allclose(got, np.triu(mass) + np.triu(mass, 1).T, rtol=0, atol=TOLERANCE * np.abs(mass).max())


def test_the_forward_pass_gives_pinocchios_body_velocities_and_accelerations_in_the_joint_frames(robots):
    """What frame kinematics will reuse: each body's (v, w) and spatial (a, dw) after its joint,
    in its own frame (Pinocchio's joint frames here), with the base at rest (no gravity)."""
    for r in robots:
        chosen = frames(r, "pinocchio")
        data = r.model.createData()
        for q, qd, qdd in states(r, 3, 7 + r.dof):
            pin.forwardKinematics(r.model, data, r.configuration_of(q), qd, qdd)
            for body in forward(Floats(r, chosen, q, qd, qdd, gravity=False)):
                v, a = data.v[body.index + 1], data.a[body.index + 1]
                scale = 1.0 + max(np.abs(v.vector).max(), np.abs(a.vector).max())
                for got, want in ((body.v, v.linear), (body.w, v.angular), (body.a, a.linear), (body.dw, a.angular)):
                    assert np.allclose(got, want, rtol=0, atol=TOLERANCE * scale), r.name

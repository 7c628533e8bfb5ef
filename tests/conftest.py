"""Shared fixtures: robots, built tables (cached per session) and exact torques."""

from __future__ import annotations

import functools
import os

import numpy as np
import pytest

from cstab.build import build
from cstab.dynamics import Dynamics
from cstab.robots import load_robot

os.environ.setdefault("OMP_NUM_THREADS", "1")
LOCKS = {"panda": ("panda_finger_joint1=0", "panda_finger_joint2=0")}


@functools.cache
def robot(name: str, params: tuple[str, ...] = ()):
    return load_robot(name, params=params, lock=LOCKS.get(name, ()))


@functools.cache
def table(name: str, resolution: tuple[str, ...] = ("8",), tolerance: str = "0", params: tuple[str, ...] = ()):
    return build(robot(name, params), resolution=resolution, tolerance=tolerance)[0]


def exact(name: str, q, qd, qdd, params: tuple[str, ...] = ()) -> np.ndarray:
    """Pinocchio's rnea at states (N, n)."""
    return Dynamics(robot(name, params)).torque(np.atleast_2d(q), np.atleast_2d(qd), np.atleast_2d(qdd))


def random_states(r, count: int, seed: int, on_nodes_of=None):
    """Seeded states within the joint ranges and state bounds; optionally snapped to grid nodes."""
    rng = np.random.default_rng(seed)
    lower = np.array([j.lower for j in r.joints])
    upper = np.array([j.upper for j in r.joints])
    q = rng.uniform(lower, upper, (count, r.dof))
    if on_nodes_of is not None:
        for axis in on_nodes_of.grid.axes:
            q[:, axis.joint] = axis.values()[rng.integers(0, axis.nodes, count)]
    vel = np.array([j.velocity for j in r.joints])
    acc = np.array([j.acceleration for j in r.joints])
    return q, rng.uniform(-vel, vel, (count, r.dof)), rng.uniform(-acc, acc, (count, r.dof))


@pytest.fixture
def fresh_dir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path

"""Seeded states within a robot's joint ranges and state bounds, for every measured error."""

from __future__ import annotations

import numpy as np

from ..errors import InputError


def sample_states(robot, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, qd, qdd), each (count, n): uniform in the joint ranges [rad or m], the velocity
    limits [rad/s or m/s] and the acceleration bounds [rad/s² or m/s²]."""
    if count < 1:
        raise InputError(f" {count}: must be at least 1", "samples")
    rng = np.random.default_rng(seed)
    lower = np.array([j.lower for j in robot.joints])
    upper = np.array([j.upper for j in robot.joints])
    vel = np.array([j.velocity for j in robot.joints])
    acc = np.array([j.acceleration for j in robot.joints])
    return (rng.uniform(lower, upper, (count, robot.dof)), rng.uniform(-vel, vel, (count, robot.dof)),
            rng.uniform(-acc, acc, (count, robot.dof)))

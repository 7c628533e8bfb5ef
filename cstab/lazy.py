"""Evaluate grid tables too large to build: compute only the nodes that the given states touch."""

from __future__ import annotations

import numpy as np

from .dynamics import Dynamics
from .grid import Grid
from .reduce import reference_values
from .robots import Robot


def torque(robot: Robot, dyn: Dynamics, grid: Grid, q, qd, qdd, interp: str) -> np.ndarray:
    """Torques (N, n) from an exact (unpruned) table on `grid`, evaluated node by node as needed."""
    stencil = list(grid.stencil(q, interp))
    flat = np.concatenate([f for f, _ in stencil])
    nodes, inverse = np.unique(flat, return_inverse=True)
    angles = np.broadcast_to(reference_values(robot), (len(nodes), robot.dof)).copy()
    for a, stride in zip(grid.axes, grid.strides):
        angles[:, a.joint] = a.values()[(nodes // stride) % a.nodes]
    values = dyn.evaluate(angles)[inverse].reshape(len(stencil), len(q), -1)
    weights = np.stack([w for _, w in stencil])[:, :, None]
    coefficients = (values * weights).sum(axis=0)
    return dyn.coefficients.torque(coefficients, dyn.coefficients.ids, qd, qdd)

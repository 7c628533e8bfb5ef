"""Certified errors of grid tables: derived from each coefficient's exact expansion.

Every coefficient is an exact trigonometric (Chebyshev, for prismatic joints) polynomial in
the joint values, c(q) = sum_a A_a prod_j phi_{a_j}(q_j) (model.expansion.exact_fit, one axis
per joint), and a grid's interpolation is a tensor product of 1-D operators L_j, so

    c - L c = sum_a A_a (prod_j phi_{a_j} - prod_j L_j phi_{a_j})
    |prod phi - prod L phi| <= sum_j (prod_{i<j} max|L_i phi_{a_i}|) max|phi_{a_j} - L_j phi_{a_j}|

since |phi| <= 1. The two 1-D maxima are taken for each basis function on each axis's own
nodes (nearest, multilinear, or Catmull-Rom with its quadratic ghost nodes), by evaluation at
20,001 points plus the most the functions can change between them (their slopes are bounded:
|d phi/dq| <= k for cos kq, sin kq; Markov's inequality for Chebyshev T_k). A joint dropped
at its reference value moves c by at most the sum over the terms that depend on it of |A_a|
max |phi(q_j) - phi(reference)| over its range. Pruning and freezing are bounded against the
interpolant (node values: reduce.prune), which nearest and multilinear interpolation cannot
leave and Catmull-Rom exceeds by at most its Lebesgue constant per axis, as it does the
storage type's rounding. Weighted by the worst velocity and acceleration products, the sum
is a per-joint torque bound over the ranges and the state bounds.
"""

from __future__ import annotations

import numpy as np

from ...model.expansion import Basis, derivative_factor, held_change
from ...reduce.derived import robot_expansion
from ...reduce.economies import (
    coefficient_weights,
    per_coefficient_cost,
    reference_values,
)

MODES = ("nearest", "linear", "cubic")


def _catmull_rom_lebesgue(samples: int = 200_001) -> float:
    """The largest sum_i |w_i(t)| over a Catmull-Rom cell, interior or next to a quadratic ghost
    node (how far the interpolant can exceed its node values), by dense evaluation of these
    polynomials in t, times 1.01 for what lies between samples."""
    t = np.linspace(0.0, 1.0, samples)
    t2, t3 = t * t, t * t * t
    w = np.stack([(-t3 + 2 * t2 - t) / 2, (3 * t3 - 5 * t2 + 2) / 2, (-3 * t3 + 4 * t2 + t) / 2, (t3 - t2) / 2])
    low = np.stack([np.zeros_like(t), w[1] + 3 * w[0], w[2] - 3 * w[0], w[3] + w[0]])  # ghost below node 0
    high = np.stack([w[0] + w[3], w[1] - 3 * w[3], w[2] + 3 * w[3], np.zeros_like(t)])  # ghost above the last
    return 1.01 * max(float(np.abs(x).sum(axis=0).max()) for x in (w, low, high))


CUBIC_LEBESGUE = _catmull_rom_lebesgue()
# bounds of the interpolant's slope in units of max |phi'| (nearest: flat in a cell; linear: a
# difference quotient of phi, at most max |phi'| by the mean value theorem; Catmull-Rom: its
# weights' slopes sum to 0 and to at most 3/h in size, ghosts included, and act on node values
# within 3h of each other, which differ by at most 3h max |phi'|: 9)
LIPSCHITZ = {"nearest": 0.0, "linear": 1.0, "cubic": 9.0}
# the interpolant's slope times the step, per unit of the largest node value (what a rounded
# node coordinate moves it by, forms/grid/c.py): one step between nodes within 2 (linear), and
# sum |w'(t)| <= 3 on nodes within 2 of each other in size (Catmull-Rom, ghosts included)
NODE_SLOPE = {"nearest": 0.0, "linear": 2.0, "cubic": 6.0}


def one_dimensional(axis, basis: Basis, samples: int = 20_001) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per mode, (max |phi_k - L phi_k|, max |L phi_k|) over the axis for each basis function,
    where L is the axis's own 1-D interpolation of the function's node values (grid.Axis):
    the largest value at `samples` (at least 40 per cell) evenly spaced points, plus the most the
    difference can grow between neighbours (slopes: |phi'| <= derivative_factor, |(L phi)'| <= the
    smaller of LIPSCHITZ[mode] max |phi'| and NODE_SLOPE[mode] / h, as |phi| <= 1)."""
    samples = max(samples, 40 * axis.nodes + 1)
    span = 2 * np.pi if axis.periodic else axis.upper - axis.lower
    x = axis.lower + np.linspace(0.0, span, samples)
    spacing = span / (samples - 1)
    exact = basis.values(x)
    nodes = basis.values(axis.values())
    slope = derivative_factor(basis, 1)
    out = {}
    k0, k1, t = axis.bracket(x)
    nearest = nodes[axis.nearest(x)]
    linear = (1 - t)[:, None] * nodes[k0] + t[:, None] * nodes[k1]
    idx, w = axis.cubic(x)
    cubic = (w[:, :, None] * nodes[idx]).sum(axis=1)
    for mode, approx in (("nearest", nearest), ("linear", linear), ("cubic", cubic)):
        margin = spacing * (slope + np.minimum(LIPSCHITZ[mode] * slope, NODE_SLOPE[mode] / axis.step)) / 2
        out[mode] = (np.abs(exact - approx).max(axis=0) + margin, np.abs(approx).max(axis=0) + margin)
    return out


def certify(table, dyn, robot, found=None) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Per interpolation mode ("nearest", "linear", "cubic"): the (n,) certified torque error bound
    [N·m or N] of `table` over the joint ranges and state bounds, and the (K,) bound of each
    coefficient's own error (what the model's parts are bounded from, Form.certified_parts);
    ({}, {}) where no exact expansion is available (too many joints, or dynamics beyond the
    bases). `found`: robot_expansion's."""
    found = robot_expansion(dyn, robot) if found is None else found
    if found is None:
        return {}, {}
    bases, alpha, coef, zeroed = found
    weights = coefficient_weights(robot)  # (K, n)
    magnitude = np.abs(coef)  # (A, K)
    axis_of = {b.joint: a for a, b in enumerate(bases)}
    axis_by_joint = {ax.joint: ax for ax in table.grid.axes}
    per_coefficient = {mode: np.zeros(coef.shape[1]) for mode in MODES}
    axes_1d = []
    for joint, a in axis_of.items():
        basis = bases[a]
        if joint not in axis_by_joint:  # dropped: held at its reference value
            change = held_change(basis, robot.joints[joint], float(reference_values(robot)[joint]))
            moved = (change[alpha[:, a]][:, None] * magnitude).sum(axis=0)
            for mode in MODES:
                per_coefficient[mode] += moved
            continue
        axes_1d.append((a, one_dimensional(axis_by_joint[joint], basis)))
    for mode in MODES:  # telescoping over the tabulated axes: prod phi - prod L phi
        before = np.ones(len(alpha))  # prod over earlier axes of max |L phi|
        for a, tables in axes_1d:
            error, size = tables[mode]
            per_coefficient[mode] += ((before * error[alpha[:, a]])[:, None] * magnitude).sum(axis=0)
            before = before * size[alpha[:, a]]
    # the stored numbers' rounding (float32 or float64) and float64 evaluation, on |c| <= sum |A|
    unit = float(np.finfo(table.data.dtype).eps) / 2 + 64 * 2.0**-53
    rounding = unit * magnitude.sum(axis=0)
    spread = CUBIC_LEBESGUE ** len(table.grid.axes)
    # what the expansion left out (|r| <= zeroed): r itself, its interpolant (at most the
    # Lebesgue constant times it), and its change where dropped joints are held (twice it)
    for mode in MODES:
        per_coefficient[mode] += (3.0 + (spread if mode == "cubic" else 1.0)) * zeroed
    reduction = table.cost.sum(axis=0)  # pruning and freezing, against the interpolant
    # Catmull-Rom can overshoot its nodes: the node-based pruning costs and the rounding are
    # carried through at most its Lebesgue constant per axis (spread)
    out = {mode: (per_coefficient[mode] + rounding) @ weights + reduction for mode in ("nearest", "linear")}
    out["cubic"] = (per_coefficient["cubic"] + spread * rounding) @ weights + spread * reduction
    reduced = per_coefficient_cost(table.cost, weights)
    each = {mode: per_coefficient[mode] + rounding + reduced for mode in ("nearest", "linear")}
    each["cubic"] = per_coefficient["cubic"] + spread * (rounding + reduced)
    return out, each


def sections_needed(dyn, robot, target: np.ndarray) -> dict[str, int] | None:
    """Per mode, the fewest sections per joint M (the memo's m, the same on every tabulated axis)
    at which the interpolation part of the certified bound alone meets `target` (n,) [N·m or N]:
    it falls as 1/M (nearest) and 1/M^2 (linear). None without an exact expansion."""
    found = robot_expansion(dyn, robot)
    if found is None:
        return None
    bases, alpha, coef, _ = found
    weights = coefficient_weights(robot)
    magnitude = np.abs(coef)
    unit = {mode: np.zeros(coef.shape[1]) for mode in MODES}  # the bound at M = 1
    for a, basis in enumerate(bases):
        joint = robot.joints[basis.joint]
        span = joint.upper - joint.lower
        first = (derivative_factor(basis, 1)[alpha[:, a]][:, None] * magnitude).sum(axis=0)
        second = (derivative_factor(basis, 2)[alpha[:, a]][:, None] * magnitude).sum(axis=0)
        unit["nearest"] += 0.5 * span * first
        unit["linear"] += span * span / 8.0 * second
    safe = np.maximum(target, 1e-300)
    need = {"nearest": (unit["nearest"] @ weights / safe).max(), "linear": np.sqrt((unit["linear"] @ weights / safe).max())}
    return {mode: int(np.ceil(max(m, 1.0))) for mode, m in need.items()}

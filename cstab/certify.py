"""Certified errors of grid tables: derived from each coefficient's exact expansion, never sampled.

Every coefficient is an exact trigonometric (Chebyshev, for prismatic joints) polynomial in
the joint values, c(q) = sum_a A_a prod_j phi_{a_j}(q_j) (spectral.exact_fit, one axis per
joint). Its derivatives are therefore bounded by the expansion itself: |d phi/dq| <= k and
|d^2 phi/dq^2| <= k^2 for cos kq and sin kq (Markov's inequalities for Chebyshev T_k:
k^2 and k^2 (k^2 - 1) / 3 per unit of u, times (2 / (upper - lower)) per derivative). Then,
per cell of the grid, with steps h_i:

    nearest node:        |c - c(node)| <= sum_i (h_i / 2) max |dc/dq_i|
    multilinear:         |c - L c|     <= sum_i (h_i^2 / 8) max |d^2 c / dq_i^2|

and a joint dropped at its reference value moves c by at most the sum over the terms that
depend on it of |A_a| max |phi(q_j) - phi(reference)| over its range (a 1-D maximum,
bounded by dense evaluation plus the slope's worst rise between points). Pruning and freezing are bounded against the interpolant (node
values: reduce.prune), which the interpolant cannot leave for these two modes. Weighted by
the worst velocity and acceleration products, the sum is a per-joint torque bound over the
ranges and the state bounds. Catmull-Rom (cubic) overshoots the node values; it gets no
certified bound here.
"""

from __future__ import annotations

import numpy as np

from .reduce import coefficient_weights, reference_values
from .spectral import Basis, exact_fit, multi_indices

MODES = ("nearest", "linear")


def derivative_factor(basis: Basis, order: int) -> np.ndarray:
    """(size,) bound of |d^order phi_k / dq^order| over the axis for each basis function."""
    if basis.kind == "trig":
        k = np.array([0] + [m for m in range(1, basis.degree + 1) for _ in (0, 1)], dtype=float)
        return k**order
    k = np.arange(basis.size, dtype=float)
    scale = 2.0 / (basis.upper - basis.lower)  # du/dq
    first = k**2
    second = k**2 * (k**2 - 1) / 3.0
    return (first if order == 1 else second) * scale**order


def held_change(basis: Basis, joint, reference: float, samples: int = 4096) -> np.ndarray:
    """(size,) bound of |phi_k(x) - phi_k(reference)| over the joint's range: the largest value
    at `samples` evenly spaced points, plus the most a function of slope <= max|phi_k'| can
    rise between neighbours (half a spacing)."""
    x = np.linspace(joint.lower, joint.upper, samples)
    spacing = (joint.upper - joint.lower) / (samples - 1)
    change = np.abs(basis.values(x) - basis.values(np.array([reference]))).max(axis=0)
    return change + derivative_factor(basis, 1) * spacing / 2


def expansion(dyn, robot, joints: list[int]):
    """(bases, alpha, coef) of every coefficient over `joints` (others at their reference)."""
    reference = reference_values(robot)
    weights = coefficient_weights(robot)
    peak = np.abs(dyn.evaluate(reference[None, :])).max() + 1e-300
    bases, coef = exact_fit(dyn, robot, joints, reference, weights, np.full(robot.dof, 1e-9 * peak), seed=0,
                            chains=False)
    return bases, multi_indices(bases), coef


def robot_expansion(dyn, robot):
    """The expansion over every joint the dynamics may depend on, or None where there is none."""
    from .errors import OptionError
    from .reduce import structural_independence

    joints = [j for j in range(robot.dof) if j not in structural_independence(robot)]
    try:
        return expansion(dyn, robot, joints)
    except OptionError:
        return None


def derived_effects(found, robot, effects):
    """`effects` with effect[j, i] replaced by the derived bound of holding joint j at its
    reference over its whole range (0 for structurally independent joints); unchanged (sampled)
    where there is no expansion."""
    from dataclasses import replace

    if found is None:
        return effects
    bases, alpha, coef = found
    weights = coefficient_weights(robot)
    reference = reference_values(robot)
    effect = np.zeros((robot.dof, robot.dof))
    for a, basis in enumerate(bases):
        change = held_change(basis, robot.joints[basis.joint], float(reference[basis.joint]))
        effect[basis.joint] = (change[alpha[:, a]][:, None] * np.abs(coef)).sum(axis=0) @ weights
    return replace(effects, effect=effect, derived=True)


def certify(table, dyn, robot, found=None) -> dict[str, np.ndarray]:
    """Per interpolation mode ("nearest", "linear"), the (n,) certified torque error bound
    [N·m or N] of `table` over the joint ranges and state bounds; {} where no exact expansion
    is available (too many joints, or dynamics beyond the bases). `found`: robot_expansion's."""
    found = robot_expansion(dyn, robot) if found is None else found
    if found is None:
        return {}
    bases, alpha, coef = found
    weights = coefficient_weights(robot)  # (K, n)
    magnitude = np.abs(coef)  # (A, K)
    axis_of = {b.joint: a for a, b in enumerate(bases)}
    steps = {ax.joint: ax.step for ax in table.grid.axes}
    per_coefficient = {mode: np.zeros(coef.shape[1]) for mode in MODES}
    for joint, a in axis_of.items():
        basis = bases[a]
        if joint not in steps:  # dropped: held at its reference value
            change = held_change(basis, robot.joints[joint], float(reference_values(robot)[joint]))
            moved = (change[alpha[:, a]][:, None] * magnitude).sum(axis=0)
            for mode in MODES:
                per_coefficient[mode] += moved
            continue
        h = steps[joint]
        first = (derivative_factor(basis, 1)[alpha[:, a]][:, None] * magnitude).sum(axis=0)
        second = (derivative_factor(basis, 2)[alpha[:, a]][:, None] * magnitude).sum(axis=0)
        per_coefficient["nearest"] += 0.5 * h * first
        per_coefficient["linear"] += h * h / 8.0 * second
    # the stored numbers' rounding (float32 or float64) and float64 evaluation, on |c| <= sum |A|
    unit = float(np.finfo(table.data.dtype).eps) / 2 + 64 * 2.0**-53
    rounding = unit * magnitude.sum(axis=0)
    reduction = table.cost.sum(axis=0)  # pruning and freezing, against the interpolant
    return {mode: (per_coefficient[mode] + rounding) @ weights + reduction for mode in MODES}


def sections_needed(dyn, robot, target: np.ndarray) -> dict[str, int] | None:
    """Per mode, the fewest sections per joint M (the memo's m, the same on every tabulated axis)
    at which the interpolation part of the certified bound alone meets `target` (n,) [N·m or N]:
    it falls as 1/M (nearest) and 1/M^2 (linear). None without an exact expansion."""
    from .errors import OptionError
    from .reduce import structural_independence

    joints = [j for j in range(robot.dof) if j not in structural_independence(robot)]
    try:
        bases, alpha, coef = expansion(dyn, robot, joints)
    except OptionError:
        return None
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

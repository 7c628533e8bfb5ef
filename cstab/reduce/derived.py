"""Joint effects derived from the coefficients' exact expansion: the most holding a joint at its
reference value can change each torque over the joint's whole range (model.expansion), not
the largest change seen at samples."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import ModelError
from ..model.expansion import exact_fit, held_change, multi_indices
from .economies import coefficient_weights, reference_values, structural_independence


def expansion(dyn, robot, joints: list[int]):
    """(bases, alpha, coef, zeroed) of every coefficient over `joints` (others at their reference);
    zeroed (K,) bounds what the expansion leaves out of each coefficient (exact_fit)."""
    reference = reference_values(robot)
    weights = coefficient_weights(robot)
    peak = np.abs(dyn.evaluate(reference[None, :])).max() + 1e-300
    bases, coef, zeroed = exact_fit(dyn, robot, joints, reference, weights, np.full(robot.dof, 1e-9 * peak), seed=0,
                                    chains=False)
    return bases, multi_indices(bases), coef, zeroed


def robot_expansion(dyn, robot):
    """The expansion over every joint the dynamics may depend on, or None where there is none."""
    joints = [j for j in range(robot.dof) if j not in structural_independence(robot)]
    try:
        return expansion(dyn, robot, joints)
    except ModelError:
        return None


def derived_effects(found, robot, effects):
    """`effects` with effect[j, i] replaced by the derived bound of holding joint j at its
    reference over its whole range (0 for structurally independent joints); unchanged (sampled)
    where there is no expansion."""
    if found is None:
        return effects
    bases, alpha, coef, zeroed = found
    weights = coefficient_weights(robot)
    reference = reference_values(robot)
    effect = np.zeros((robot.dof, robot.dof))
    for a, basis in enumerate(bases):
        change = held_change(basis, robot.joints[basis.joint], float(reference[basis.joint]))
        moved = (change[alpha[:, a]][:, None] * np.abs(coef)).sum(axis=0) + 2 * zeroed  # what the fit left out too
        effect[basis.joint] = moved @ weights
    return replace(effects, effect=effect, derived=True)

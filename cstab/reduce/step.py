"""The reduction step every builder shares: dynamics -> joint effects -> target -> dropped joints.

A grid table (forms/grid/build.py), a plan (forms/plan/compile.py) and a computed form (forms/computed/compile.py) all start from
the same facts about the robot: its Pinocchio dynamics, how much each joint's motion can move
each torque (derived from the exact expansion where there is one), the per-joint target or
budget [N·m or N] of the Target (`--tolerance` or `--max-error`, target.py), and the joints whose effect fits
a share of it and so are dropped, held at their reference value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.dynamics import Dynamics
from ..model.robots import Robot
from .derived import derived_effects, robot_expansion
from .economies import (
    DroppedJoint,
    JointEffects,
    choose_dropped,
    joint_effects,
    reference_values,
    structural_drops,
    structural_independence,
)
from .target import Target


@dataclass(frozen=True)
class Reduction:
    """What a builder knows before it builds: the shared prefix of every form."""

    dyn: Dynamics
    expansion: object  # derived.robot_expansion(): each coefficient's exact expansion, or None
    effects: JointEffects
    target: np.ndarray  # (n,) [N·m or N]
    dropped: tuple[DroppedJoint, ...]
    reference: np.ndarray  # (n,) value a dropped joint is held at [rad or m]

    @property
    def left(self) -> np.ndarray:
        """(n,) what the target leaves once the dropped joints are paid for [N·m or N]."""
        return self.target - sum((d.bound for d in self.dropped), np.zeros(len(self.target)))


def reduce_robot(robot: Robot, target: Target, drop_share: float | None = 1.0,
                 threads: int | None = None) -> Reduction:
    """The reduction of `robot` for `target` (a --tolerance or --max-error, target.py): joints whose derived effect fits `drop_share` of the target are dropped. With drop_share
    None only the structurally independent joints are, exactly (a computed form holds them at
    their reference and needs no expansion)."""
    dyn = Dynamics(robot, threads=threads)
    if drop_share is None:
        effects = joint_effects(dyn, robot)
        per_joint = target.per_joint(robot, needed(robot, effects, threads))
        return Reduction(dyn, None, effects, per_joint, structural_drops(robot), reference_values(robot))
    expansion = robot_expansion(dyn, robot)
    effects = derived_effects(expansion, robot, joint_effects(dyn, robot))
    per_joint = target.per_joint(robot, effects.peak)
    dropped = choose_dropped(robot, effects, structural_independence(robot), drop_share * per_joint)
    return Reduction(dyn, expansion, effects, per_joint, tuple(dropped), reference_values(robot))


def needed(robot: Robot, effects: JointEffects, threads: int | None = None) -> np.ndarray:
    """(n,) the torque each joint needs [N·m or N], the base of a percentage target: its largest
    over the state bounds at the sampled configurations, and for a robot carrying a payload
    (build --payload) the largest of that and the same with the box's largest mass at R from
    LINK's origin along each of LINK's axes: a percentage is of the work the arm is built for."""
    if robot.payload is None:
        return effects.peak
    from dataclasses import replace

    from ..model.payload import Payload, attached

    spec, peak = robot.payload, effects.peak
    for axis in np.eye(3):
        loaded = replace(robot, model=attached(robot, spec, Payload(spec.max_mass, tuple(spec.radius * axis))))
        peak = np.maximum(peak, joint_effects(Dynamics(loaded, threads=threads), loaded).peak)
    return peak

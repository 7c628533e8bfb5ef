"""The reduction step every builder shares: dynamics -> joint effects -> target -> dropped joints.

A grid table (forms/grid/build.py), a plan (forms/plan/compile.py) and a computed form (forms/computed/compile.py) all start from
the same facts about the robot: its Pinocchio dynamics, how much each joint's motion can move
each torque (derived from the exact expansion where there is one), the per-joint target or
budget [N·m or N] parsed from `--tolerance` or `--max-error`, and the joints whose effect fits
a share of it and so are dropped, held at their reference value.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..errors import OptionError
from ..model import per_joint
from ..model.dynamics import Dynamics
from ..model.memo import once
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
from .stages import stage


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


def reduce_robot(robot: Robot, spec: str, option: str, drop_share: float | None = 1.0,
                 threads: int | None = None, before_expansion=None) -> Reduction:
    """The reduction of `robot` for the target `spec` of `option` (--tolerance or --max-error):
    joints whose derived effect fits `drop_share` of the target are dropped. With drop_share
    None only the structurally independent joints are, exactly (a computed form holds them at
    their reference and needs no expansion). `before_expansion(sampled effects, target)` runs
    before the exact expansion is computed (a plan that cannot win refuses there). The sampled
    effects and the expansion are computed once per robot (memo.py): every form shares them."""
    dyn = Dynamics(robot, threads=threads)
    sampled = sampled_effects(dyn, robot)
    if drop_share is None:
        target = parse_tolerance(spec, robot, needed(robot, sampled, threads), option, of_needed=True)
        return Reduction(dyn, None, sampled, target, structural_drops(robot), reference_values(robot))
    if before_expansion is not None:
        before_expansion(sampled, parse_tolerance(spec, robot, sampled.peak, option, of_needed=True))
    expansion = robot_expansion(dyn, robot)
    effects = derived_effects(expansion, robot, sampled)
    target = parse_tolerance(spec, robot, effects.peak, option, of_needed=True)
    dropped = choose_dropped(robot, effects, structural_independence(robot), drop_share * target)
    return Reduction(dyn, expansion, effects, target, tuple(dropped), reference_values(robot))


def sampled_effects(dyn: Dynamics, robot: Robot) -> JointEffects:
    """economies.joint_effects of `robot`, computed once per robot (a stage of its own)."""
    def make() -> JointEffects:
        with stage(f"{robot.name}: joint effects at sampled configurations", robot.dof):
            return joint_effects(dyn, robot)

    return once(robot, "joint_effects", make)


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
        peak = np.maximum(peak, sampled_effects(Dynamics(loaded, threads=threads), loaded).peak)
    return peak


def spec_text(spec) -> str:
    """A target or tolerance as given; a per-joint array (a payload's point form) as its numbers."""
    if isinstance(spec, np.ndarray):
        return ",".join(f"{x:.6g}" for x in spec)
    return str(spec)


def parse_tolerance(spec: str, robot: Robot, peak: np.ndarray, option: str = "--tolerance",
                    of_needed: bool = False) -> np.ndarray:
    """Per-joint tolerance [N·m or N] from `0.01` (absolute) or `0.1%` (of effort limit).

    With `of_needed` (--max-error), a percentage is of the smaller of the effort limit and the
    torque the joint needs: `peak`, its largest torque over the state bounds at the sampled
    configurations. A limit far above the need (so100's 35 N·m on joints that need 0.3-1.5)
    would otherwise allow errors larger than the torques themselves. An array `spec` (a
    payload's point forms, forms/payload.py) is the per-joint tolerance itself."""
    if isinstance(spec, np.ndarray):
        return np.array(spec, dtype=float)
    text = str(spec).strip()
    match = re.fullmatch(r"([^%]+)%", text)
    value = per_joint.to_float(match.group(1) if match else text, option)
    if value < 0:
        raise OptionError(f"{option} {spec}: must be zero or positive")
    if not match:
        return np.full(robot.dof, value)
    if value > 100:
        raise OptionError(f"{option} {spec}: above 100% of a limit allows errors larger than the limit itself; "
                          "give at most 100%")
    scale = np.array(
        [j.effort if j.effort else max(float(p), 1e-12) for j, p in zip(robot.joints, peak)]
    )
    if of_needed:
        scale = np.minimum(scale, np.maximum(peak, 1e-12))
    return value / 100.0 * scale



"""An error target (or budget) per joint, as a value: N·m (or N) on every joint, per-joint values, or a
percentage of each joint's effort limit, or of the torque it needs where that is smaller.

`--max-error` and `--tolerance` are parsed into a Target once, where the text is read (cli/); the
library takes the value and never reads target text. A target of 0 is exact: nothing is pruned
or dropped by measure, and the only error left is the chosen real type's rounding (a form's
header bound says how much); `0`, `0.0` and `0%` are the same target, printed `0`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..errors import TargetError

MAX_PERCENT = 100.0  # a share above the limit itself allows errors larger than the limit


@dataclass(frozen=True)
class Target:
    """`value` [N·m or N] on every joint (a number) or per joint (a tuple), or with `percent` a
    share [%] of each joint's effort limit or need; `text` is how it prints (as written, 0 as `0`)."""

    value: float | tuple[float, ...]
    percent: bool = False
    text: str = ""

    @classmethod
    def parse(cls, text: str, quantity: str = "max_error") -> Target:
        """`0.01` (N·m or N on every joint) or `0.1%`; refuses what is not a number, negative or above
        100%, naming `quantity` (the API's name of the value: max_error, tolerance)."""
        raw = str(text).strip()
        match = re.fullmatch(r"([^%]+)%", raw)
        number = match.group(1) if match else raw
        try:
            value = float(number)
        except ValueError:
            raise TargetError(f": {number!r} is not a number", quantity, text) from None
        if not math.isfinite(value):
            raise TargetError(f": {number!r} is not a finite number", quantity, text)
        if value < 0:
            raise TargetError(f" {text}: must be zero or positive (0 is exact up to the real type's rounding)",
                              quantity, text)
        if match and value > MAX_PERCENT:
            raise TargetError(f" {text}: above 100% of a limit allows errors larger than the limit itself; "
                              "give at most 100%", quantity, text)
        return cls(value, bool(match), "0" if value == 0 else raw)

    @classmethod
    def absolute(cls, value) -> Target:
        """`value` [N·m or N]: a number for every joint, or an array of one per joint."""
        if np.ndim(value) == 0:
            number = float(value)
            return cls(number, False, "0" if number == 0 else f"{number:g}")
        values = tuple(float(x) for x in np.asarray(value, dtype=float).ravel())
        return cls(values, False, ",".join(f"{x:.6g}" for x in values))

    @classmethod
    def share(cls, percent: float) -> Target:
        """`percent` [%] of each joint's effort limit, or of its need where smaller."""
        return cls(float(percent), True, "0" if percent == 0 else f"{percent:g}%")

    @property
    def is_zero(self) -> bool:
        """Exact: every joint's target is 0."""
        return not np.any(np.asarray(self.value, dtype=float))

    def scaled(self, share: float) -> Target:
        """This target times `share`, of the same kind (a percentage stays a percentage)."""
        if isinstance(self.value, tuple):
            return Target.absolute(np.asarray(self.value) * share)
        value = self.value * share
        return Target(value, self.percent, "0" if value == 0 else f"{value:.6g}" + ("%" if self.percent else ""))

    def per_joint(self, robot, need: np.ndarray) -> np.ndarray:
        """(n,) the target [N·m or N] of each of `robot`'s joints. A percentage is of the smaller of
        the joint's effort limit and `need` (n,), the torque it needs [N·m or N] (its largest over
        the state bounds): a limit far above the need (so100's 35 N·m on joints that need 0.3-1.5)
        would otherwise allow errors larger than the torques themselves; a joint without a limit
        takes its need."""
        if isinstance(self.value, tuple):
            if len(self.value) != robot.dof:
                raise TargetError(f" {self.text}: {len(self.value)} values for {robot.dof} joints", "max_error",
                                  self.text)
            return np.array(self.value, dtype=float)
        if not self.percent:
            return np.full(robot.dof, float(self.value))
        need = np.asarray(need, dtype=float)
        scale = np.array([j.effort if j.effort else max(float(p), 1e-12) for j, p in zip(robot.joints, need)])
        return self.value / 100.0 * np.minimum(scale, np.maximum(need, 1e-12))

    def __str__(self) -> str:
        return self.text


EXACT = Target(0.0, False, "0")

"""The Computation: figure 7's full calculation as a form, RNEA specialised to one robot, and torque()."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .program import Program
from .reduce import DroppedJoint
from .robots import Joint
from .symbolic import inputs
from .table import CoefficientTable

CHUNK = 8192
UNIT_ROUNDOFF = {"float": 2.0**-24, "double": 2.0**-53}
SINCOS_ULPS = 4  # |error| of the header's own sin and cos, in units of roundoff, |q| within the documented range


@dataclass(repr=False)
class Computation(CoefficientTable):
    """Inverse dynamics computed, not looked up: a straight-line program of + - * over cos q,
    sin q (or q, for prismatic joints), qd and qdd, with inertial parameters pruned to a target.

    Its error is certified, not sampled: `cost` bounds what pruning the parameters costs
    (sensitivity.py) and `rounding[real]` what evaluating it in that number type costs
    (program.rounding_bound), both over every q and the state bounds.
    """

    robot: str
    source: str
    sha256: str
    parameters: dict[str, float]
    locked: dict[str, float]
    gravity: np.ndarray
    joints: tuple[Joint, ...]
    program: Program
    frames: str  # the body frames the program computes in: "pinocchio" or "dh" (frames.py)
    offsets: np.ndarray  # (n,) [rad] joint i's frame turns by q_i + offsets[i]
    inertial: np.ndarray  # (n, 10) dynamic parameters in those frames, before regrouping (pruned ones are 0)
    pruned: np.ndarray  # (n, 10) bool: parameters set to zero within the target
    pruning_cost: np.ndarray  # (n,) worst torque error per joint of the pruning [N·m or N]
    rounding: dict[str, np.ndarray]  # real type -> (n,) worst rounding error per joint [N·m or N]
    dropped: tuple[DroppedJoint, ...]  # joints the dynamics cannot depend on, held at 0 (exactly)
    reference: np.ndarray  # (n,) value dropped joints are held at [rad or m]
    tolerance: np.ndarray  # (n,) the error target [N·m or N]
    tolerance_spec: str
    measured: dict[str, list[float]]  # max |error| per joint against rnea, seeded and held-out states
    cstab_version: str

    kind = "compute"

    @property
    def cost(self) -> np.ndarray:
        """(1, n): the form's error apart from dropped joints, for the shared error_bound."""
        return (self.pruning_cost + self.rounding["double"])[None, :]

    def certified_error(self, real: str = "double") -> np.ndarray:
        """(n,) worst-case torque error per joint [N·m or N] of an evaluation in `real`."""
        return self.pruning_cost + self.rounding[real]

    @property
    def counts(self) -> dict[str, int]:
        return self.program.counts()

    @property
    def bytes(self) -> int:
        """Numbers the program holds: its distinct constants, as float64."""
        return int(self.program.constants.size * 8)

    def torque(self, q, qd, qdd, interp: str | None = None, real: str = "double") -> np.ndarray:
        """Torques [N·m or N] at states (n,) or (N, n); there is no interpolation (`interp` is ignored).
        real="float" rounds every operation to float32, as a float C header computes."""
        single = np.ndim(q) == 1
        q, qd, qdd = self._checked(q, qd, qdd)
        q = np.where(self._held, self.reference, q)
        dtype = np.float32 if real == "float" else np.float64
        out = np.empty_like(q)
        for s in range(0, q.shape[0], CHUNK):
            e = s + CHUNK
            x = inputs(self, self.offsets, q[s:e], qd[s:e], qdd[s:e])
            out[s:e] = self.program.evaluate(x.astype(dtype), dtype=dtype)
        return out[0] if single else out

    @property
    def _held(self) -> np.ndarray:
        held = np.zeros(self.dof, dtype=bool)
        held[[d.joint for d in self.dropped]] = True
        return held

"""Frame kinematics of the computed form: a frame's pose, world-aligned Jacobian and J̇ q̇, certified.

libfranka's `Model` gives pose, zeroJacobian and bodyJacobian beside mass, coriolis and gravity;
this layer gives a frame's pose (4x4, row-major, base frame), its Jacobian in world-aligned axes
at its origin (rows vx vy vz wx wy wz: Pinocchio's LOCAL_WORLD_ALIGNED) and J̇ q̇ (its classical
acceleration at q̈ = 0 [m/s², rad/s²]) as straight-line programs of the same inputs as the
dynamics parts, exact (nothing pruned), with a derived bound per output in float, double and
fixed32.

placement.py where a Pinocchio frame sits on its body; chain.py the kinematics written once over
an arithmetic, on model/recursion.py's forward pass; expressions.py their CasADi arithmetic and
programs; bounds.py their rounding bounds (balls, the flat running error, fixed32 plans);
build.py `compile_kinematics` and `Kinematics`; evaluate.py their evaluation from Python.
"""

from __future__ import annotations

from .build import (
    NONE,
    FrameKinematics,
    Kinematics,
    compile_kinematics,
    kinematics_for,
    requested,
)
from .evaluate import evaluate
from .expressions import PARTS
from .placement import Frame, tip_frame

__all__ = ["NONE", "PARTS", "Frame", "FrameKinematics", "Kinematics", "compile_kinematics", "evaluate", "kinematics_for",
           "requested", "tip_frame"]

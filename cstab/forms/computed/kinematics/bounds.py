"""Derived rounding bounds of the kinematics programs: float and double by balls and the flat running error, fixed32.

The programs are exact (nothing is pruned), so what a header adds is the rounding of its real
type and how far the programs' snapped numbers lie from Pinocchio's model. Per output, as the
dynamics parts' torque is bounded (compile.rounding_errors), the smaller of two derived bounds:

- the vector-norm bound: chain.py's kinematics in `Balls` (rounding.py: a vector a ball (N, E),
  a rotation the Frobenius error rho of its computed entries) with composing two rotations,
  computed entries Ã, B̃ off by rho_a, rho_b:
  rho' = rho_a (1 + rho_b) + rho_b + gamma_3 (sqrt3 + rho_a)(sqrt3 + rho_b)
  (|Ã B̃ - A B|_F <= rho_a |B̃|_2 + |A|_2 rho_b; a dot product of 3 terms, |Ã|_F <= sqrt3 + rho_a).
  An entry of a rotation is off by at most rho, a component of a vector by at most E;
- the flat running error bound of the program itself (program.rounding_bound over the input box:
  cos and sin, |qd| within the velocity bounds), plus the model's own error: the same balls in
  float64 (the snapped placements, SNAP; constants folded while the expressions were built) and
  the flat bound of the program in float64, which together bound the exact program's distance
  from the model.

The inputs are off as the header computes them (compile.input_errors: the header's sincos, the
periodic joints' wrap). Units per output: rotation entries [1], positions [m], Jacobian entries
[m/s or rad/s per rad/s or m/s of the joint], J̇ q̇ [m/s², rad/s²]. A Jacobian row's measure is
the sum of its entries' bounds, what |J qd| can be off by per unit |qd_j| <= 1 (the mass
matrix's row measure). fixed32: fixed.plan's quantization bound of the program (exact against
the exact program) plus the double bound, which holds the model's error.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from ..compile import input_errors
from ..computation import UNIT_ROUNDOFF
from ..fixed import Fixed, formats, inputs_of, plan
from ..frames import EPS, Frames
from ..program import Program
from ..program import rounding_bound as flat_bound
from ..rounding import ROOT3, Ball, Balls, Rounding
from ..symbolic import input_box
from . import chain


class Unturned(float):
    """A frame's rotation the program leaves out (snapped to the identity), the model's this far
    from it (Frobenius): composing with it multiplies nothing, |Ã - A R|_F <= rho_a + |A (I - R)|_F
    = rho_a + this (A orthonormal)."""


class KinematicBalls(Balls):
    """rounding.Balls with rotations composed and frames placed (the module's docstring)."""

    def compose(self, a, b):
        if isinstance(b, Unturned):
            return a + float(b)
        return a * (1.0 + b) + b + self.r.g3 * (ROOT3 + a) * (ROOT3 + b)

    def frame_placement(self, frame) -> tuple:
        unturned = np.array_equal(frame.rotation, np.eye(3))
        rotation = Unturned(frame.rotation_error) if unturned else self.r.placement_rho(frame.rotation_error)
        return rotation, self.r.constant(frame.translation, frame.translation_error)

    def inner_translation(self, i: int):
        """p_p in body i's placement axes (frames.Link.inner: its error against the model's R^T p), or None."""
        link = self.links[i]
        return None if link.inner is None else self.r.constant(link.inner, link.inner_error)


def _errors(ball: Ball | None) -> list[float]:
    return [0.0] * 3 if ball is None else [ball.e] * 3


def ball_bounds(robot, chosen: Frames, frame, unit: float, constants_rounded: bool,
                trig_errors: np.ndarray, turn: str) -> dict[str, np.ndarray]:
    """Part -> (outputs,) vector-norm bound of each output of expressions.py's programs of `frame`
    (J̇ q̇ turned into world axes as `turn` says, as its program is), evaluated with unit roundoff
    `unit`, cos and sin of joint i off by trig_errors[i]."""
    r = Rounding(unit, constants_rounded)
    n = robot.dof
    ar = KinematicBalls(robot, chosen, chosen.parameters, {}, r, trig_errors, velocity=False, acceleration=False,
                        gravity=False)
    _, poses = chain.run(ar)
    rho, origin = chain.frame_pose(ar, poses, frame)
    rho = 0.0 if rho is None else rho
    pose = np.array([rho] * 3 + [origin.e] + [rho] * 3 + [origin.e] + [rho] * 3 + [origin.e] + [0.0] * 4)
    jac = np.zeros((6, n))
    if frame.body >= 0:
        for j, (linear, angular) in chain.frame_jacobian(ar, poses, frame, origin).items():
            jac[:, j] = _errors(linear) + _errors(angular)
    ar = KinematicBalls(robot, chosen, chosen.parameters, {}, r, trig_errors, velocity=True, acceleration=False,
                        gravity=False)
    bias = chain.frame_bias(ar, list(chain.forward(ar)), frame, turn)
    dot = np.zeros(6) if bias is None else np.array(_errors(bias[0]) + _errors(bias[1]))
    return {"pose": pose, "jacobian": jac.ravel(), "jacobian_dot_qd": dot}


def model_error(robot, chosen: Frames, frame, programs: dict[str, Program], turn: str) -> dict[str, np.ndarray]:
    """Part -> (outputs,) bound of how far each exact program lies from Pinocchio's model: the
    program in float64 is within the float64 balls of the model (snapping included) and within
    the flat float64 bound of the exact program."""
    balls = ball_bounds(robot, chosen, frame, EPS, False, np.zeros(robot.dof), turn)
    bounds, _ = input_box(robot, chosen.offsets)
    zero = np.zeros(len(bounds))
    return {part: balls[part] + flat_bound(prog, bounds, zero, EPS, False) for part, prog in programs.items()}


def rounding(robot, chosen: Frames, frame, programs: dict[str, Program],
             turn: str) -> dict[str, dict[str, np.ndarray]]:
    """Part -> real ("float", "double") -> (outputs,) derived bound of |header's output - model's|:
    the smaller of the vector-norm bound and the flat bound plus the model's error (`turn`: how the
    J̇ q̇ program turns into world axes, expressions.programs)."""
    bounds, angle = input_box(robot, chosen.offsets)
    model = model_error(robot, chosen, frame, programs, turn)
    out: dict[str, dict[str, np.ndarray]] = {part: {} for part in programs}
    for real, unit in UNIT_ROUNDOFF.items():
        errors = input_errors(robot, chosen.offsets, real, len(angle))
        balls = ball_bounds(robot, chosen, frame, unit, real == "float", errors[0 : 2 * robot.dof : 2], turn)
        for part, prog in programs.items():
            flat = flat_bound(prog, bounds, errors, unit, constants_rounded=real == "float") + model[part]
            out[part][real] = np.minimum(flat, balls[part])
    return out


def chain_of(robot, chosen: Frames) -> SimpleNamespace:
    """What fixed.formats and fixed.inputs_of read of a form: the joints, their count, the offsets."""
    return SimpleNamespace(joints=robot.joints, dof=robot.dof, offsets=chosen.offsets)


def fixed_plans(robot, chosen: Frames, programs: dict[str, Program]) -> dict[str, Fixed]:
    """Part -> fixed.plan of its program: the dynamics header's binary points of q, qd (fixed.formats),
    its integer sincos, every value's own binary point from its bound over the input box."""
    form = chain_of(robot, chosen)
    fmt = formats(form)
    bounds, _ = input_box(robot, chosen.offsets)
    frac, error = inputs_of(form, fmt)
    return {part: plan(prog, bounds, frac, error) for part, prog in programs.items()}


def row_measure(part: str, n: int, per_output: np.ndarray) -> np.ndarray:
    """The part's per-row measure: the pose's 16 entries as they are; a Jacobian row the sum of
    its n entries' bounds; J̇ q̇'s 6 entries."""
    return np.asarray(per_output).reshape(6, n).sum(axis=1) if part == "jacobian" else np.asarray(per_output)

"""A frame's pose, Jacobian and J̇ q̇ as CasADi expressions, and their straight-line programs.

The chain's `Symbolic` arithmetic (symbolic.py: SX entries, constants folded as they are built)
with one more operation, composing two rotations, runs chain.py's kinematics. The expressions
take the dynamics programs' input vector (symbolic.inputs: cos and sin of q + offset, or a
prismatic q, then qd, then qdd, which none of them reads), so one header's sincos serves every
part, and become programs as the dynamics parts' do (`casadi.cse`, then program.from_casadi).
No joint is held: a joint the dynamics cannot depend on still moves the frame.

Outputs, row-major: "pose" the 16 entries of the 4x4 homogeneous transform in the base frame
(rotation [1], position [m], then 0 0 0 1 exactly); "jacobian" the 6 x n world-aligned
Jacobian, rows vx vy vz [m/s per unit rate] and wx wy wz [rad/s per unit rate]; and
"jacobian_dot_qd" the 6 entries of J̇ q̇ [m/s², rad/s²] at qd.
"""

from __future__ import annotations

import numpy as np

from ...parts import FRAME_PARTS
from ..frames import Frames
from ..program import Program, from_casadi
from ..symbolic import Symbolic, _column, _sum, constant_matrix, mul
from . import chain

PARTS = tuple(FRAME_PARTS)  # the header functions' names, cstab_<name>_<part> (forms/parts.py)


class Kinematic(Symbolic):
    """symbolic.Symbolic with rotations composed (A B, entries folded) and frames placed."""

    def compose(self, a, b):
        return [[_sum(mul(a[r][k], b[k][c]) for k in range(3)) for c in range(3)] for r in range(3)]

    def frame_placement(self, frame) -> tuple:
        unturned = np.array_equal(frame.rotation, np.eye(3))
        return (None if unturned else constant_matrix(frame.rotation)), [float(t) for t in frame.translation]

    def inner_translation(self, i: int):
        """p_p in body i's placement axes (frames.Link.inner), or None where the parent's are kept."""
        inner = self.links[i].inner
        return None if inner is None else [float(t) for t in inner]


def _identity(rotation):
    return constant_matrix(np.eye(3)) if rotation is None else rotation


def pose_entries(rotation, origin) -> list:
    """The 16 entries of the homogeneous transform (R or None, p), row-major."""
    rotation = _identity(rotation)
    return [*rotation[0], origin[0], *rotation[1], origin[1], *rotation[2], origin[2], 0.0, 0.0, 0.0, 1.0]


def jacobian_entries(columns: dict[int, tuple], n: int) -> list:
    """The 6 x n entries, row-major, of Jacobian columns (chain.frame_jacobian)."""
    full = []
    for j in range(n):
        linear, angular = columns.get(j, ([0.0] * 3, [0.0] * 3))
        full.append([*linear, *(angular if angular is not None else [0.0] * 3)])
    return [full[j][row] for row in range(6) for j in range(n)]


def expressions(robot, chosen: Frames, frame, parts=PARTS, turn: str = "chained") -> tuple:
    """(x, part -> SX column) of one frame (placement.Frame): pose, Jacobian and J̇ q̇ in the
    chosen frames, each from chain.py's kinematics in `Kinematic` (J̇ q̇ turned into world axes as
    `turn` says: chain.TURNS)."""
    out = {}
    x = None
    if "pose" in parts or "jacobian" in parts:
        ar = Kinematic(robot, chosen, chosen.parameters, velocity=False, acceleration=False, gravity=False)
        x = ar.x
        _, poses = chain.run(ar)
        rotation, origin = chain.frame_pose(ar, poses, frame)
        if "pose" in parts:
            out["pose"] = _column(pose_entries(rotation, origin))
        if "jacobian" in parts:
            columns = chain.frame_jacobian(ar, poses, frame, origin) if frame.body >= 0 else {}
            out["jacobian"] = _column(jacobian_entries(columns, robot.dof))
    if "jacobian_dot_qd" in parts:
        ar = Kinematic(robot, chosen, chosen.parameters, velocity=True, acceleration=False, gravity=False)
        x = ar.x if x is None else x
        bias = chain.frame_bias(ar, list(chain.forward(ar)), frame, turn)
        # the same input symbols as the pose's: substitute this pass's into one vector
        entries = [0.0] * 6 if bias is None else [*bias[0], *bias[1]]
        column = _column(entries)
        if ar.x is not x:
            import casadi as ca

            column = ca.substitute(column, ar.x, x)
        out["jacobian_dot_qd"] = column
    return x, out


def program(name: str, x, out) -> Program:
    """The straight-line program of an SX column, subexpressions shared (as compile.part_programs)."""
    import casadi as ca

    return from_casadi(ca.Function(name, [x], [ca.cse(ca.densify(out))]))


def programs(robot, chosen: Frames, frame, parts=PARTS) -> tuple[dict[str, Program], str]:
    """(part -> the frame's program (`expressions`), each part its own; how J̇ q̇ is turned into
    world axes): of the two ways (chain.TURNS), the one whose program is shorter."""
    x, out = expressions(robot, chosen, frame, parts)
    progs = {part: program(part, x, out[part]) for part in parts}
    turn = chain.TURNS[1]
    if "jacobian_dot_qd" in parts and frame.body >= 0:
        x2, other = expressions(robot, chosen, frame, ("jacobian_dot_qd",), chain.TURNS[0])
        composed = program("jacobian_dot_qd", x2, other["jacobian_dot_qd"])
        if composed.size < progs["jacobian_dot_qd"].size:
            progs["jacobian_dot_qd"], turn = composed, chain.TURNS[0]
    return progs, turn


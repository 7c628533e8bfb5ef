"""Frame kinematics written once over an arithmetic: pose, Jacobian and J̇ q̇ on the shared forward pass.

As model/recursion.py writes RNEA once, the kinematics of a frame are written here once, on its
`forward` pass, against an `Arithmetic` that also composes rotations (`compose(A, B)` = A B);
the programs' expressions (expressions.py, CasADi) and their rounding bound (bounds.py, balls)
are its two arithmetics, so the bound follows the program's operations step by step.

- World poses, base first: body i's frame sits at (R_p, p_p) in its parent's and then turns by
  R_j (revolute) or slides by t (prismatic), so oR_i = (oR_p R_p) R_j [or oR_p R_p] and
  op_i = op_p + oR_p p_p [or op_p + oR_p (p_p + R_p t)], the base's pose the identity (left out,
  never multiplied).
- A frame at (R_f, p_f) on body b: oR_f = oR_b R_f, op_f = op_b + oR_b p_f [m].
- Its Jacobian in world-aligned axes at its origin (Pinocchio's LOCAL_WORLD_ALIGNED, libfranka's
  zeroJacobian), rows vx vy vz wx wy wz: for each joint j above b, with z_j = oR_j u_j, column j is
  (z_j x (op_f - op_j), z_j) for a revolute joint and (z_j, 0) for a prismatic one (op_j lies on
  the joint's axis: body j's origin); other columns are exactly 0.
- J̇ q̇: `forward` with qdd = 0 and the base at rest gives body b's velocity (v, w [m/s, rad/s])
  and spatial acceleration (a, dw) in its own axes; the frame's classical acceleration is
  a + dw x p_f + w x (v + w x p_f) [m/s²] and its angular one dw [rad/s²], turned into world axes
  by oR_b or joint by joint up the chain, whichever program is shorter (ẍ = J q̈ + J̇ q̇).
"""

from __future__ import annotations

from collections.abc import Iterable

from ....model.recursion import Arithmetic, Body, forward, placed, revolute


def compose(ar: Arithmetic, a, b):
    """A B, where None is the identity (the base's rotation, a frame's unturned placement:
    nothing to multiply)."""
    if a is None:
        return b
    return a if b is None else ar.compose(a, b)


def turned(ar: Arithmetic, rotation, x):
    """R x, where None is the identity."""
    return x if rotation is None else ar.turn(rotation, x)


def world_poses(ar: Arithmetic, bodies: Iterable[Body]) -> list[tuple]:
    """(oR_i or None, op_i [m]) of every body's frame after its joint, in the base frame. A link's
    offset is turned into world axes by its parent's oR_p (p_p), or, where `ar.inner_translation`
    gives it in the placement's own axes (R_p^T p_p: fewer nonzero entries), by oR_p R_p, which
    the rotation needs anyway: a Denavit-Hartenberg link's a x_p + d z_i, two products of a column
    where oR_p (a, -sin(alpha) d, cos(alpha) d) is three."""
    poses: list[tuple] = []
    for body in bodies:
        link = ar.links[body.index]
        parent_rotation, parent_origin = poses[link.parent] if link.parent >= 0 else (None, None)
        placed = compose(ar, parent_rotation, body.rotation)
        rotation = placed if link.prismatic else compose(ar, placed, body.joint)
        inner = ar.inner_translation(body.index) if parent_rotation is not None else None
        if inner is not None:  # in the placement's axes: R_p^T p_p (+ t, the slide, given in them)
            moved = turned(ar, placed, ar.add(inner, body.joint) if link.prismatic else inner)
        else:
            offset = ar.add(body.translation, ar.turn(body.rotation, body.joint)) if link.prismatic \
                else body.translation
            moved = turned(ar, parent_rotation, offset)
        poses.append((rotation, moved if parent_origin is None else ar.add(parent_origin, moved)))
    return poses


def frame_pose(ar: Arithmetic, poses: list[tuple], frame) -> tuple:
    """(oR_f or None, op_f [m]) of a frame (placement.Frame) on its body; on the base its placement.
    `ar.frame_placement(frame)` is (R_f or None where it is the identity, p_f)."""
    rotation, translation = ar.frame_placement(frame)
    if frame.body < 0:
        return rotation, translation
    body_rotation, body_origin = poses[frame.body]
    return compose(ar, body_rotation, rotation), ar.add(body_origin, turned(ar, body_rotation, translation))


def ancestors(links, body: int) -> list[int]:
    """The bodies from `body` up to the base (body first)."""
    out = []
    while body >= 0:
        out.append(body)
        body = links[body].parent
    return out


def frame_jacobian(ar: Arithmetic, poses: list[tuple], frame, origin) -> dict[int, tuple]:
    """Joint j -> column j (linear, angular) of the frame's world-aligned Jacobian, for the joints
    above the frame's body (the others' columns are 0; a prismatic joint's angular part is None):
    `origin` is the frame's op_f."""
    columns = {}
    for j in ancestors(ar.links, frame.body):
        rotation, joint_origin = poses[j]
        z = turned(ar, rotation, ar.axis(j))
        if ar.links[j].prismatic:
            columns[j] = (z, None)
        elif j == frame.body:  # z x (oR_b p_f) = oR_b (u x p_f): a constant turned (0 where p_f lies on the axis)
            columns[j] = (turned(ar, rotation, ar.cross(ar.axis(j), ar.frame_placement(frame)[1])), z)
        else:
            columns[j] = (ar.cross(z, ar.sub(origin, joint_origin)), z)
    return columns


def to_world(ar: Arithmetic, bodies: list[Body], body: int, vectors: list, placed_axes: bool = False) -> list:
    """oR_b x for each x of `vectors` in body b's axes (`placed_axes`: in its placement frame's, the
    joint's turn R_j already in), without composing oR_b: each turned by its joint's rotation
    (revolute), then its placement's, body by body up to the base (oR_b x = oR_p (R_p (R_j x))).
    Two vectors cost two turns a joint, where composing oR_b costs a 3 x 3 product a joint and
    then the two turns."""
    while body >= 0:
        b = bodies[body]
        if not ar.links[body].prismatic and not placed_axes:
            vectors = [ar.turn(b.joint, x) for x in vectors]
        vectors = [turned(ar, b.rotation, x) for x in vectors]
        body, placed_axes = ar.links[body].parent, False
    return vectors


TURNS = ("composed", "chained")  # how J̇ q̇ is turned into world axes: by oR_b composed, or joint by joint


def frame_bias(ar: Arithmetic, bodies: list[Body], frame, turn: str = "chained") -> tuple:
    """(linear [m/s²], angular [rad/s²]) J̇ q̇ of the frame in world axes, from `bodies`: a
    `forward` pass of `ar` with qdd = 0 and no base acceleration; turned by oR_b composed from the
    placements and joints (world_poses), or joint by joint (to_world): which is shorter depends on
    the arm (on how much of oR_b folds away), so expressions.py builds both and keeps the shorter.
    None on the base (exactly 0)."""
    if frame.body < 0:
        return None
    b = frame.body
    body = bodies[b]
    _, r = ar.frame_placement(frame)
    v, w, a, dw = body.v, body.w, body.a, body.dw
    placed_axes = turn != "composed" and not ar.links[b].prismatic
    if placed_axes:  # body b's motion in its placement frame's axes: its joint's R_j^T and to_world's R_j left out
        parent = bodies[ar.links[b].parent] if ar.links[b].parent >= 0 else None
        v, w, a, dw = revolute(ar, b, *placed(ar, b, parent)[2:])
        r = ar.turn(body.joint, r)
    point = ar.add(v, ar.cross(w, r))  # the frame's velocity, in the body's (or placement frame's) axes
    linear = ar.add(ar.add(a, ar.cross(dw, r)), ar.cross(w, point))
    if turn == "composed":
        rotation, _ = world_poses(ar, bodies)[b]
        return turned(ar, rotation, linear), turned(ar, rotation, dw)
    return tuple(to_world(ar, bodies, b, [linear, dw], placed_axes))


def run(ar: Arithmetic) -> tuple[list[Body], list[tuple]]:
    """(bodies, world poses): `forward` and the poses composed from its placements and joints."""
    bodies = list(forward(ar))
    return bodies, world_poses(ar, bodies)

"""Body frames for the computed form: Pinocchio's joint frames, or modified Denavit-Hartenberg ones.

The torques do not depend on which frame each body's quantities are written in, but the
number of operations does: RNEA turns every velocity, acceleration and force through each
joint's placement (R_p, p_p), and a dense R_p costs 9 multiplications where Rx(alpha)
costs 4. In the modified Denavit-Hartenberg convention (Craig) body i's frame has z along
joint i's axis and x along the common normal to its first child's axis, so the placement of
a child is Rx(alpha) Tx(a) Rz(theta + q) Tz(d): the rotation Rz(theta) joins the joint's
own rotation as an angle offset, and R_p = Rx(alpha). cstab builds both and keeps the
shorter program (compile.py). Entries within SNAP of 0 or ±1 are made exact (URDF rotations
such as rpy="1.5708 0 0" print 6e-17 for 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SNAP = 1e-12  # placement entries this close to 0 or ±1 are taken as exact
# The frames' kinematics (pose, J, J̇ q̇: exact programs whose bound is the rounding) snap wider: a URDF's
# quarter turn written to 10 digits leaves ~5e-12 in a rotation, a multiplication and an addition in
# every product it reaches (a third of kinova's pose and Jacobian); the change is carried in the bound
# (Link and Frame errors), a few 1e-12 m on an arm, where a float header's rounding is 1e-7.
KINEMATICS_SNAP = 1e-9
PARAMETERS_PER_BODY = 10  # Pinocchio's dynamic parameters: m, m c (3), I at the frame origin (6)
CONVENTIONS = ("pinocchio", "dh")


@dataclass(frozen=True)
class Link:
    """One body as RNEA sees it: the placement of its frame in its parent's, and its joint."""

    parent: int  # index of the parent body, -1 for the base
    prismatic: bool
    axis: np.ndarray  # (3,) unit joint axis in the body frame
    rotation: np.ndarray  # (3, 3) placement rotation R_p in the parent frame
    translation: np.ndarray  # (3,) placement translation p_p [m]
    offset: float = 0.0  # [rad] the joint turns by q + offset about its axis (revolute only)
    # how far the model's own placement lies from these (snapped) numbers: Frobenius norm of the
    # rotation's change, and norm of the translation's [m] and of the axis's; rounding.model_error
    rotation_error: float = 0.0
    translation_error: float = 0.0
    axis_error: float = 0.0
    # the frames' kinematics only (resnapped): p_p in the placement's own axes, R_p^T p_p [m], where it
    # has fewer nonzero entries (a Denavit-Hartenberg link's (a, 0, d) for (a, -sin(alpha) d, cos(alpha) d)),
    # else None; and how far it lies from the model's R^T p [m] (rounding, snapping, the link's errors)
    inner: np.ndarray | None = None
    inner_error: float = 0.0


@dataclass(frozen=True)
class Frames:
    """A choice of body frames, and the bodies' dynamic parameters (n, 10) written in them."""

    convention: str
    links: tuple[Link, ...]
    parameters: np.ndarray  # m [kg], m c [kg·m], I_o (xx, xy, yy, xz, yz, zz) [kg·m²] about each origin
    joint_frames: tuple = ()  # per body (rotation, translation [m]): its Pinocchio joint frame in this frame

    def payload_map(self, spec) -> np.ndarray:
        """(10, 10) A: the dynamic parameters of a load, given in its LINK's frame (payload.PayloadSpec),
        written in the frame of the body LINK rides on are A @ those parameters (linear, `express`)."""
        rotation, translation = self.joint_frames[spec.joint]
        return snap(express_map(rotation @ spec.rotation, rotation @ spec.translation + translation))

    @property
    def offsets(self) -> np.ndarray:
        return np.array([link.offset for link in self.links])


EPS = 2.0**-53  # unit roundoff of float64, in which the frames are computed


def moved(before, after) -> float:
    """Frobenius (or 2-) norm of a change."""
    return float(np.linalg.norm(np.asarray(after, dtype=float) - np.asarray(before, dtype=float)))


def snap(values, within: float = SNAP) -> np.ndarray:
    """Entries within `within` of 0, 1 or -1 made exact."""
    out = np.array(values, dtype=float)
    for target in (0.0, 1.0, -1.0):
        out[np.abs(out - target) <= within] = target
    return out


def resnapped(frames: Frames, within: float) -> Frames:
    """The same body frames with each link's placement rotation and translation snapped `within`,
    each change added to the link's rotation_error (Frobenius) or translation_error [m], which the
    bounds carry (the axes stay: a unit axis must stay unit); an angle offset within `within` of 0
    made 0 (arctan2's 1e-17 rad: an addition before its sincos), the change in rotation_error
    (|R_p (Rz(o) - I)|_F <= sqrt2 |o| |R_p|_2, taken twice); and the translation in the placement's own axes (`Link.inner`)
    where it has fewer nonzero entries, snapped `within` too, its error
    |fl(R^T p) - R_m^T p_m| <= rho |p| + tau + 16 EPS |p| (R_m, p_m the model's: rho, tau the link's
    errors, R^T p rounded in float64) plus the snapping's change."""
    from dataclasses import replace

    links = []
    for link in frames.links:
        rotation, translation = snap(link.rotation, within), snap(link.translation, within)
        rotation_error = link.rotation_error + moved(link.rotation, rotation)
        translation_error = link.translation_error + moved(link.translation, translation)
        offset = link.offset
        if offset != 0.0 and abs(offset) <= within:
            offset, rotation_error = 0.0, rotation_error + 2.0 * math.sqrt(2.0) * abs(offset)
        computed = rotation.T @ translation
        inner = snap(computed, within)
        length = float(np.linalg.norm(translation))
        inner_error = (rotation_error * length + translation_error + 16 * EPS * length + moved(computed, inner))
        shorter = np.count_nonzero(inner) < np.count_nonzero(translation)
        links.append(replace(link, rotation=rotation, translation=translation, offset=offset,
                             rotation_error=rotation_error, translation_error=translation_error,
                             inner=inner if shorter else None, inner_error=inner_error if shorter else 0.0))
    return replace(frames, links=tuple(links))


def skew(v) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


_INERTIA_INDEX = ((4, 5, 7), (5, 6, 8), (7, 8, 9))  # I_o[r][c] -> parameter index


def to_matrix(p: np.ndarray) -> np.ndarray:
    """6x6 spatial inertia (Pinocchio's order: linear, then angular) of 10 dynamic parameters."""
    h = p[1:4]
    inertia = np.array([[p[_INERTIA_INDEX[r][c]] for c in range(3)] for r in range(3)])
    return np.block([[p[0] * np.eye(3), -skew(h)], [skew(h), inertia]])


def from_matrix(m: np.ndarray) -> np.ndarray:
    """The 10 dynamic parameters of a 6x6 spatial inertia matrix."""
    out = np.zeros(PARAMETERS_PER_BODY)
    out[0] = m[0, 0]
    out[1:4] = (m[5, 1], m[3, 2], m[4, 0])  # skew(h) in the angular-linear block
    for r in range(3):
        for c in range(r, 3):
            out[_INERTIA_INDEX[r][c]] = m[3 + r, 3 + c]
    return out


def express(p: np.ndarray, rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Parameters of an inertia given in frame B, written in frame A, where B sits at
    (rotation, translation) in A: X^-T I X^-1 with X B's motion transform into A."""
    x = np.block([[rotation, skew(translation) @ rotation], [np.zeros((3, 3)), rotation]])
    inverse = np.linalg.inv(x)
    return from_matrix(inverse.T @ to_matrix(p) @ inverse)


def express_map(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """(10, 10) `express` as a matrix (it is linear in the parameters): parameters given in frame B
    -> written in frame A, B at (rotation, translation) in A."""
    return np.column_stack([express(e, rotation, translation) for e in np.eye(PARAMETERS_PER_BODY)])


def _joint_data(robot):
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    out = []
    for idx, joint in enumerate(robot.joints):
        jid = idx + 1
        motion = np.asarray(data.joints[jid].S).reshape(6)
        prismatic = joint.type == "prismatic"
        axis = motion[:3] if prismatic else motion[3:]
        out.append((int(model.parents[jid]) - 1, prismatic, axis / np.linalg.norm(axis), data.oMi[jid],
                    model.jointPlacements[jid], np.asarray(model.inertias[jid].toDynamicParameters())))
    return out


def pinocchio_frames(robot) -> Frames:
    """The joint frames of Pinocchio's model, as the URDF places them."""
    links, params = [], []
    for parent, prismatic, axis, _, placement, p in _joint_data(robot):
        rotation, translation = np.asarray(placement.rotation), np.asarray(placement.translation)
        links.append(Link(parent, prismatic, snap(axis), snap(rotation), snap(translation),
                          rotation_error=moved(rotation, snap(rotation)),
                          translation_error=moved(translation, snap(translation)),
                          axis_error=moved(axis, snap(axis)) + (0.0 if np.count_nonzero(snap(axis)) == 1 else 2 * EPS)))
        params.append(p)
    same = tuple((np.eye(3), np.zeros(3)) for _ in links)
    return Frames("pinocchio", tuple(links), np.array(params), same)


def _closest(o1, d1, o2, d2) -> tuple[np.ndarray, np.ndarray] | None:
    """Closest points of two lines o + t d (unit d), or None where they are parallel."""
    w = o1 - o2
    b = float(d1 @ d2)
    denom = 1.0 - b * b
    if denom < 1e-12:
        return None
    t1 = (b * float(d2 @ w) - float(d1 @ w)) / denom
    t2 = (float(d2 @ w) - b * float(d1 @ w)) / denom
    return o1 + t1 * d1, o2 + t2 * d2


def _unit_perpendicular(v: np.ndarray, z: np.ndarray) -> np.ndarray | None:
    v = v - (v @ z) * z
    norm = np.linalg.norm(v)
    return v / norm if norm > 1e-9 else None


def dh_frames(robot, leaves: dict | None = None) -> Frames:
    """Modified Denavit-Hartenberg frames: z along each joint's axis, x along the common normal
    to the first child's axis (or as close to the parent's x as possible where there is none).
    `leaves` (the frames' kinematics: body -> (rotation, origin [m]) at q = 0, in the world, of a
    frame it carries) turns a body without a child, on a revolute joint, by that frame instead: its x along z x z_f (z_f
    the frame's z), or the frame's x made normal to z where z_f is parallel to z, so that the frame
    sits at Rx(beta) Rz(delta) in it (at the identity where z_f = z: its turn about z taken into
    the joint's angle offset), a 3 x 3 product fewer. (Its origin stays the axis's point nearest
    the parent's: a placement along x alone, which J̇ q̇'s pass moves every vector through.)"""
    data = _joint_data(robot)
    n = len(data)
    lines = [(np.asarray(om.translation), np.asarray(om.rotation) @ axis) for _, _, axis, om, _, _ in data]
    child = [next((c for c in range(n) if data[c][0] == i), None) for i in range(n)]
    poses: list[tuple[np.ndarray, np.ndarray]] = []  # world (rotation, origin) of each new frame at q = 0
    for i in range(n):
        parent = data[i][0]
        parent_rot, parent_origin = poses[parent] if parent >= 0 else (np.eye(3), np.zeros(3))
        point, z = lines[i]
        near = point + ((parent_origin - point) @ z) * z  # on axis i, closest to the parent's origin
        origin, x = near, None
        if child[i] is not None:
            c_point, c_z = lines[child[i]]
            pair = _closest(point, z, c_point, c_z)
            if pair is not None:
                origin = pair[0]
                x = _unit_perpendicular(pair[1] - pair[0], z)
                if x is None:  # the axes intersect
                    x = np.cross(z, c_z) / np.linalg.norm(np.cross(z, c_z))
            else:  # parallel axes: the normal through the point nearest the parent's origin
                x = _unit_perpendicular(c_point - near, z)
        if child[i] is None and leaves and i in leaves and not data[i][1]:  # revolute: the turn about z folds
            frame_rot = np.asarray(leaves[i][0], dtype=float)
            normal = np.cross(z, frame_rot[:, 2])
            if np.linalg.norm(normal) > 1e-9:
                x = normal / np.linalg.norm(normal)
            else:
                x = _unit_perpendicular(frame_rot[:, 0], z)
        if x is None:
            x = _unit_perpendicular(parent_rot[:, 0], z)
        if x is None:
            x = _unit_perpendicular(parent_rot[:, 1], z)
        poses.append((np.column_stack([x, np.cross(z, x), z]), origin))
    links, params, joint_frames = [], [], []
    for i, (parent, prismatic, axis, om, _, p) in enumerate(data):
        parent_rot, parent_origin = poses[parent] if parent >= 0 else (np.eye(3), np.zeros(3))
        rot, origin = poses[i]
        rotation = parent_rot.T @ rot
        translation = parent_rot.T @ (origin - parent_origin)
        offset = 0.0
        alpha = np.arctan2(-rotation[1, 2], rotation[2, 2])
        rx = np.array([[1, 0, 0], [0, np.cos(alpha), -np.sin(alpha)], [0, np.sin(alpha), np.cos(alpha)]])
        rest = rx.T @ rotation  # Rz(theta) where the convention holds
        # Rz(theta) has exact zeros off its xy block: absorbed only where they are zero to SNAP (a
        # looser test on rest[2, 2] alone let a turn of 1e-5 rad about x or y vanish from the model)
        if not prismatic and abs(rotation[0, 2]) <= SNAP and np.all(np.abs(rest[[0, 1, 2, 2], [2, 2, 0, 1]]) <= SNAP):
            offset = float(np.arctan2(rest[1, 0], rest[0, 0]))
            rotation = rx
        # the placement as used (Rx(alpha) and an offset, or snapped) against the one computed, and
        # what computing it in float64 from the model's frames may add: a few rounding errors of each
        # rotation's entries, and of the origins' coordinates [m]
        used = rotation if offset == 0.0 else rx @ np.array([[np.cos(offset), -np.sin(offset), 0.0],
                                                             [np.sin(offset), np.cos(offset), 0.0], [0.0, 0.0, 1.0]])
        computed = parent_rot.T @ rot
        scale = float(np.linalg.norm(origin) + np.linalg.norm(parent_origin) + np.linalg.norm(om.translation))
        links.append(Link(parent, prismatic, np.array([0.0, 0.0, 1.0]), snap(rotation), snap(translation), offset,
                          rotation_error=moved(computed, snap(used)) + 16 * EPS,
                          translation_error=moved(translation, snap(translation)) + 16 * EPS * scale))
        # the body's parameters, given in its Pinocchio frame (at om in the world), in the new frame
        joint_rot, joint_origin = np.asarray(om.rotation), np.asarray(om.translation)
        joint_frames.append((rot.T @ joint_rot, rot.T @ (joint_origin - origin)))
        params.append(express(p, *joint_frames[-1]))
    return Frames("dh", tuple(links), np.array(params), tuple(joint_frames))


def frames(robot, convention: str, leaves: dict | None = None) -> Frames:
    """The body frames of `convention`; `leaves`: dh_frames' (the pinocchio convention has no choice)."""
    return dh_frames(robot, leaves) if convention == "dh" else pinocchio_frames(robot)

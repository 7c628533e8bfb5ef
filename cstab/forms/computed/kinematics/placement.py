"""Where a Pinocchio frame sits on the chain: its body and its fixed placement in that body's frame.

A Pinocchio frame (a link, a fixed joint, a tool point: `model.frames`) rides on the body of
its parent joint at a fixed placement (R_f, p_f [m]) in that joint's frame. The computed form
writes body i in its own frames (frames.py: Pinocchio's joint frames or modified Denavit-
Hartenberg ones), in which the Pinocchio joint frame sits at `Frames.joint_frames[i]`; the
frame's placement in the chosen body frame is that placement composed with (R_f, p_f). Entries
within SNAP of 0 or ±1 are made exact, as the links' are, and how far that and composing in
float64 move the placement is kept (the rotation's change in Frobenius norm, the translation's
[m]), for the model's own error in the bounds (bounds.py).

The default frame is the chain's tip: the last frame on the last moving body (UR5: tool0,
Panda: panda_hand_tcp).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ....errors import InputError
from ..frames import EPS, KINEMATICS_SNAP, Frames, moved, snap


@dataclass(frozen=True)
class Frame:
    """A frame on body `body` (-1: the base) at placement (rotation, translation [m]) in the
    body's chosen frame, snapped; rotation_error (Frobenius) and translation_error [m] bound how
    far the model's own placement lies from these numbers."""

    name: str
    body: int
    rotation: np.ndarray
    translation: np.ndarray
    rotation_error: float = 0.0
    translation_error: float = 0.0


TOOL_WORDS = ("tcp", "tool", "end_effector", "eef", "ee_link", "flange")  # how URDFs name an arm's tool frame


def tip_frame(robot) -> str:
    """The default frame: on the deepest moving body every deepest branch passes through (a serial
    chain's last body; a tree's hand before its fingers, not whichever leaf the model lists last),
    the last frame whose name says it is the tool (TOOL_WORDS: kinova's end effector, not the
    fingertip fixed beside it), else its last frame."""
    model = robot.model
    parents = [int(p) for p in model.parents]
    depth = [0] * model.njoints
    for j in range(1, model.njoints):
        depth[j] = depth[parents[j]] + 1

    def chain(j: int) -> list[int]:  # j and the joints it hangs from, the deepest first
        out = []
        while j:
            out.append(j)
            j = parents[j]
        return out

    leaves = [j for j in range(1, model.njoints) if depth[j] == max(depth)]
    common = set(chain(leaves[0])) if leaves else set()
    for leaf in leaves[1:]:
        common &= set(chain(leaf))
    body = max(common, key=lambda j: depth[j]) if common else model.njoints - 1
    names = [f.name for f in model.frames if int(f.parentJoint) == body]
    if not names:
        raise InputError(f"{robot.name} has no frame on its last moving body")
    tools = [name for name in names if any(word in name.lower() for word in TOOL_WORDS)]
    return (tools or names)[-1]


def frame_names(robot) -> list[str]:
    """Every Pinocchio frame of the robot, in the model's order (the universe first)."""
    return [f.name for f in robot.model.frames]


def check_frame(robot, name: str) -> None:
    """A one-line InputError (with the closest names) unless `robot` has a frame or link `name`."""
    if not robot.model.existFrame(name):
        from ....model.per_joint import suggest

        raise InputError(f" {name!r}: {robot.name} has no such frame or link; "
                         f"{suggest(name, frame_names(robot)[1:], 'frames')}", "frame", name)


def placement(robot, chosen: Frames, name: str) -> Frame:
    """The frame called `name` on its body, in the chosen body frames."""
    model = robot.model
    check_frame(robot, name)
    frame = model.frames[model.getFrameId(name)]
    body = int(frame.parentJoint) - 1
    rotation, translation = np.asarray(frame.placement.rotation), np.asarray(frame.placement.translation)
    if body >= 0:
        joint_rotation, joint_translation = chosen.joint_frames[body]
        rotation, translation = joint_rotation @ rotation, joint_rotation @ translation + joint_translation
    # composing with a joint frame other than the identity rounds in float64 (a few EPS an entry)
    computed = body >= 0 and not np.array_equal(chosen.joint_frames[body][0], np.eye(3))
    scale = float(np.linalg.norm(translation))
    if computed:
        scale += float(np.linalg.norm(chosen.joint_frames[body][1]))
    snapped_rotation, snapped_translation = snap(rotation, KINEMATICS_SNAP), snap(translation, KINEMATICS_SNAP)
    return Frame(name, body, snapped_rotation, snapped_translation,
                 rotation_error=moved(rotation, snapped_rotation) + (16 * EPS if computed else 0.0),
                 translation_error=moved(translation, snapped_translation) + (16 * EPS * scale if computed else 0.0))


def placements(robot, chosen: Frames, names: list[str] | tuple[str, ...] | None = None) -> tuple[Frame, ...]:
    """The frames `names` (default: the tip frame alone) on their bodies, in the chosen frames."""
    return tuple(placement(robot, chosen, name) for name in (names or [tip_frame(robot)]))

"""The kinematics of a robot's frames, compiled: each frame's programs, their bounds, their fixed32 plans.

`compile_kinematics(robot, chosen, names)` gives, per frame (placement.py: default the chain's
tip), the straight-line programs of its pose, world-aligned Jacobian and J̇ q̇
(expressions.py) in the chosen body frames (the computed form's convention, whose angle offsets
the header's sincos adds for every part), their derived bounds per output in float and double
(bounds.py) and their fixed32 plans (fixed.py), in `Kinematics`: what a header, an HDF5 part
and `eval` will read. Certified bounds per output: rotation entries [1], positions [m], Jacobian
entries [m or 1 per rad, 1 or 0 per m], J̇ q̇ [m/s², rad/s²].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ....errors import CstabError, InputError
from ....model.memo import once
from ....model.robots import HasJoints
from ..fixed import Fixed, formats
from ..frames import KINEMATICS_SNAP, Frames, resnapped
from ..frames import frames as chosen_frames
from ..program import Program
from . import bounds
from .expressions import PARTS, programs
from .placement import Frame, check_frame, placements


@dataclass(frozen=True)
class FrameKinematics:
    """One frame's programs (part -> Program), their derived bounds (part -> real -> (outputs,))
    and fixed32 plans (part -> fixed.Fixed; empty where fixed point refuses a program)."""

    frame: Frame
    programs: dict[str, Program]
    rounding: dict[str, dict[str, np.ndarray]]
    fixed: dict[str, Fixed] = field(default_factory=dict)

    def certified(self, part: str, real: str) -> np.ndarray:
        """(outputs,) derived bound of |header's output - Pinocchio's| of `part` in `real`."""
        if real == "fixed32":
            if part not in self.fixed:
                raise CstabError(f"fixed32: the {part} program of frame {self.frame.name} has no fixed-point plan")
            return self.fixed[part].error + self.rounding[part]["double"]
        return self.rounding[part][real]

    def rows(self, part: str, real: str, dof: int) -> np.ndarray:
        """The part's bound per row (bounds.row_measure): the pose's 16 entries, a Jacobian row's
        sum over its columns, J̇ q̇'s 6 entries."""
        return bounds.row_measure(part, dof, self.certified(part, real))


@dataclass(frozen=True)
class Kinematics(HasJoints):
    """Frame kinematics of a robot: its joints, the body frames' convention and angle offsets
    [rad] the programs' inputs add (symbolic.inputs), and each frame's `FrameKinematics`."""

    joints: tuple
    convention: str
    offsets: np.ndarray
    frames: tuple[FrameKinematics, ...]
    measured: dict = field(default_factory=dict, compare=False)  # frame -> part -> max |error| vs Pinocchio (double)

    @property
    def names(self) -> list[str]:
        return [f.frame.name for f in self.frames]

    def index(self, name: str) -> int:
        """The number f of frame `name`, as cstab_<name>_pose(f, ...) takes it."""
        return self.names.index(name)

    def frame(self, frame: int | str | None) -> int:
        """The number of `frame` (its name or number; None: the first), or a one-line InputError."""
        if frame is None:
            frame = 0
        if isinstance(frame, str):
            if frame not in self.names:
                from ....model.per_joint import suggest

                raise InputError(f" {frame!r}: not among the frames this form carries ({', '.join(self.names)}); "
                                 f"{suggest(frame, self.names, 'frames')}", "frame", frame)
            return self.index(frame)
        if not 0 <= int(frame) < len(self.frames):
            raise InputError(f" {frame}: this form carries frames 0 to {len(self.frames) - 1} "
                             f"({', '.join(self.names)})", "frame", frame)
        return int(frame)

    def evaluate(self, frame: int | str | None, part: str, q, qd=None, real: str = "double") -> np.ndarray:
        """`part` of `frame` at q (N, n) [and qd], as a `real` header computes it (evaluate.py)."""
        from .evaluate import evaluate

        f = self.frame(frame)
        if real == "fixed32" and part not in self.frames[f].fixed:
            from ....errors import UnsupportedReal

            raise UnsupportedReal(f" fixed32: the {part} of frame {self.names[f]} has no fixed-point plan (a value "
                                  "could overflow int32); use float or double", "real")
        return evaluate(self, f, part, q, qd, real)

    def bounds(self, real: str) -> dict[str, dict[str, np.ndarray]]:
        """Frame -> part -> its derived bound per row in `real` (FrameKinematics.rows), where it has one
        (a fixed32 frame without a plan has none)."""
        out: dict[str, dict[str, np.ndarray]] = {}
        for f in self.frames:
            out[f.frame.name] = {part: f.rows(part, real, self.dof) for part in f.programs
                                 if real != "fixed32" or part in f.fixed}
        return out

    def operations(self, f: int, part: str, real: str = "float") -> dict[str, int]:
        """Multiplications and additions of one call of the header's frame f `part` (c.py)."""
        from .c import operation_count

        return operation_count(self, f, part, real)

    def reals(self, f: int, part: str) -> tuple[str, ...]:
        """The real types frame f's `part` has a header function and a derived bound in."""
        return ("double", "float") + (("fixed32",) if part in self.frames[f].fixed else ())

    def counts(self) -> dict[str, dict[str, dict[str, int]]]:
        """Frame -> part -> operations of its program (multiplications, additions)."""
        return {f.frame.name: {part: prog.counts() for part, prog in f.programs.items()} for f in self.frames}


def compile_kinematics(robot, chosen: Frames, names=None, parts=PARTS) -> Kinematics:
    """The frames `names` (Pinocchio frame names; default the tip frame) of `robot` in the chosen
    body frames: programs, derived bounds and fixed32 plans (module docstring)."""
    out = []
    chosen = resnapped(chosen, KINEMATICS_SNAP)  # frames.py: the placements' near-exact entries exact, in the bound
    for frame in placements(robot, chosen, names):
        progs, turn = programs(robot, chosen, frame, parts)
        rounding = bounds.rounding(robot, chosen, frame, progs, turn)
        try:
            fixed = bounds.fixed_plans(robot, chosen, progs)
        except CstabError:  # a value that could overflow int32: fixed32 refuses this frame
            fixed = {}
        out.append(FrameKinematics(frame, progs, rounding, fixed))
    return Kinematics(tuple(robot.joints), chosen.convention, chosen.offsets, tuple(out))


CONVENTION = "dh"  # the body frames a form's kinematics are compiled in (the header's own sincos either way)
NONE = "none"  # --frame none: no frames


def requested(robot, names=None) -> tuple[str, ...] | None:
    """The frames `names` asks for, checked without compiling anything: () for the tip frame, None
    for none (NONE alone), else each a frame or link of `robot`, none twice; a one-line InputError
    otherwise (the build checks them before it builds the form)."""
    names = tuple(names or ())
    if NONE in names:
        if len(names) > 1:
            raise InputError(f" {','.join(names)}: 'none' stands alone (no frames)", "frame", names)
        return None
    if len(set(names)) != len(names):
        raise InputError(f" {','.join(names)}: a frame given twice", "frame", names)
    for name in names:
        check_frame(robot, name)
    return names


def leaf_placements(robot, plain: Frames, names=None) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Body -> (rotation, origin [m]) in the world at q = 0 of the first of the frames `names`
    (default: the tip frame) on it, where that frame sits turned in the `plain` body frames:
    what frames.dh_frames turns a body without a child by. Not where the frame's rotation is a
    signed permutation (its product costs nothing, the offset an addition) other than a turn
    about z (UR5's tool0: Rz(pi), six negations for one addition)."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    snapped = resnapped(plain, KINEMATICS_SNAP)
    out: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    seen: set[int] = set()
    for frame in placements(robot, snapped, names):
        if frame.body < 0 or frame.body in seen:
            continue
        seen.add(frame.body)
        rotation = frame.rotation
        turned = not np.all(np.isin(rotation, (0.0, 1.0, -1.0)))  # a signed permutation costs no product,
        about_z = rotation[2, 2] == 1.0 and not np.array_equal(rotation, np.eye(3))  # but a quarter turn its negations
        if turned or about_z:
            placed = data.oMf[model.getFrameId(frame.name)]
            out[frame.body] = (np.array(placed.rotation), np.array(placed.translation))
    return out


def body_frames(robot, convention: str, names=None) -> Frames:
    """The body frames the frames `names` are compiled in: `convention`'s; in "dh" a body without a
    child turned by the first frame it carries (leaf_placements: that frame's turn about the joint's
    axis taken into the joint's angle offset), unless that moves a fixed32 header's binary point of
    q (its angle offsets change), which the dynamics' programs share."""
    plain = chosen_frames(robot, convention)
    if convention != "dh":
        return plain
    leaves = leaf_placements(robot, plain, names)
    if not leaves:
        return plain
    placed = chosen_frames(robot, convention, leaves)
    same = formats(bounds.chain_of(robot, placed)).q == formats(bounds.chain_of(robot, plain)).q
    return placed if same else plain


def kinematics_for(robot, names=None, convention: str = CONVENTION) -> Kinematics | None:
    """The kinematics a form of `robot` carries: the frames `names` (default: the tip frame;
    (NONE,): none, None returned) in the body frames `convention` (form.kinematics_convention),
    compiled and checked against Pinocchio (check.py) once per robot, frames and convention
    (model/memo.py)."""
    names = requested(robot, names)
    if names is None:
        return None

    def make() -> Kinematics:
        from .check import check

        kin = compile_kinematics(robot, body_frames(robot, convention, list(names) or None), list(names) or None)
        kin.measured.update(check(robot, kin))  # every part within its bound, or an internal error
        return kin

    return once(robot, ("kinematics", names, convention), make)

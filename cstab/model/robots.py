"""Robot argument (URDF path, example-robot-data name, built-in rod) -> Pinocchio model."""

from __future__ import annotations

import contextlib
import hashlib
import importlib.metadata
import math
import os
import sys
import tempfile
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np

from ..errors import RobotError
from . import per_joint
from .parsers.rods import parse_params, rod_models
from .parsers.urdf import UrdfInfo, placeholder_warnings, read_urdf_text, validate

DEFAULT_VELOCITY = {"revolute": math.pi, "continuous": math.pi, "prismatic": 1.0}  # [rad/s], [m/s]
DEFAULT_ACCELERATION = 10.0  # [rad/s² or m/s²], the documented default of --max-acceleration

# Short names for example-robot-data's arms; every URDF file stem in it is a name too.
ALIASES = {
    "ur3": "ur3_robot",
    "ur5": "ur5_robot",
    "ur10": "ur10_robot",
    "panda": "panda",
    "z1": "z1",
    "so100": "so100",
    "so101": "so101",
    "xarm7": "xarm7",
    "kinova": "kinova",
    "double_pendulum": "double_pendulum",
    # example-robot-data's loader names (example_robot_data.load) where they differ from a file stem
    "talos": "talos_reduced",
    "talos_box": "talos_reduced_box",
    "talos_arm": "talos_left_arm",
    "talos_full": "talos_full_v2",
    "talos_full_box": "talos_full_v2_box",
    "ur3_limited": "ur3_joint_limited_robot",
    "ur5_limited": "ur5_joint_limited_robot",
    "ur10_limited": "ur10_joint_limited_robot",
    "hyq": "hyq_no_sensors",
    "anymal_kinova": "anymal-kinova",
    "b1_z1": "b1-z1",
    "solo8": "solo",
    "g1": "g1_29dof_rev_1_0",
}
# example-robot-data's URDF stems whose Python loader builds the model on a free-flyer root joint
# (its `free_flyer = True`): legged robots, humanoids, drones, pr2's mobile base. The stems that
# loader does not name are classed by what they are: alexander_v1.lowerBodyOnly (legs), centauro
# (legs), g1 (a humanoid; its URDF carries the floating joint, commented out), human, iris (a
# drone), romeo_small, romeo_laas_small and talos_reduced_corrected (humanoids).
FREE_FLYER = frozenset({
    "a1", "anymal", "anymal-kinova", "b1", "b1-z1", "bolt", "borinot_flying_arm_2", "go1", "go2",
    "hextilt_flying_arm_5", "hyq_no_sensors", "icub", "icub_reduced", "iris_simple", "laikago", "pr2",
    "quadrotor_base", "quadruped", "romeo", "simple_humanoid", "simple_humanoid_classical", "solo", "solo12",
    "talos_full_v2", "talos_full_v2_box", "talos_reduced", "talos_reduced_box",
    "alexander_v1.lowerBodyOnly", "centauro", "g1_29dof_rev_1_0", "g1_29dof_with_hand_rev_1_0", "human", "iris",
    "romeo_small", "romeo_laas_small", "talos_reduced_corrected",
})
_PIN_KINDS = {
    "JointModelRX": "revolute",
    "JointModelRY": "revolute",
    "JointModelRZ": "revolute",
    "JointModelRevoluteUnaligned": "revolute",
    "JointModelRUBX": "continuous",
    "JointModelRUBY": "continuous",
    "JointModelRUBZ": "continuous",
    "JointModelRevoluteUnboundedUnaligned": "continuous",
    "JointModelPX": "prismatic",
    "JointModelPY": "prismatic",
    "JointModelPZ": "prismatic",
    "JointModelPrismaticUnaligned": "prismatic",
}


@dataclass(frozen=True)
class Joint:
    """One degree of freedom: its tabulated range and the state bounds used for errors."""

    name: str
    type: str  # "revolute", "continuous" or "prismatic"
    lower: float  # [rad or m] start of the tabulated range
    upper: float  # [rad or m] end of the range (periodic: one period after lower)
    periodic: bool  # the dynamics repeat every 2π: the table wraps
    velocity: float  # [rad/s or m/s] bound on |qd|
    acceleration: float  # [rad/s² or m/s²] bound on |qdd|
    effort: float | None  # [N·m or N] URDF effort limit, if any


class HasJoints:
    """Anything with `joints` (robot, table, plan): their count and names."""

    joints: tuple[Joint, ...]

    @property
    def dof(self) -> int:
        """Number of joints n (dropped and tabulated alike)."""
        return len(self.joints)

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]


@dataclass
class Robot(HasJoints):
    """A supported robot: its Pinocchio model, joints in model order, and provenance."""

    name: str
    source: str  # URDF path, "example-robot-data:<file>" or "builtin:<name>"
    sha256: str  # of the URDF bytes the model was read from (a built-in rod: of its filled URDF text)
    parameters: dict[str, float]
    locked: dict[str, float]
    model: object  # pinocchio.Model, one degree of freedom per joint
    joints: tuple[Joint, ...]
    urdf_text: str = field(repr=False)
    warnings: list[str] = field(default_factory=list)
    friction: object = None  # friction.Friction of an identified robot (cstab fit), else None
    identified: object = None  # identify.Identification: how the fit found the parameters, else None
    payload: object = None  # payload.PayloadSpec: the load a form takes as an input (build --payload), else None

    @property
    def gravity(self) -> np.ndarray:
        """Gravity vector [m/s²] in the base frame."""
        return np.array(self.model.gravity.linear, dtype=float)

    def configuration(self, angles: np.ndarray) -> np.ndarray:
        """Pinocchio configurations (nq, N), C-contiguous, from joint values (N, n) [rad or m]."""
        angles = np.atleast_2d(angles)
        plain, cols, rows, turning, turning_rows, _ = self._configuration_rows()
        if plain:  # one value a joint, in order
            return np.array(angles.T, dtype=float, order="C")
        q = np.empty((self.model.nq, angles.shape[0]))
        q[rows] = angles.T[cols]
        turns = angles.T[turning]
        q[turning_rows] = np.cos(turns)
        q[turning_rows + 1] = np.sin(turns)
        return q

    def configuration_of(self, angles: np.ndarray) -> np.ndarray:
        """One Pinocchio configuration (nq,) from one state's joint values (n,) [rad or m]:
        configuration() of one row without its array bookkeeping (a simulation asks for hundreds
        of thousands), a continuous joint's cos and sin from math (numpy's may differ in the last bit)."""
        plain, *_, pairs = self._configuration_rows()
        if plain:
            return np.array(angles, dtype=float)
        values = np.asarray(angles, dtype=float).tolist()
        q = [0.0] * self.model.nq
        for col, row, turns in pairs:
            if turns:
                q[row], q[row + 1] = math.cos(values[col]), math.sin(values[col])
            else:
                q[row] = values[col]
        return np.array(q)

    def _configuration_rows(self) -> tuple:
        """(is the configuration the joint values themselves, the other joints' columns and their rows,
        the continuous joints' columns and the rows of their cos (sin follows), and per joint
        (column, row, continuous?) as Python numbers), found once."""
        found = self.__dict__.get("_rows")
        if found is None:
            rows = np.array([self.model.idx_qs[col + 1] for col in range(len(self.joints))], dtype=np.int64)
            continuous = np.array([j.type == "continuous" for j in self.joints], dtype=bool)
            plain = bool(np.array_equal(rows, np.arange(self.model.nq)) and not continuous.any())
            found = (plain, np.flatnonzero(~continuous), rows[~continuous], np.flatnonzero(continuous),
                     rows[continuous], list(zip(range(len(rows)), rows.tolist(), continuous.tolist())))
            self.__dict__["_rows"] = found
        return found


@cache
def erd_robots() -> dict[str, Path]:
    """URDF files shipped by example-robot-data, by file stem, found via package metadata."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return {}
    found = {}
    for f in dist.files or []:
        parts = Path(str(f)).parts
        if f.suffix == ".urdf" and "example-robot-data" in parts and "robots" in parts:
            found[Path(str(f)).stem] = Path(str(dist.locate_file(f)))
    return dict(sorted(found.items()))


def robot_names() -> dict[str, str]:
    """Every robot name accepted, with a one-line description."""
    names = {name: f"built-in: {m.summary}" for name, m in rod_models().items()}
    shipped = erd_robots()
    for alias, stem in ALIASES.items():
        if stem in shipped:
            names[alias] = f"example-robot-data: {shipped[stem].name}"
    for stem, path in shipped.items():
        names.setdefault(stem, f"example-robot-data: {path.name}")
    return names


def resolve_name(arg: str) -> str | None:
    """The robot name `arg` means: exactly, or in any case; None if it names no robot."""
    names = robot_names()
    if arg in names:
        return arg
    return {n.lower(): n for n in names}.get(arg.lower())


def unknown_robot(arg: str) -> str:
    """One line: what was not found, the closest names, and where the full list is."""
    import difflib

    names = list(robot_names())
    by_lower = {n.lower(): n for n in names}
    stem = arg.lower().removesuffix("_description")  # a ROS package's name for its robot
    close = ([stem] if stem != arg.lower() and stem in by_lower else []) or difflib.get_close_matches(
        arg.lower(), list(by_lower), n=3, cutoff=0.6)
    hint = f" (did you mean {' or '.join(by_lower[c] for c in close)}?)" if close else ""
    return f"unknown robot {arg!r}{hint}: give a URDF path or a name (`cstab robots` lists all {len(names)})"


def complete_robot(ctx, param, incomplete: str):
    """Shell completion for ROBOT: robot names, then files."""
    from click.shell_completion import CompletionItem

    names = [CompletionItem(n) for n in robot_names() if n.startswith(incomplete)]
    return names + [CompletionItem(incomplete, type="file")]


def load_robot(
    arg: str,
    params: tuple[str, ...] | list[str] = (),
    lock: tuple[str, ...] | list[str] = (),
    ranges: tuple[str, ...] | list[str] = (),
    max_velocity: tuple[str, ...] | list[str] = (),
    max_acceleration: tuple[str, ...] | list[str] = (),
    *,
    effort: tuple[str, ...] | list[str] = (),
    repair_inertia: bool = False,
    fixed_base: bool = False,
) -> Robot:
    """Resolve a robot argument and apply the joint options (see `cstab build --help`).

    `effort` sets effort limits ([JOINT=]E or all=E [N·m or N]) as `max_velocity` sets velocity
    bounds. `repair_inertia` replaces each inconsistent inertia a joint moves by the nearest
    consistent one (model/inertia.py), in the Pinocchio model too: every bound is then against
    the repaired model. A floating-base robot (a floating joint carrying the URDF's base, or one
    example-robot-data loads on a free-flyer, FREE_FLYER) is refused unless `fixed_base`: its base
    is then bolted to the world at its reference pose."""
    values = parse_params(params)
    models = rod_models()
    path = Path(arg).expanduser()
    free_flyer = False
    if arg in models:
        text, source, base_dir, name = models[arg].urdf(values), f"builtin:{arg}", None, arg
    elif values:
        raise RobotError(
            f"--param applies to the built-in models only ({', '.join(models)}), not to {arg}"
        )
    elif path.suffix.lower() in (".urdf", ".xml") or "/" in arg or (path.exists() and resolve_name(arg) is None):
        text, source, base_dir, name = read_urdf_text(path), str(path), path.parent, None
    else:
        known = resolve_name(arg)
        if known in models:
            return load_robot(known, params, lock, ranges, max_velocity, max_acceleration, effort=effort,
                              repair_inertia=repair_inertia, fixed_base=fixed_base)
        if known is None:
            raise RobotError(unknown_robot(arg))
        shipped = erd_robots()
        path = shipped[ALIASES.get(known, known)]
        text, source, base_dir = read_urdf_text(path), f"example-robot-data:{path.name}", None
        name, free_flyer = arg, path.stem in FREE_FLYER
    info = validate(text, source, base_dir, repair_inertia)
    robot_name = name or info.name
    locks = per_joint.parse_locks(lock)
    base = _fixed_base(info, robot_name, source, free_flyer, fixed_base, locks)
    model, locked = _pinocchio_model(info, source, locks)
    joints = _joints(model, info, ranges, max_velocity, max_acceleration, effort, builtin=arg in models)
    info.warnings.extend(f"--repair-inertia: {r.describe()}, the nearest consistent inertia (mass, centre of mass "
                         "and principal axes kept); Pinocchio's model has it too, and every bound is certified "
                         "against this repaired model" for r in info.repairs)
    return Robot(
        name=robot_name,
        source=source + ("; inertia repaired (--repair-inertia)" if info.repairs else "") + base,
        sha256=hashlib.sha256((info.model_text if info.repairs else text).encode("utf-8")).hexdigest(),
        parameters=({n: p.default for n, p in models[arg].params.items()} | values)
        if arg in models
        else {},
        locked=locked,
        model=model,
        joints=joints,
        urdf_text=info.model_text if info.repairs else text,
        warnings=info.warnings,
    )


FIXED_BASE_MEANING = ("the base is bolted to the world at its reference pose: the floating base's 6 degrees of "
                      "freedom are not modelled, and every torque is that of the robot hanging from its base "
                      "(not standing, walking or flying)")


def _fixed_base(info: UrdfInfo, name: str, source: str, free_flyer: bool, fixed_base: bool,
                locks: dict[str, float]) -> str:
    """Refuse a floating-base robot without --fixed-base; with it, lock the floating joint that
    carries the base (if the URDF has one) at its reference pose in `locks`, and warn what that
    means. The note the robot's source gets ("" for a robot whose base is fixed)."""
    floating = info.floating if info.floating not in locks else None
    if not (floating or free_flyer):
        if fixed_base and info.floating is None:
            info.warnings.append(f"--fixed-base changes nothing: {name} has no floating base")
        return ""
    why = (f"joint {floating} is a floating joint carrying its base" if floating
           else "example-robot-data loads it on a free-flyer root joint")
    if not fixed_base:
        raise RobotError(f"{source}: {name} is a floating-base robot ({why}); cstab compiles robots fixed to the "
                         "world: give --fixed-base to bolt its base to the world at its reference pose")
    if floating:
        locks[floating] = 0.0
    info.warnings.append(f"--fixed-base: {name} is a floating-base robot ({why}); {FIXED_BASE_MEANING}")
    return "; base fixed (--fixed-base)"


def _pinocchio_model(info: UrdfInfo, source: str, locks: dict[str, float]):
    """Pinocchio model of the URDF with `locks` applied; refuse unsupported joints."""
    import pinocchio as pin

    movable = [j for j in info.joints.values() if j.type != "fixed"]
    per_joint.check_names(locks, [j.name for j in movable], "--lock")
    locks = dict(locks) | _mimic_locks(info, locks)
    for joint in movable:
        if joint.name in locks:
            value = locks[joint.name]
            if joint.lower is not None and not joint.lower <= value <= joint.upper:
                raise RobotError(
                    f"--lock {joint.name}={value} is outside the joint's range "
                    f"[{joint.lower}, {joint.upper}]"
                )
            continue
        if joint.type not in ("revolute", "continuous", "prismatic"):
            raise RobotError(
                f"{source}: joint {joint.name} is {joint.type}; cstab tabulates revolute, "
                f"continuous and prismatic joints only (fix it with --lock {joint.name}=0)"
            )
        if joint.mimic is not None:
            raise RobotError(
                f"{source}: joint {joint.name} mimics {joint.mimic}; mimic joints are not "
                f"supported (lock both, e.g. --lock {joint.mimic}=0 --lock {joint.name}=0)"
            )
    with _captured_stderr() as said:
        try:
            model = pin.buildModelFromXML(info.model_text)
        except Exception as exc:  # Pinocchio's parser raises RuntimeError/ValueError with context
            model, failure = None, str(exc)
    if model is None:
        detail = next((line.split("Error:", 1)[1].strip() for line in said if "Error:" in line), failure)
        raise RobotError(f"{source}: Pinocchio cannot load it ({detail})")
    if locks:
        q_ref = pin.neutral(model)
        ids = []
        for name, value in locks.items():
            jid = model.getJointId(name)
            idx, nq = model.idx_qs[jid], model.nqs[jid]
            if nq == 1:
                q_ref[idx] = value
            elif nq == 2:  # continuous: (cos, sin)
                q_ref[idx : idx + 2] = (math.cos(value), math.sin(value))
            elif value != 0:
                raise RobotError(f"--lock {name}={value}: a multi-axis joint locks at 0 (neutral) only")
            ids.append(jid)
        model = pin.buildReducedModel(model, ids, q_ref)
    for jid in range(1, model.njoints):
        kind = model.joints[jid].shortname()
        if kind not in _PIN_KINDS:
            name = model.names[jid]
            raise RobotError(
                f"{source}: joint {name} is a {kind}; lock it with --lock {name}=0"
            )
    if model.nv == 0:
        raise RobotError(f"{source}: the robot has no movable joint left to tabulate")
    return model, dict(locks)


def _mimic_locks(info: UrdfInfo, locks: dict[str, float]) -> dict[str, float]:
    """Joint -> value for each mimic joint not locked by the user, and the joint it mimics: cstab
    does not model a joint that follows another, so the pair is held at its reference (0, or
    the end of the range nearest it), and a warning names them."""
    out: dict[str, float] = {}
    for joint in info.joints.values():
        if joint.type == "fixed" or joint.mimic is None or joint.name in locks:
            continue
        for name in (joint.mimic, joint.name):
            if name in locks or name in out or name not in info.joints:
                continue
            j = info.joints[name]
            out[name] = 0.0 if j.lower is None else min(max(0.0, j.lower), j.upper)
    if out:
        info.warnings.append("mimic joints are held at their reference (cstab does not model a joint that follows "
                             "another): " + ", ".join(f"{k}={v:g}" for k, v in out.items())
                             + "; choose the values with --lock")
    return out


@contextlib.contextmanager
def _captured_stderr():
    """Collect what C++ libraries (urdfdom) print on file descriptor 2 instead of showing it."""
    lines: list[str] = []
    try:
        saved = os.dup(2)
    except OSError:  # no usable stderr: nothing to capture
        yield lines
        return
    with tempfile.TemporaryFile(mode="w+b") as sink:
        sys.stderr.flush()
        os.dup2(sink.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            lines.extend(sink.read().decode("utf-8", "replace").splitlines())


def _joints(model, info: UrdfInfo, ranges, max_velocity, max_acceleration, effort,
            builtin: bool = False) -> tuple[Joint, ...]:
    """Joints in model order, with tabulated ranges, state bounds and effort limits; a warning
    where the URDF's limits look like placeholders (urdf.placeholder_warnings; not for a built-in
    model)."""
    names = [model.names[j] for j in range(1, model.njoints)]
    range_over = per_joint.parse_ranges(ranges, names)
    vel_over = per_joint.positive_per_joint(max_velocity, "--max-velocity", names, "elbow_joint=2.0")
    acc_over = per_joint.positive_per_joint(
        max_acceleration, "--max-acceleration", names, "elbow_joint=5.0"
    )
    effort_over = per_joint.positive_per_joint(effort, "--effort", names, "elbow_joint=150")
    joints = []
    for jid, name in enumerate(names, start=1):
        kind = _PIN_KINDS[model.joints[jid].shortname()]
        urdf = info.joints[name]
        if name in range_over:
            lower, upper = range_over[name]
        elif kind == "continuous" or urdf.lower is None:  # no limits: one full turn
            lower, upper = -math.pi, math.pi
        else:
            lower, upper = urdf.lower, urdf.upper
        periodic = kind != "prismatic" and upper - lower >= 2 * math.pi * (1 - 1e-9)
        if periodic:  # one period centred on the range: the dynamics repeat every turn
            centre = 0.5 * (lower + upper)
            lower, upper = centre - math.pi, centre + math.pi
        velocity = vel_over.get(name) or urdf.velocity
        if velocity is None:
            velocity = DEFAULT_VELOCITY[kind]
            info.warnings.append(
                f"joint {name} has no velocity limit; using {velocity:g} for error bounds "
                f"(set --max-velocity {name}=V)"
            )
        joints.append(
            Joint(
                name=name,
                type=kind,
                lower=float(lower),
                upper=float(upper),
                periodic=periodic,
                velocity=float(velocity),
                acceleration=float(acc_over.get(name, DEFAULT_ACCELERATION)),
                effort=effort_over.get(name, urdf.effort),
            )
        )
    if not builtin:
        info.warnings.extend(placeholder_warnings(joints, set(effort_over), set(vel_over)))
    return tuple(joints)

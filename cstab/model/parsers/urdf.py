"""Read and validate a URDF with yourdfpy: joint limits (and those that look like placeholders),
mass properties, structure."""

from __future__ import annotations

import io
import logging
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import RobotError
from ..inertia import Repair, nearest_consistent

SUPPORTED = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class UrdfJoint:
    """What cstab needs of one URDF joint, before any defaults are applied."""

    name: str
    type: str  # URDF type: revolute, continuous, prismatic, fixed, floating, planar
    lower: float | None  # [rad or m]; None where the URDF gives no range
    upper: float | None
    velocity: float | None  # [rad/s or m/s]; None where absent or zero
    effort: float | None  # [N·m or N]; None where absent or zero
    mimic: str | None  # the joint this one mimics


@dataclass
class UrdfInfo:
    """A validated URDF: its text, name, joints and the warnings it raised."""

    text: str
    name: str
    joints: dict[str, UrdfJoint]
    warnings: list[str] = field(default_factory=list)
    model_text: str = ""  # the text Pinocchio loads: `text` with limits urdfdom insists on, inertias repaired
    repairs: list[Repair] = field(default_factory=list)  # inertias --repair-inertia replaced
    floating: str | None = None  # the floating joint that carries the base (a floating-base robot), if any


def read_urdf_text(path: Path) -> str:
    """Text of the URDF file at `path`, its bytes exactly (no newline translation: the sha256 a form
    records, and a header's CSTAB_<NAME>_URDF_SHA256, are of the file's bytes), with one-line
    errors for unusable files."""
    if not path.exists():
        raise RobotError(f"{path}: no such file (give a URDF path, or a name from `cstab robots`)")
    if path.is_dir():
        raise RobotError(f"{path}: is a directory, not a URDF file")
    try:
        text = path.read_bytes().decode("utf-8")
    except PermissionError:
        raise RobotError(f"{path}: permission denied") from None
    except UnicodeDecodeError:
        raise RobotError(f"{path}: not a text file (a URDF is UTF-8 XML)") from None
    if not text.strip():
        raise RobotError(f"{path}: the file is empty")
    return text


def validate(text: str, origin: str, base_dir: Path | None = None, repair_inertia: bool = False) -> UrdfInfo:
    """Parse and check URDF `text` (from `origin`, for messages); raise RobotError if unusable.
    With `repair_inertia`, inconsistent inertias of moving links are repaired instead of refused
    (`info.repairs`; `info.model_text` carries them)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise RobotError(f"{origin}: not valid XML ({exc})") from None
    if root.tag != "robot":
        raise RobotError(f"{origin}: not a URDF (root element is <{root.tag}>, expected <robot>)")
    _check_structure(root, origin)
    import yourdfpy  # slow import, kept out of `cstab --help`

    logging.getLogger("yourdfpy").setLevel(logging.CRITICAL)  # it logs what we report

    try:
        urdf = yourdfpy.URDF.load(
            io.BytesIO(text.encode("utf-8")),
            build_scene_graph=False,
            load_meshes=False,
            build_collision_scene_graph=False,
            load_collision_meshes=False,
        )
    except Exception as exc:  # yourdfpy raises bare exceptions on malformed elements
        raise RobotError(f"{origin}: not a valid URDF ({exc})") from None
    robot = urdf.robot
    info = UrdfInfo(text=text, name=robot.name or "robot", joints={})
    for joint in robot.joints:
        info.joints[joint.name] = _joint(joint, origin, info.warnings)
    _check_links(robot, origin, info, repair_inertia)
    _floating_root(robot, info)
    _check_meshes(robot, base_dir, info.warnings)
    info.model_text = _for_pinocchio(root, text, info.repairs)
    return info


def _for_pinocchio(root: ET.Element, text: str, repairs: list[Repair]) -> str:
    """URDF text urdfdom accepts: a revolute joint without <limit> gets a placeholder one
    (cstab tabulates such joints over a full turn and never reads Pinocchio's limits); and each
    repaired inertia in place of the link's own (written to 17 digits: the same doubles)."""
    changed = False
    links = {e.get("name"): e for e in root.findall("link")}
    for repair in repairs:
        element = links[repair.link].find("inertial/inertia")
        for name, (r, c) in INERTIA_ATTRIBUTES.items():
            element.set(name, repr(float(repair.inertia[r, c])))
        changed = True
    for joint in root.findall("joint"):
        if joint.get("type") == "revolute" and joint.find("limit") is None:
            ET.SubElement(joint, "limit", {"lower": "0", "upper": "0", "effort": "0", "velocity": "0"})
            changed = True
    return ET.tostring(root, encoding="unicode") if changed else text


def _check_structure(root: ET.Element, origin: str) -> None:
    """Duplicate names, dangling references and kinematic loops."""
    for tag in ("link", "joint"):
        names = [e.get("name") for e in root.findall(tag)]
        dupes = sorted({n for n in names if names.count(n) > 1 and n is not None})
        if dupes:
            raise RobotError(f"{origin}: duplicate {tag} name(s) {', '.join(dupes)}")
    links = {e.get("name") for e in root.findall("link")}
    parent_of: dict[str, str] = {}
    for joint in root.findall("joint"):
        name = joint.get("name")
        parent = joint.find("parent")
        child = joint.find("child")
        if parent is None or child is None:
            raise RobotError(f"{origin}: joint {name} lacks a <parent> or <child> element")
        p, c = parent.get("link"), child.get("link")
        for link in (p, c):
            if link not in links:
                raise RobotError(f"{origin}: joint {name} refers to undefined link {link!r}")
        if c in parent_of:
            raise RobotError(
                f"{origin}: kinematic loop: link {c} is the child of both joints "
                f"{parent_of[c]} and {name} (cstab handles serial chains and trees only)"
            )
        parent_of[c] = name
    child_links = set(parent_of)
    roots = sorted(links - child_links)
    if not roots:
        raise RobotError(f"{origin}: kinematic loop: every link has a parent joint")
    if len(roots) > 1:
        raise RobotError(f"{origin}: links {', '.join(roots)} are not connected to one tree")


def _joint(joint, origin: str, warnings: list[str]) -> UrdfJoint:
    """UrdfJoint from a yourdfpy joint, refusing zero axes and empty ranges."""
    kind = joint.type
    limit = joint.limit
    lower = upper = velocity = effort = None
    if limit is not None:
        lower = None if limit.lower is None else float(limit.lower)
        upper = None if limit.upper is None else float(limit.upper)
        velocity = float(limit.velocity) if limit.velocity else None
        effort = float(limit.effort) if limit.effort else None
    if kind in ("revolute", "prismatic", "continuous", "planar"):
        axis = np.asarray(joint.axis if joint.axis is not None else [1.0, 0.0, 0.0], float)
        if not np.all(np.isfinite(axis)) or np.linalg.norm(axis) < 1e-12:
            raise RobotError(f"{origin}: joint {joint.name} has a zero axis {axis.tolist()}")
    if kind == "revolute":
        if lower is None or upper is None or (lower == 0.0 and upper == 0.0):
            warnings.append(
                f"joint {joint.name} is revolute without limits; tabulating one full turn "
                f"as for a continuous joint (set --range {joint.name}=LO:HI to change)"
            )
            kind, lower, upper = "continuous", None, None
    if kind == "continuous":
        lower = upper = None
    if kind in ("revolute", "prismatic"):
        if lower is None or upper is None:
            raise RobotError(
                f"{origin}: joint {joint.name} ({kind}) has no position limits; "
                f"give them with --range {joint.name}=LO:HI"
            )
        if not (math.isfinite(lower) and math.isfinite(upper)) or lower >= upper:
            raise RobotError(
                f"{origin}: joint {joint.name} has an empty range [{lower}, {upper}]; "
                f"fix its <limit> or use --range {joint.name}=LO:HI or --lock {joint.name}=VALUE"
            )
    mimic = joint.mimic.joint if joint.mimic is not None else None
    return UrdfJoint(joint.name, kind, lower, upper, velocity, effort, mimic)


INERTIA_ATTRIBUTES = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2), "izz": (2, 2)}
REPAIR_HINT = "--repair-inertia replaces it with the nearest consistent inertia (and says what changed)"
PLACEHOLDER = 1e-4  # of the robot's largest inertia entry: a triangle-inequality excess below is a placeholder's


def _static_links(robot, info: UrdfInfo) -> set[str]:
    """Links that no moving joint moves: the root and what is fixed to it through fixed joints only."""
    child_of = {joint.child: joint for joint in robot.joints}
    static = set()
    for link in robot.links:
        name, moved = link.name, False
        while name in child_of:
            joint = child_of[name]
            if info.joints[joint.name].type != "fixed":
                moved = True
                break
            name = joint.parent
        if not moved:
            static.add(link.name)
    return static


def _floating_root(robot, info: UrdfInfo) -> None:
    """`info.floating`: the floating joint that carries the robot's base, if any: a joint of type
    floating whose parent is the root link or a link fixed to it (its child is then the base, free
    in the world: a legged robot, a humanoid, a drone)."""
    static = _static_links(robot, info)
    info.floating = next((j.name for j in robot.joints if info.joints[j.name].type == "floating"
                          and j.parent in static), None)


def _check_links(robot, origin: str, info: UrdfInfo, repair: bool) -> None:
    """Masses and inertias: physically valid where a joint moves them (a link fixed to the base
    is not part of any dynamics a table holds: warned about and ignored), and every moving joint
    carries mass. With `repair`, an inertia a joint moves that is not positive semi-definite or
    breaks the triangle inequality is replaced by the nearest consistent one (inertia.py) in
    `info.repairs`, and the text Pinocchio loads carries it."""
    mass: dict[str, float] = {}
    static = _static_links(robot, info)
    largest = max([float(np.abs(np.asarray(link.inertial.inertia)).max()) for link in robot.links
                   if link.inertial is not None and link.inertial.inertia is not None] + [1e-30])
    for link in robot.links:
        inertial = link.inertial
        if inertial is None or inertial.mass is None:
            mass[link.name] = 0.0
            continue
        m = float(inertial.mass)
        if not math.isfinite(m) or m < 0:
            raise RobotError(f"{origin}: link {link.name} has mass {m}; masses must be >= 0 [kg]")
        mass[link.name] = m
        inertia = np.asarray(inertial.inertia if inertial.inertia is not None else np.zeros((3, 3)))
        if not np.all(np.isfinite(inertia)):
            raise RobotError(f"{origin}: link {link.name} has a non-finite inertia")
        eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
        scale = max(float(np.abs(eig).max()), 1e-30)
        slack = max(1e-9 * scale, 1e-12 * largest)  # noise: icub writes an inertia of 0 with a 1e-20 product term
        moments = f"principal moments {np.round(eig, 9).tolist()} [kg·m²]"
        excess = max(eig[a] - eig[(a + 1) % 3] - eig[(a + 2) % 3] for a in range(3))
        if eig.min() >= -slack and excess <= slack:
            continue
        if link.name in static:
            problem = ("has an inertia that is not positive semi-definite" if eig.min() < -slack
                       else "violates the triangle inequality of inertia")
            info.warnings.append(f"link {link.name} {problem} ({moments}); no joint moves it (it is fixed to the "
                                 "base), so it is ignored")
            continue
        if repair:
            info.repairs.append(_repaired(link.name, inertia))
            continue
        if eig.min() < -slack:
            raise RobotError(f"{origin}: link {link.name} has an inertia that is not positive semi-definite "
                             f"({moments}); {REPAIR_HINT}")
        if excess > PLACEHOLDER * largest:
            raise RobotError(f"{origin}: link {link.name} violates the triangle inequality of inertia: {moments}; "
                             f"{REPAIR_HINT}")
        # a placeholder far below the robot's inertias (hyq's feet): no body has it, but it is
        # positive semi-definite, so every mass matrix stays positive definite; used as given
        info.warnings.append(f"link {link.name} violates the triangle inequality of inertia ({moments}), by "
                             f"{excess:.2g}, a placeholder: used as given (--repair-inertia repairs it)")
    children: dict[str, list[tuple[str, str]]] = {}
    for joint in robot.joints:
        children.setdefault(joint.parent, []).append((joint.name, joint.child))

    def subtree_mass(link: str) -> float:
        return mass[link] + sum(subtree_mass(child) for _, child in children.get(link, []))

    for joint in robot.joints:
        if info.joints[joint.name].type == "fixed":
            continue
        if subtree_mass(joint.child) <= 0.0:
            raise RobotError(
                f"{origin}: joint {joint.name} moves no mass (link {joint.child} and its "
                f"children have no <inertial> or zero mass); give them mass or --lock {joint.name}=VALUE"
            )
        if mass[joint.child] == 0.0:
            info.warnings.append(f"link {joint.child} has no mass; treated as massless")


def _repaired(link: str, inertia: np.ndarray) -> Repair:
    """The Repair of `link`'s inertia [kg·m²] (inertia.nearest_consistent)."""
    repaired, before, after = nearest_consistent(inertia)
    return Repair(link, tuple(float(x) for x in before), tuple(float(x) for x in after), repaired)


def _check_meshes(robot, base_dir: Path | None, warnings: list[str]) -> None:
    """Warn (only) about mesh files that are not there: dynamics do not need them."""
    if base_dir is None:
        return
    missing = set()
    for link in robot.links:
        for item in list(link.visuals) + list(link.collisions):
            mesh = getattr(item.geometry, "mesh", None) if item.geometry is not None else None
            if mesh is None or not mesh.filename or "://" in mesh.filename:
                continue
            if not (base_dir / mesh.filename).exists():
                missing.add(mesh.filename)
    if missing:
        warnings.append(
            f"{len(missing)} mesh file(s) not found (e.g. {sorted(missing)[0]}); "
            "meshes are not needed for dynamics"
        )


# --- limits that look like placeholders ---------------------------------------------------------
# A percentage --max-error or --tolerance is of each joint's effort limit [N·m or N], and every
# bound is certified over |qd| up to the velocity limits [rad/s or m/s]; a URDF whose limits were
# typed to mean "no limit" sets both without a word. The rule, applied to the limits the URDF
# gives and the user did not set (--effort, --max-velocity):
# * velocity: a revolute or continuous joint's limit of 100 rad/s or more (about 950 rpm at the
#   joint, beyond any geared joint; URDFs write 100, 1000 or 10000 for "none"), or a prismatic
#   joint's of 10 m/s or more;
# * effort: every moving joint (two or more) has the same limit, and it is a whole multiple of
#   5 [N·m or N]: one round number typed for all (solo12 gives 1000 N·m everywhere, so100 35 N·m
#   on a hobby-servo arm) rather than each motor's rating.
# The built-in models are cstab's own, with documented limits, and are not checked.
ROTARY_PLACEHOLDER = 100.0  # [rad/s] a revolute or continuous joint's velocity limit at or above it
LINEAR_PLACEHOLDER = 10.0  # [m/s] a prismatic joint's
ROUND = 5.0  # [N·m or N] an effort limit that is a whole multiple of it is round
LISTED = 3  # joints a warning names before "and N more"


def _unit(joints, rotary: str, linear: str) -> str:
    kinds = {j.type == "prismatic" for j in joints}
    return " or ".join(unit for unit, linear_kind in ((rotary, False), (linear, True)) if linear_kind in kinds)


def _names(names: list[str]) -> str:
    more = len(names) - LISTED
    return ", ".join(names[:LISTED]) + (f" and {more} more" if more > 0 else "")


def placeholder_warnings(joints, effort_set: set[str], velocity_set: set[str]) -> list[str]:
    """The warnings the rule above gives for `joints` (model.robots.Joint, their final limits),
    skipping the joints whose effort (`effort_set`) or velocity (`velocity_set`) the user set:
    each says what the limits set and how to give real ones."""
    out = []
    efforts = {j.effort for j in joints}
    if not effort_set and len(joints) >= 2 and len(efforts) == 1:
        effort = efforts.pop()
        if effort is not None and effort > 0 and float(effort / ROUND).is_integer():
            unit = _unit(joints, "N·m", "N")
            out.append(f"every joint has the same effort limit, {effort:g} {unit}, which looks like a placeholder: "
                       f"a percentage target (--max-error, --tolerance) is of it, 1% = {effort / 100:g} {unit} a joint "
                       "(--max-error: or of the torque the joint needs, where smaller); give each joint's real limit "
                       "with --effort JOINT=E (or all=E)")
    fast = [j for j in joints if j.name not in velocity_set
            and j.velocity >= (LINEAR_PLACEHOLDER if j.type == "prismatic" else ROTARY_PLACEHOLDER)]
    if fast:
        speeds = sorted({j.velocity for j in fast})
        said = " to ".join(f"{v:g}" for v in (speeds[0], speeds[-1])[: 1 if len(speeds) == 1 else 2])
        where = _names([j.name for j in fast])
        out.append(f"velocity limits of {said} {_unit(fast, 'rad/s', 'm/s')} on {where} look like placeholders: "
                   "every bound is certified over |qd| up to them, and the torque a percentage "
                   "--max-error is of grows with them; give real ones with --max-velocity JOINT=V (or all=V)")
    return out

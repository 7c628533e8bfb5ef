"""Robots no one wrote by hand: seeded random chains and trees for the property tests.

`random_urdf(seed)` is the URDF text of a fixed-base robot with 5 to 8 joints, each revolute,
continuous or prismatic, about a random axis (a unit vector drawn at random, or one of the
frame's axes), placed at a random offset [m] and orientation, carrying a random solid box of
random mass [kg] turned at random (so every inertia is physically consistent). One seed in
three gives a tree: some bodies branch off an earlier body than the last. `cycled_urdf(seed)` is
the chain the first failures of value pruning were found on: axes cycling z, y, x, unturned
placements. The same seed gives the same text.
"""

from __future__ import annotations

import atexit
import functools
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

LIMITS = {  # joint type -> its <limit> element: range [rad or m], effort [N·m or N], velocity
    "revolute": '<limit lower="{lower!r}" upper="{upper!r}" effort="{effort!r}" velocity="{velocity!r}"/>',
    "continuous": '<limit effort="{effort!r}" velocity="{velocity!r}"/>',
    "prismatic": '<limit lower="{lower!r}" upper="{upper!r}" effort="{effort!r}" velocity="{velocity!r}"/>',
}


def is_tree(seed: int) -> bool:
    """Does random_urdf(seed) branch?"""
    return seed % 3 == 2


def random_urdf(seed: int) -> str:
    """URDF text of a seeded random robot (see the module's docstring)."""
    rng = np.random.default_rng(seed)
    dof = int(rng.integers(5, 9))
    tree = is_tree(seed)
    kinds = rng.choice(["revolute", "revolute", "revolute", "continuous", "prismatic"], size=dof)
    parts = [f'<?xml version="1.0"?><robot name="random{seed}"><link name="l0"/>']
    for i, kind in enumerate(kinds, start=1):
        parent = i - 1
        if tree and i >= 3 and rng.random() < 0.4:
            parent = int(rng.integers(1, i - 1))
        if rng.random() < 0.5:
            axis = rng.normal(size=3)
            axis = (axis / np.linalg.norm(axis)).tolist()
        else:
            axis = (np.eye(3)[rng.integers(3)] * rng.choice([-1.0, 1.0])).tolist()
        xyz = (rng.uniform(-0.35, 0.35, 3) * (rng.random(3) < 0.8)).tolist()
        turned = rng.random() < 0.7  # else quarter turns, as URDFs often write
        rpy = (rng.uniform(-np.pi, np.pi, 3) if turned else rng.choice([0.0, np.pi / 2, -np.pi / 2], 3)).tolist()
        mass = float(rng.uniform(0.1, 4.0))
        com = rng.uniform(-0.2, 0.2, 3).tolist()
        box = rng.uniform(0.02, 0.5, 3)
        moments = mass / 12 * np.array([box[1]**2 + box[2]**2, box[0]**2 + box[2]**2, box[0]**2 + box[1]**2])
        turn, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        inertia = (turn @ np.diag(moments) @ turn.T).tolist()
        if kind == "prismatic":
            lower = -float(rng.uniform(0.05, 0.4))
            upper = float(rng.uniform(0.05, 0.4))
            effort, velocity = float(rng.uniform(50, 400)), float(rng.uniform(0.2, 1.0))
        else:
            lower = -float(rng.uniform(0.5, 3.1))
            upper = float(rng.uniform(0.5, 3.1))
            effort, velocity = float(rng.uniform(5, 150)), float(rng.uniform(0.5, 4.0))
        limit = LIMITS[kind].format(lower=lower, upper=upper, effort=effort, velocity=velocity)
        parts.append(
            f'<joint name="j{i}" type="{kind}"><parent link="l{parent}"/><child link="l{i}"/>'
            f'<origin xyz="{xyz[0]!r} {xyz[1]!r} {xyz[2]!r}" rpy="{rpy[0]!r} {rpy[1]!r} {rpy[2]!r}"/>'
            f'<axis xyz="{axis[0]!r} {axis[1]!r} {axis[2]!r}"/>{limit}</joint><link name="l{i}"><inertial>'
            f'<origin xyz="{com[0]!r} {com[1]!r} {com[2]!r}"/><mass value="{mass!r}"/>'
            f'<inertia ixx="{inertia[0][0]!r}" ixy="{inertia[0][1]!r}" ixz="{inertia[0][2]!r}" '
            f'iyy="{inertia[1][1]!r}" iyz="{inertia[1][2]!r}" izz="{inertia[2][2]!r}"/></inertial></link>')
    return "".join(parts) + "</robot>"


@functools.cache
def scratch() -> Path:
    """This process's folder for generated URDF files, in the temporary folder, removed at exit."""
    folder = Path(tempfile.mkdtemp(prefix="cstab-tests-"))
    atexit.register(shutil.rmtree, folder, True)
    return folder


def random_urdf_file(seed: int, directory: str | os.PathLike | None = None) -> str:
    """The path of random_urdf(seed) written to `directory` (default: scratch())."""
    folder = Path(directory) if directory else scratch()
    path = folder / f"cstab-random-{seed}-{os.getpid()}.urdf"
    path.write_text(random_urdf(seed))
    return str(path)


def cycled_urdf(seed: int, prismatic: bool = False) -> str:
    """URDF text of a 5-joint chain whose axes cycle z, y, x with unturned placements at random
    offsets (so a body's transmitted force is often its child's, as common subexpressions find),
    random box inertias; with `prismatic`, the third joint slides."""
    rng = np.random.default_rng(seed)
    parts = [f'<?xml version="1.0"?><robot name="cycled{seed}"><link name="l0"/>']
    axes = ("0 0 1", "0 1 0", "1 0 0")
    for i in range(1, 6):
        kind = "prismatic" if prismatic and i == 3 else "revolute"
        xyz = rng.uniform(-0.3, 0.3, 3).tolist()
        mass, com = float(rng.uniform(0.3, 4.0)), rng.uniform(-0.15, 0.15, 3).tolist()
        box = rng.uniform(0.03, 0.4, 3)
        moments = (mass / 12 * np.array([box[1]**2 + box[2]**2, box[0]**2 + box[2]**2, box[0]**2 + box[1]**2])).tolist()
        limit = (LIMITS["prismatic"].format(lower=-0.3, upper=0.3, effort=200.0, velocity=0.5) if kind == "prismatic"
                 else LIMITS["revolute"].format(lower=-2.8, upper=2.8, effort=80.0 if i <= 2 else 20.0, velocity=2.0))
        parts.append(
            f'<joint name="j{i - 1}" type="{kind}"><parent link="l{i - 1}"/><child link="l{i}"/>'
            f'<origin xyz="{xyz[0]!r} {xyz[1]!r} {xyz[2]!r}" rpy="0 0 0"/><axis xyz="{axes[(i - 1) % 3]}"/>{limit}'
            f'</joint><link name="l{i}"><inertial><origin xyz="{com[0]!r} {com[1]!r} {com[2]!r}"/>'
            f'<mass value="{mass!r}"/><inertia ixx="{moments[0]!r}" ixy="0" ixz="0" iyy="{moments[1]!r}" iyz="0" '
            f'izz="{moments[2]!r}"/></inertial></link>')
    return "".join(parts) + "</robot>"


def cycled_urdf_file(seed: int, prismatic: bool = False, directory: str | os.PathLike | None = None) -> str:
    """The path of cycled_urdf(seed, prismatic) written to `directory` (default: scratch())."""
    folder = Path(directory) if directory else scratch()
    path = folder / f"cstab-cycled-{seed}-{int(prismatic)}-{os.getpid()}.urdf"
    path.write_text(cycled_urdf(seed, prismatic))
    return str(path)

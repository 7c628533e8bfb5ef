"""The arms `make bench` measures: example-robot-data's, and seeded random chains no test names."""

from __future__ import annotations

import numpy as np

ARMS = {  # name -> (robot argument, --lock values)
    "ur5": ("ur5", ()),
    "panda": ("panda", ("panda_finger_joint1=0", "panda_finger_joint2=0")),
    "kinova": ("kinova", ()),
    "z1": ("z1", ("jointGripper=0",)),
    "xarm7": ("xarm7", ()),
}


def random_arm(dof: int, seed: int) -> str:
    """URDF text of a serial arm with `dof` revolute joints about their z axes, placed at random
    offsets and orientations (so consecutive axes are not parallel), with random box-like links."""
    rng = np.random.default_rng(seed)
    parts = [f'<?xml version="1.0"?>\n<robot name="random{dof}_{seed}">\n  <link name="base"/>']
    parent = "base"
    for i in range(1, dof + 1):
        xyz = rng.uniform(-0.3, 0.3, 3)
        rpy = rng.uniform(-np.pi, np.pi, 3)
        mass = rng.uniform(0.3, 4.0)
        box = rng.uniform(0.03, 0.4, 3)
        moments = mass / 12 * np.array([box[1] ** 2 + box[2] ** 2, box[0] ** 2 + box[2] ** 2, box[0] ** 2 + box[1] ** 2])
        com = rng.uniform(-0.15, 0.15, 3)
        effort = 80.0 if i <= dof // 2 else 20.0
        parts.append(
            f'  <joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>'
            f'<origin xyz="{xyz[0]:.6f} {xyz[1]:.6f} {xyz[2]:.6f}" rpy="{rpy[0]:.6f} {rpy[1]:.6f} {rpy[2]:.6f}"/>'
            f'<axis xyz="0 0 1"/><limit lower="-2.8" upper="2.8" effort="{effort:g}" velocity="2.0"/></joint>\n'
            f'  <link name="l{i}"><inertial><origin xyz="{com[0]:.6f} {com[1]:.6f} {com[2]:.6f}"/>'
            f'<mass value="{mass:.6f}"/><inertia ixx="{moments[0]:.6g}" ixy="0" ixz="0" iyy="{moments[1]:.6g}" '
            f'iyz="0" izz="{moments[2]:.6g}"/></inertial></link>'
        )
        parent = f"l{i}"
    parts.append("</robot>\n")
    return "\n".join(parts)


RANDOM_SEEDS = (2026, 7)  # the seeded 6-joint chains every section measures beside the named arms


def write_random_arms(directory) -> dict[int, str]:
    """Seed -> path of a random 6-joint chain's URDF (random_arm), written into `directory`."""
    from pathlib import Path

    out = {}
    for seed in RANDOM_SEEDS:
        path = Path(directory) / f"random6_{seed}.urdf"
        path.write_text(random_arm(6, seed))
        out[seed] = str(path)
    return out

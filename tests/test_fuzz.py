"""Fuzzing with hypothesis: random chains agree with rnea; mutated URDFs never crash cstab.

CSTAB_FUZZ_EXAMPLES sets the number of examples (`make fuzz` runs many more than CI).
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
from pathlib import Path

import fuzz_record
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cstab.errors import CstabError
from cstab.forms.grid.build import build
from cstab.model.dynamics import Dynamics
from cstab.model.robots import erd_robots, load_robot
from cstab.model.parsers.rods import rod_models
from cstab.reduce.target import Target

EXAMPLES = int(os.environ.get("CSTAB_FUZZ_EXAMPLES", "25"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=not os.environ.get("CSTAB_FUZZ_RANDOM"),
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

def fingerprint(text: str) -> str:
    """A short name for a generated URDF: the first 8 hex digits of its SHA-1."""
    return hashlib.sha1(text.encode()).hexdigest()[:8]


floats = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False)  # noqa: E731


@st.composite
def link_inertial(draw) -> str:
    mass = draw(floats(0.05, 5.0))
    box = np.array([draw(floats(0.02, 0.6)) for _ in range(3)])
    moments = mass / 12 * np.array([box[1]**2 + box[2]**2, box[0]**2 + box[2]**2, box[0]**2 + box[1]**2])
    angles = [draw(floats(-np.pi, np.pi)) for _ in range(3)]
    rot = _rotation(*angles)
    inertia = (rot @ np.diag(moments) @ rot.T).tolist()
    com = [draw(floats(-0.3, 0.3)) for _ in range(3)]
    return (f'<inertial><origin xyz="{com[0]!r} {com[1]!r} {com[2]!r}"/><mass value="{mass!r}"/>'
            f'<inertia ixx="{inertia[0][0]!r}" ixy="{inertia[0][1]!r}" ixz="{inertia[0][2]!r}" '
            f'iyy="{inertia[1][1]!r}" iyz="{inertia[1][2]!r}" izz="{inertia[2][2]!r}"/></inertial>')


def _rotation(a: float, b: float, c: float) -> np.ndarray:
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    rz = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rx = np.array([[1, 0, 0], [0, cc, -sc], [0, sc, cc]])
    return rz @ ry @ rx


@st.composite
def serial_chain(draw) -> str:
    n = draw(st.integers(1, 4))
    parts = ['<?xml version="1.0"?><robot name="fuzz"><link name="l0"/>']
    for i in range(1, n + 1):
        kind = draw(st.sampled_from(["revolute", "continuous", "prismatic"]))
        axis = np.array([draw(floats(-1, 1)) for _ in range(3)])
        if np.linalg.norm(axis) < 0.1:
            axis = np.array([0.0, 0.0, 1.0])
        axis = axis.tolist()
        xyz = [draw(floats(-0.5, 0.5)) for _ in range(3)]
        rpy = [draw(floats(-np.pi, np.pi)) for _ in range(3)]
        if kind == "revolute":
            lo = draw(floats(-3.0, 2.0))
            limit = f'<limit lower="{lo!r}" upper="{lo + draw(floats(0.2, 4.0))!r}" effort="50" velocity="2"/>'
        elif kind == "prismatic":
            limit = '<limit lower="-0.3" upper="0.3" effort="100" velocity="0.5"/>'
        else:
            limit = '<limit effort="50" velocity="3"/>'
        parts.append(
            f'<joint name="j{i}" type="{kind}"><parent link="l{i - 1}"/><child link="l{i}"/>'
            f'<origin xyz="{xyz[0]!r} {xyz[1]!r} {xyz[2]!r}" rpy="{rpy[0]!r} {rpy[1]!r} {rpy[2]!r}"/>'
            f'<axis xyz="{axis[0]!r} {axis[1]!r} {axis[2]!r}"/>{limit}</joint>'
            f'<link name="l{i}">{draw(link_inertial())}</link>'
        )
    parts.append("</robot>")
    return "".join(parts)


def check_at_nodes(table, robot, seed: int, name: str) -> None:
    """The table reproduces rnea at grid nodes to 1e-9 relative (tolerance 0); recorded (fuzz_record) under name."""
    rng = np.random.default_rng(seed)
    count = 30
    q = rng.uniform([j.lower for j in robot.joints], [j.upper for j in robot.joints], (count, robot.dof))
    for axis in table.grid.axes:
        q[:, axis.joint] = axis.values()[rng.integers(0, axis.nodes, count)]
    qd = rng.uniform(-1, 1, q.shape) * [j.velocity for j in robot.joints]
    qdd = rng.uniform(-1, 1, q.shape) * [j.acceleration for j in robot.joints]
    ref = Dynamics(robot).torque(q, qd, qdd)
    tau = table.torque(q, qd, qdd, "nearest")
    scale = max(1e-9, float(np.abs(ref).max()))
    limit = 1e-9 * scale + float(table.error_bound.max())
    fuzz_record.record(name, "0", table.kind, "double", "torque", count, np.abs(tau - ref).max(axis=0), limit,
                       float(table.error_bound.max()))
    assert np.abs(tau - ref).max() <= limit


@FUZZ
@given(serial_chain(), st.integers(0, 2**16))
def test_random_chains_agree_with_rnea(text, seed):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.urdf"
        path.write_text(text)
        robot = load_robot(str(path))
        table, _ = build(robot, resolution=["2"], tolerance=Target.parse("0"))
        check_at_nodes(table, robot, seed, f"hypothesis chain {fingerprint(text)}")


SOURCES = [rod_models()["rod3"].urdf({}), erd_robots()["ur5_robot"].read_text()]
VALUES = ["-1", "0", "1e300", "nan", "inf", "abc", "", "0 0 0", "1 2", "-0.0"]


@st.composite
def mutated_urdf(draw) -> str:
    text = SOURCES[draw(st.integers(0, len(SOURCES) - 1))]
    for _ in range(draw(st.integers(1, 3))):
        action = draw(st.sampled_from(["attribute", "delete", "duplicate", "truncate", "retype"]))
        if action == "attribute":
            spots = list(re.finditer(r'(\w+)="([^"]*)"', text))
            if spots:
                spot = spots[draw(st.integers(0, len(spots) - 1))]
                text = text[: spot.start(2)] + draw(st.sampled_from(VALUES)) + text[spot.end(2):]
        elif action in ("delete", "duplicate"):
            spots = list(re.finditer(r"<(inertial|limit|axis|origin|mass|inertia|parent|child)\b[^>]*/?>", text))
            if spots:
                spot = spots[draw(st.integers(0, len(spots) - 1))]
                piece = "" if action == "delete" else spot.group(0) * 2
                text = text[: spot.start()] + piece + text[spot.end():]
        elif action == "truncate":
            text = text[: draw(st.integers(0, len(text)))]
        else:
            spots = list(re.finditer(r'type="(revolute|continuous|prismatic|fixed)"', text))
            if spots:
                spot = spots[draw(st.integers(0, len(spots) - 1))]
                kind = draw(st.sampled_from(["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "bogus"]))
                text = text[: spot.start(1)] + kind + text[spot.end(1):]
    return text


@FUZZ
@given(mutated_urdf(), st.integers(0, 2**16))
def test_mutated_urdfs_give_a_clean_error_or_a_correct_table(text, seed):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mutant.urdf"
        path.write_text(text)
        try:
            robot = load_robot(str(path))
            table, _ = build(robot, resolution=["2"], tolerance=Target.parse("0"), max_memory=256 * 2**20)
        except CstabError as exc:
            assert str(exc) and "\n" not in str(exc)
            return
        check_at_nodes(table, robot, seed, f"mutated URDF {fingerprint(text)}")

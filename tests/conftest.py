"""Shared fixtures: robots, built tables (cached per session), exact torques, the CLI runner, and a
fresh directory (with rod3's grid file at M = 4 in it)."""

from __future__ import annotations

import functools
import os
import types
from pathlib import Path

import fuzz_record
import numpy as np
import pytest

from cstab.forms.grid.build import build
from cstab.model.dynamics import Dynamics
from cstab.model.robots import load_robot
from cstab.model.sampling import sample_states
from cstab.reduce.target import Target

os.environ.setdefault("OMP_NUM_THREADS", "1")
# forms evaluate in numpy, as before native evaluation (forms/native.py): the tests compare that path with
# the headers; tests/test_native.py turns it on, with its cache in a temporary directory
os.environ["CSTAB_NATIVE"] = "0"
LOCKS = {"panda": ("panda_finger_joint1=0", "panda_finger_joint2=0")}


@functools.cache
def robot(name: str, params: tuple[str, ...] = ()):
    return load_robot(name, params=params, lock=LOCKS.get(name, ()))


@functools.cache
def table(name: str, resolution: tuple[str, ...] = ("8",), tolerance: str = "0", params: tuple[str, ...] = ()):
    return build(robot(name, params), resolution=resolution, tolerance=Target.parse(tolerance))[0]


def exact(name: str, q, qd, qdd, params: tuple[str, ...] = ()) -> np.ndarray:
    """Pinocchio's rnea at states (N, n)."""
    return Dynamics(robot(name, params)).torque(np.atleast_2d(q), np.atleast_2d(qd), np.atleast_2d(qdd))


def random_states(r, count: int, seed: int, on_nodes_of=None):
    """Seeded states within the joint ranges and state bounds (cstab.model.sampling, as the library
    measures); optionally with the table's axes snapped to its grid nodes."""
    q, qd, qdd = sample_states(r, count, seed)
    return (q if on_nodes_of is None else on_nodes(q, on_nodes_of, seed)), qd, qdd


def on_nodes(q: np.ndarray, t, seed: int) -> np.ndarray:
    """q with each of grid table t's axes moved to a seeded node."""
    rng = np.random.default_rng(seed + 1)
    q = q.copy()
    for axis in t.grid.axes:
        q[:, axis.joint] = axis.values()[rng.integers(0, axis.nodes, len(q))]
    return q


def adversarial_states(r, count: int, seed: int):
    """Random states, plus range corners with velocity and acceleration corners of aligned signs."""
    q, qd, qdd = sample_states(r, count, seed)
    rng = np.random.default_rng(seed + 1)
    lower = np.array([j.lower for j in r.joints])
    upper = np.array([j.upper for j in r.joints])
    vel = np.array([j.velocity for j in r.joints])
    acc = np.array([j.acceleration for j in r.joints])
    corners = rng.integers(0, 2, (count, r.dof)).astype(bool)
    signs = np.where(rng.integers(0, 2, (count, 1)).astype(bool), 1.0, -1.0)
    q2 = np.where(corners, lower, upper)
    return (np.vstack([q, q2]), np.vstack([qd, signs * vel * np.ones_like(q2)]),
            np.vstack([qdd, signs * acc * np.ones_like(q2)]))


def run_cli(*args, ok: bool = False, input: str | None = None):
    """`cstab ARGS` through click's CliRunner, the one CLI runner of the tests (subprocess runs
    are for signals, pipes and real exit codes); ok=True asserts exit 0 and lets a bug's
    exception through with its traceback."""
    from click.testing import CliRunner

    from cstab.cli import cli

    result = CliRunner().invoke(cli, [str(a) for a in args], input=input, catch_exceptions=not ok)
    if ok:
        assert result.exit_code == 0, result.output + (result.stderr if result.stderr_bytes else "")
    return result


run = run_cli  # the short name some tests call it by


@pytest.fixture(autouse=True)
def _forms_compiled_afresh_under_a_patch(monkeypatch):
    """A test that patches cstab itself compiles its forms afresh and keeps none: a form kept by
    what it is made from (cstab/model/memo.py `form`) must neither skip the patched code nor
    outlive the patch. Patching anything else (a directory, the environment) keeps them."""
    from cstab.model import memo

    original = monkeypatch.setattr

    def setattr_(target, *args, **kwargs):
        where = target if isinstance(target, str) else getattr(target, "__name__", "") if isinstance(
            target, types.ModuleType) else getattr(target, "__module__", "")
        if str(where).startswith("cstab"):
            original(memo, "FORMS_KEPT", 0)
        return original(target, *args, **kwargs)

    monkeypatch.setattr = setattr_


@pytest.fixture
def fresh_dir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture
def rod3_table(fresh_dir):
    """t.h5 in the fresh directory: rod3's grid at M = 4, as `cstab build` writes it."""
    assert run("build", "rod3", "--resolution", "4", "-o", "t.h5", "-q").exit_code == 0
    return fresh_dir / "t.h5"


def eval_values(text: str, joints=None) -> np.ndarray:
    """(rows, values) of `cstab eval`'s CSV output, under its header row of joint names (checked
    against `joints` where given)."""
    lines = text.strip().splitlines()
    header = lines[0].split(",")
    assert not any(_number(c) for c in header), lines[0]
    if joints is not None:
        assert header == list(joints) or header == [f"{a}:{b}" for a in joints for b in joints], header
    return np.array([[float(x) for x in line.split(",")] for line in lines[1:]])


def _number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def pytest_collection_modifyitems(config, items):
    """Tests in an xdist group (sharing an expensive object) first, each group's in its order: with
    --dist loadgroup the long units are handed out at the start, and the single tests after them
    even out the two workers' ends."""
    items.sort(key=lambda item: item.get_closest_marker("xdist_group") is None)


def _shared_basetemp(config) -> Path:
    """The session's base directory, shared by pytest-xdist's workers (each has a folder in it)."""
    own = config._tmp_path_factory.getbasetemp()
    return own.parent if hasattr(config, "workerinput") else own


def pytest_configure(config):
    fuzz_record.start(lambda: _shared_basetemp(config))


def pytest_terminal_summary(terminalreporter, config):
    """How many robots and states the property tests tried, and the worst error / bound they measured."""
    if hasattr(config, "workerinput"):
        return
    lines = fuzz_record.summary(fuzz_record.read(_shared_basetemp(config)))
    if lines:
        terminalreporter.section("robots tried, worst error / bound")
        for line in lines:
            terminalreporter.write_line(line)

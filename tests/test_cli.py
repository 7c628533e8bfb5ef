"""The command line through click's CliRunner, and once as a real subprocess."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from conftest import eval_values, exact, random_states, robot, run_cli

from cstab import load


def run(*args, ok=True):
    return run_cli(*args, ok=ok)


def test_robots_lists_builtins_and_example_robot_data():
    out = run("robots").output
    for name in ("rod1", "rod3", "ur5", "ur3", "ur10", "panda", "z1", "so101", "xarm7", "double_pendulum"):
        assert f"\n{name} " in "\n" + out or out.startswith(name)
    data = json.loads(run("robots", "--format", "json").output)
    assert data["rod3"]["parameters"]["m2"]["unit"] == "kg"


def test_build_inspect_eval_rod3(fresh_dir):
    out = run("build", "rod3", "-o", "rod3.h5", "--param", "m2=2", "--tolerance", "0").output
    assert "theta1" in out and "parallel to gravity" in out and "wrote" in out
    assert re.search(r"30 x \d+\^3", out)  # the memo's storage formula, at the M chosen
    info = json.loads(run("inspect", "rod3.h5", "--format", "json").output)
    assert info["robot"] == "rod3" and info["parameters"]["m2"] == 2.0
    assert [g["joint"] for g in info["grid"]] == ["theta2", "theta3"]
    r = robot("rod3", ("m2=2",))
    t = load("rod3.h5")
    q, qd, qdd = random_states(r, 5, seed=12, on_nodes_of=t)
    lines = []
    for a, b, c in zip(q, qd, qdd):
        res = run("eval", "rod3.h5", "--q", ",".join(map(str, a.tolist())), "--qd", ",".join(map(str, b.tolist())),
                  "--qdd", ",".join(map(str, c.tolist())))
        lines.append(list(eval_values(res.output)[0]))
    ref = exact("rod3", q, qd, qdd, ("m2=2",))
    assert np.array(lines) == pytest.approx(ref, abs=1e-9 * np.abs(ref).max())


def test_eval_states_csv_matches_the_python_api(fresh_dir):
    run("build", "ur5", "-o", "ur5.h5", "--resolution", "3", "-q")
    t = load("ur5.h5")
    q, qd, qdd = random_states(robot("ur5"), 30, seed=13)
    np.savetxt("states.csv", np.hstack([q, qd, qdd]), delimiter=",", fmt="%.17g")
    for interp in ("nearest", "linear"):
        out = run("eval", "ur5.h5", "--states", "states.csv", "--interp", interp).output
        got = eval_values(out)
        assert got == pytest.approx(t.torque(q, qd, qdd, interp), rel=1e-15, abs=1e-12)


def test_build_a_urdf_file_and_default_output_name(fresh_dir):
    from cstab.model.robots import erd_robots

    path = fresh_dir / "arm.urdf"
    path.write_text(erd_robots()["ur5_robot"].read_text())
    out = run("build", str(path), "--resolution", "2").output
    assert "wrote    ur5.h5" in out  # the URDF's robot name
    assert load("ur5.h5").robot == "ur5"


def test_existing_output_needs_force(fresh_dir):
    run("build", "rod1", "-o", "t.h5", "-q")
    before = (fresh_dir / "t.h5").read_bytes()
    res = run_cli("build", "rod1", "-o", "t.h5")
    assert res.exit_code == 1 and "--force" in res.output
    assert (fresh_dir / "t.h5").read_bytes() == before
    run("build", "rod1", "-o", "t.h5", "--force", "-q")


def test_subprocess_end_to_end(fresh_dir):
    """The installed console script, as a user runs it."""
    exe = [sys.executable, "-m", "cstab"]
    done = subprocess.run(exe + ["build", "rod3", "-o", "r.h5"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "dropped" in done.stdout
    done = subprocess.run(exe + ["eval", "r.h5", "--q", "0,0,0", "--qd", "0,0,0", "--qdd", "0,0,0"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and list(eval_values(done.stdout)[0]) == pytest.approx([0, 0, 0], abs=1e-12)
    done = subprocess.run(exe + ["eval", "missing.h5", "--q", "0"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and "Traceback" not in done.stderr
    assert done.stderr.strip().count("\n") == 0 and "no such file" in done.stderr

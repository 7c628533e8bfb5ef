"""Cartesian impedance on a form (issue 33): simulate's cartesian and cartesian-exact controllers.

On the UR5 and a 7-joint arm (the Panda, fingers locked) the form-driven controller tracks its
circle (5 cm radius) within a stated tolerance, and stays close to the same law on Pinocchio's
numbers; examples/cartesian_impedance.c, one step of the law from a header alone, compiled
strictly as C99 and C++ and run, gives the torque of the same law on Pinocchio's numbers within
the header's certified torque bound; the orientation error is the rotation vector's for small angles; the command line prints,
writes JSON and CSV, plots, and refuses a form without frames and an arm of fewer than 6 joints.
"""

from __future__ import annotations

import copy
import functools
import json
import subprocess
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from cbuild import compile_example
from conftest import robot, run_cli
from test_compute import computed

from cstab.analysis.simulate import cartesian as cart
from cstab.analysis.simulate.closed_loop import (
    exact_inverse,
    make_plant,
    table_inverse,
)
from cstab.forms.computed.kinematics import kinematics_for

pytestmark = pytest.mark.xdist_group("cartesian")

# The closed loop at 2 ms (RK4 in 1 ms steps) and --speed 2 (a lap in 1 s): a quarter of the default's work.
DT, SUBSTEPS, SPEED = 2e-3, 2, 2.0
POSITION_TOLERANCE = 1e-3  # [m]: 2% of the radius
ORIENTATION_TOLERANCE = 2e-3  # [rad]


@functools.cache
def form(name: str):
    """The robot's computed form at 1% carrying its tip frame (a copy: the compiled form stays frameless)."""
    r = robot(name)
    out = copy.copy(computed(name, "1%"))
    out.kinematics = kinematics_for(r, None, out.kinematics_convention)
    return out


@functools.cache
def runs(name: str):
    r = robot(name)
    path = cart.circle(r, form(name).frame_names[0], SPEED, DT)
    return path, cart.run_all(r, form(name), path, make_plant(r), substeps=SUBSTEPS)


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_cartesian_tracks_its_circle_within_1_mm_and_2_mrad(name):
    path, res = runs(name)
    assert np.ptp(path.position[:, 0]) == pytest.approx(2 * cart.RADIUS, rel=1e-4)  # the whole circle is asked
    assert np.ptp(path.position[:, 1]) == pytest.approx(2 * cart.RADIUS, rel=1e-4)
    for controller in cart.CARTESIAN:
        out = res[controller]
        assert not out["diverged"] and not any(out["effort_exceeded"])
        assert out["position_max"] <= POSITION_TOLERANCE and out["orientation_max"] <= ORIENTATION_TOLERANCE
        assert np.all(np.isfinite(out["_position_error"])) and len(out["_torque"]) == len(path.t)


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_cartesian_on_the_form_stays_within_0_1_mm_and_0_5_mrad_of_the_same_law_on_pinocchio(name):
    """The form's numbers (its kinematics to ~1e-12, its torque within its 1% bound) leave the tool
    where Pinocchio's put it, at every instant."""
    _, res = runs(name)
    form_run, exact_run = res["cartesian"], res["cartesian-exact"]
    gap = np.linalg.norm(form_run["_position_error"] - exact_run["_position_error"], axis=1).max()
    assert gap <= 1e-4
    assert np.abs(form_run["_orientation_error"] - exact_run["_orientation_error"]).max() <= 5e-4


def test_the_law_at_a_state_is_the_formula_on_pinocchios_numbers():
    """control() at a moving state of the Panda equals J^T (K e + D (xd - J qd)) + rnea(q, qd, J^+ (xdd -
    J̇ q̇)) - D_n (I - J^+ J) qd computed here from Pinocchio, and the orientation error of a small
    rotation is its rotation vector."""
    r = robot("panda")
    path, _ = runs("panda")
    g = cart.gains(r, path, 20.0)
    q = path.q0 + 0.01 * np.arange(r.dof)
    qd = 0.1 * np.cos(np.arange(r.dof))
    k = len(path.t) // 3
    tau = cart.control(q, qd, cart.pinocchio_kinematics(r, path.frame), exact_inverse(r), path, k, g)
    model, data = r.model, r.model.createData()
    fid = model.getFrameId(path.frame)
    pin.framesForwardKinematics(model, data, q)
    pose = data.oMf[fid]
    jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    pin.forwardKinematics(model, data, q, qd, np.zeros(r.dof))
    jdqd = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
    pinv = np.linalg.pinv(jac)
    rotvec = pin.log3(path.rotation @ pose.rotation.T)
    error = np.concatenate([path.position[k] - pose.translation, np.sin(np.linalg.norm(rotvec)) *
                            rotvec / np.linalg.norm(rotvec)])
    wrench = g.stiffness @ error + g.damping @ (path.velocity[k] - jac @ qd)
    expected = (jac.T @ wrench + pin.rnea(model, data, q, qd, pinv @ (path.acceleration[k] - jdqd))
                - g.null_damping * (np.eye(r.dof) - pinv @ jac) @ qd)
    assert g.null_damping > 0
    np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=1e-9)
    small = pin.exp3(np.array([1e-4, -2e-4, 3e-4]))
    np.testing.assert_allclose(cart.orientation_error(np.eye(3), small), [1e-4, -2e-4, 3e-4], rtol=1e-7)


def test_cli_prints_writes_json_csv_plot_and_refuses_what_it_cannot_run(fresh_dir):
    from cstab.files.hdf5 import write

    write(form("ur5"), fresh_dir / "ur5.h5")
    args = ("simulate", "ur5", "--table", "ur5.h5", "--controllers", "cartesian,cartesian-exact", "--speed", "4",
            "--dt", "0.002", "--substeps", "1")
    res = run_cli(*args, "--plot", "c.png", ok=True)
    assert (fresh_dir / "c.png").read_bytes()[:4] == b"\x89PNG"
    lines = res.stdout.splitlines()
    assert "circle of 5 cm radius in the base x-y plane at tool0" in lines[0]
    rows = [line for line in lines if line.startswith("cartesian")]
    assert len(rows) == 2 and all(" m " in r and " rad" in r and " N·m " in r for r in rows)
    data = json.loads(run_cli(*args, "--format", "json", ok=True).stdout)
    assert list(data) == ["setup", "cartesian", "cartesian-exact"]
    assert data["setup"]["cartesian_path"].startswith("circle of 5 cm")
    assert set(data["cartesian"]) == {"position_rms", "position_max", "orientation_rms", "orientation_max",
                                      "peak_torque", "effort_exceeded", "diverged"}
    assert data["cartesian"]["position_max"] <= POSITION_TOLERANCE
    csv = run_cli(*args, "--format", "csv", ok=True).stdout.splitlines()
    assert csv[1].startswith("cartesian,position,") and csv[1].split(",")[4] == "m"
    assert csv[2].startswith("cartesian,orientation,") and csv[2].split(",")[4] == "rad"
    assert len(csv) == 1 + 2 * (2 + 6)
    bare = form("ur5")
    frameless = copy.copy(bare)
    frameless.kinematics = None
    write(frameless, fresh_dir / "none.h5")
    res = run_cli("simulate", "ur5", "--table", "none.h5", "--controllers", "cartesian")
    assert res.exit_code == 1 and "carries no frames" in res.output and "Traceback" not in res.output
    res = run_cli("simulate", "rod3", "--controllers", "pd,cartesian")
    assert res.exit_code == 1 and "needs at least 6" in res.output and "Traceback" not in res.output
    assert run_cli("simulate", "ur5", "--controllers", "cartesien").exit_code != 0


def test_simulate_frame_puts_the_circle_at_that_frame_and_refuses_one_the_table_lacks(fresh_dir):
    """--frame NAME: the circle at that frame (the form built here compiles it; a --table must carry
    it); one frame, with a cartesian controller, a typo gets "did you mean"."""
    from cstab.files.hdf5 import write

    args = ("--controllers", "cartesian-exact", "--speed", "4", "--dt", "0.002", "--substeps", "1", "--format", "json")
    data = json.loads(run_cli("simulate", "ur5", "--frame", "wrist_3_link", *args, ok=True).stdout)
    assert data["setup"]["cartesian_path"].startswith("circle of 5 cm radius in the base x-y plane at wrist_3_link,")
    assert data["cartesian-exact"]["position_max"] <= POSITION_TOLERANCE
    write(form("ur5"), fresh_dir / "ur5.h5")  # carries tool0 only
    res = run_cli("simulate", "ur5", "--table", "ur5.h5", "--frame", "wrist_3_link", *args)
    assert res.exit_code == 1 and "carries tool0; build it with --frame wrist_3_link" in res.output
    for bad, said in ((("--frame", "tool0", "--controllers", "pd"), "--frame goes with --controllers cartesian"),
                      (("--frame", "tool0", "--frame", "wrist_3_link", *args), "give one --frame"),
                      (("--frame", "tool00", *args), "did you mean tool0")):
        res = run_cli("simulate", "ur5", *bad)
        assert res.exit_code != 0 and said in res.output and "Traceback" not in res.output, (bad, res.output)


def test_form_and_pinocchio_kinematics_agree_at_the_start_pose():
    r = robot("ur5")
    path, _ = runs("ur5")
    qd = np.full(r.dof, 0.3)
    ours = cart.form_kinematics(form("ur5"), path.frame)(path.q0, qd)
    truth = cart.pinocchio_kinematics(r, path.frame)(path.q0, qd)
    for a, b in zip(ours, truth):
        np.testing.assert_allclose(a, b, atol=1e-9)
    assert table_inverse(form("ur5"), r)(path.q0, qd, qd).shape == (r.dof,)


EXAMPLE = Path(__file__).parent.parent / "examples" / "cartesian_impedance.c"


@pytest.mark.parametrize("name, lang", [("panda", "c"), ("ur5", "c++")])
def test_the_examples_impedance_step_from_a_header_alone_is_pinocchios_within_the_certified_torque_bound(
        tmp_path, name, lang):
    """At moving states near the circle's start (the Panda: its null-space damping on), the C
    program's torque equals the same law on the form's own numbers (Python, to 1e-9) and on
    Pinocchio's (rnea, its kinematics) within the header's certified torque bound per joint (the
    kinematics' own bounds, ~1e-12, leave far less than the 1e-6 N·m added)."""
    from cstab.cgen import generate

    r, f = robot(name), form(name)
    path, _ = runs(name)
    g = cart.gains(r, path, 20.0)
    exe = compile_example(tmp_path, generate(f, "arm", real="double"), "arm", EXAMPLE, lang)
    rng = np.random.default_rng(5)
    velocity = np.array([j.velocity for j in r.joints])
    bound = f.error_bound
    for k in (0, len(path.t) // 4, len(path.t) // 2):
        q = path.q0 + rng.uniform(-0.05, 0.05, r.dof)
        qd = rng.uniform(-0.3, 0.3, r.dof) * velocity
        numbers = np.concatenate([q, qd, path.position[k], path.rotation.ravel(), path.velocity[k],
                                  path.acceleration[k], g.stiffness.ravel(), g.damping.ravel(), [g.null_damping]])
        done = subprocess.run([str(exe)], input=" ".join(repr(float(x)) for x in numbers), capture_output=True,
                              text=True, check=True, timeout=60)
        tau = np.array([float(x) for x in done.stdout.split()])
        ours = cart.control(q, qd, cart.form_kinematics(f, path.frame), table_inverse(f, r), path, k, g)
        truth = cart.control(q, qd, cart.pinocchio_kinematics(r, path.frame), exact_inverse(r), path, k, g)
        np.testing.assert_allclose(tau, ours, rtol=1e-9, atol=1e-9)
        assert np.all(np.abs(tau - truth) <= bound + 1e-6), (tau - truth, bound)
        assert np.abs(tau).max() > 1.0  # a torque that carries the arm, not a vacuous zero

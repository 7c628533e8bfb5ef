"""`cstab fit` through the real CLI: simulated logs of a perturbed UR5 with friction and noise, whose
truth is known; the fitted robot compiled, written, read back, evaluated, compiled as C and reused
as ROBOT; bad logs refused with one-line errors, a prior that misses far more than the fit warned
of as another robot's."""

from __future__ import annotations

import functools
import json
import math
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from cbuild import compile_harness, run_parts_harness
from conftest import eval_values, run_cli

from cstab import load
from cstab.fit import consistency
from cstab.fit.excitation import excitation, simulated_log
from cstab.fit.identify import body_parameters, load_fitted, with_parameters
from cstab.fit.motion import Log, columns
from cstab.model.dynamics import Dynamics
from cstab.model.friction import Friction
from cstab.model.robots import load_robot
from cstab.resources import data_dir

# One worker runs this module (pytest-xdist --dist loadgroup): the fitted UR5 and its truth are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("fit")

NOISE = 0.01  # of each joint's RMS torque


@functools.cache
def truth():
    """The UR5 with every body's parameters moved (log-Cholesky, so still consistent) and friction."""
    prior = load_robot("ur5")
    rng = np.random.default_rng(3)
    moved = np.array([consistency.from_theta(consistency.to_theta(consistency.nearest_consistent(p))
                                             + rng.normal(0, 0.15, 10)) for p in body_parameters(prior)])
    n = prior.dof
    friction = Friction(rng.uniform(0.1, 1.0, n), rng.uniform(0.2, 2.0, n), rng.uniform(-0.5, 0.5, n),
                        np.full(n, 0.01))
    return with_parameters(prior, moved, friction)


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """(directory, clean torques, output of the fit) of a 20 s log at 200 Hz without qdd columns."""
    d = tmp_path_factory.mktemp("fit")
    clean = simulated_log(truth(), d / "log.csv", seconds=20, rate=200, seed=1, noise=NOISE, accelerations=False)
    result = run_cli("fit", "ur5", "--data", d / "log.csv", "--max-error", "1%", "-o", d / "ur5_fit.h5", ok=True)
    return d, clean, result.output


def test_fit_recovers_the_true_torques_within_the_noise_on_held_out_data(fitted):
    d, clean, _ = fitted
    robot = load_fitted(d / "ur5_fit.h5")
    t, q, qd, qdd = excitation(truth(), 20, 200, seed=1)
    cut = int(round(len(t) * 0.7))
    predicted = Dynamics(robot).torque(q[cut:], qd[cut:], qdd[cut:])  # with the fitted friction
    error = np.sqrt(np.mean((predicted - clean[cut:]) ** 2, axis=0))
    noise = NOISE * np.sqrt(np.mean(clean**2, axis=0))
    assert np.all(error <= noise), (error, noise)
    prior = Dynamics(load_robot("ur5")).torque(q[cut:], qd[cut:], qdd[cut:])
    assert np.all(error <= 0.05 * np.sqrt(np.mean((prior - clean[cut:]) ** 2, axis=0)))  # 20x better than the prior


def test_fit_recovers_the_friction_and_keeps_every_body_physically_consistent(fitted):
    d, _, _ = fitted
    robot = load_fitted(d / "ur5_fit.h5")
    true = truth().friction
    assert np.allclose(robot.friction.viscous, true.viscous, atol=0.05)
    assert np.allclose(robot.friction.coulomb, true.coulomb, atol=0.05)
    assert np.allclose(robot.friction.offset, true.offset, atol=0.05)
    assert all(consistency.consistent(p) for p in body_parameters(robot))
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (50, robot.dof))
    import pinocchio as pin

    data = robot.model.createData()
    for row in q:
        mass = pin.crba(robot.model, data, robot.configuration(row[None])[:, 0])
        assert np.linalg.eigvalsh(0.5 * (mass + mass.T)).min() > 0


def test_fit_summary_states_the_filter_the_residuals_and_the_baselines(fitted):
    d, _, text = fitted
    assert "Savitzky-Golay derivative of qd" in text
    assert "residual RMS per joint" in text and "held out" in text
    report = json.loads(run_cli("inspect", d / "ur5_fit.h5", "--format", "json", ok=True).output)
    rms = report["fit"]["rms"]
    held, baseline, prior = (np.array(rms[k]) for k in ("held_out", "least_squares_held_out", "prior_held_out"))
    assert np.all(held <= 1.25 * baseline)  # the bar: within 1.25x plain least squares
    assert np.all(held <= 0.5 * prior)
    assert report["fit"]["condition"] < 1e4 and report["fit"]["unexcited"] == []
    assert set(report["friction"]) == {"viscous", "coulomb", "offset", "smoothing"}
    assert all(consistency.consistent(np.array(p)) for p in report["fit"]["parameters"])
    assert np.array(report["fit"]["parameters"]).shape == (6, 10)
    jsonschema.validate(report, json.loads((data_dir("schemas") / "inspect.schema.json").read_text()))
    text = run_cli("inspect", d / "ur5_fit.h5", ok=True).output
    assert "fit " in text and "friction" in text and "certified bound" in text  # beside the certified error


def test_fitted_form_writes_the_schema_and_reads_back_with_its_friction(fitted):
    from cstab.files import hdf5

    d, _, _ = fitted
    form = load(d / "ur5_fit.h5")
    assert form.provenance.friction is not None and form.provenance.identified is not None
    schema = json.loads((data_dir("schemas") / f"{form.kind}.schema.json").read_text())
    jsonschema.validate(hdf5.describe(d / "ur5_fit.h5"), schema)
    hdf5.write(form, d / "again.h5")
    assert (d / "again.h5").read_bytes() == (d / "ur5_fit.h5").read_bytes()


def test_eval_of_a_fitted_form_includes_its_friction(fitted):
    d, _, _ = fitted
    form = load(d / "ur5_fit.h5")
    q = np.array([0.1, -1.0, 1.2, 0.3, -0.4, 0.5])
    for qd in (np.full(6, 0.8), np.full(6, -0.8)):
        out = run_cli("eval", d / "ur5_fit.h5", "--q", ",".join(map(str, q)), "--qd", ",".join(map(str, qd)),
                      ok=True).output
        tau = eval_values(out)[0]
        rigid = form.torque(q, qd, np.zeros(6)) - form.provenance.friction.torque(qd[None])[0]
        assert np.allclose(tau - rigid, form.provenance.friction.torque(qd[None])[0], atol=1e-9)


@pytest.mark.parametrize("method,real", [("compute", "double"), ("compute", "float"), ("plan", "double")])
def test_fitted_header_adds_the_friction_as_python_does(fitted, tmp_path, method, real):
    d, _, _ = fitted
    header = tmp_path / "ur5.h"
    if method == "plan":  # the plan once, as HDF5, and its header from it (the compute cases write theirs with -o x.h)
        from cstab.cgen import generate

        plan = _plan_of(d, tmp_path)
        header.write_text(generate(plan, name="ur5", real=real))
    else:
        run_cli("build", d / "ur5_fit.h5", "--max-error", "1%", "--method", method, "--real", real, "-o", header, "-q",
                ok=True)
    text = header.read_text()
    assert "joint friction identified by cstab fit" in text
    exe = compile_harness(tmp_path / "c", text, "cstab_ur5", 6, parts=("torque", "gravity", "friction"))
    robot = load_fitted(d / "ur5_fit.h5")
    from cstab.model.sampling import sample_states

    q, qd, qdd = sample_states(robot, 40, seed=2)
    out = run_parts_harness(exe, q, qd, qdd, ("torque", "gravity", "friction"))
    tau = out["torque"]
    friction = load(d / "ur5_fit.h5").friction(qd)  # its own function; the torque adds it, gravity does not
    assert np.abs(out["friction"] - friction).max() <= (1e-12 if real == "double" else 1e-5) * np.abs(friction).max()
    form = load(d / "ur5_fit.h5") if method == "compute" else plan
    gravity = form.gravity(q)
    assert np.abs(out["gravity"] - gravity).max() <= (1e-9 if real == "double" else 2e-4) * np.abs(gravity).max()
    expected = form.torque(q, qd, qdd)
    assert np.abs(tau - expected).max() <= (1e-9 if real == "double" else 2e-4) * np.abs(expected).max()
    if real == "double":
        assert np.abs(tau - Dynamics(robot).torque(q, qd, qdd)).max() <= 1.5 * 0.01 * np.abs(expected).max()


def _plan_of(d: Path, tmp_path: Path):
    run_cli("build", d / "ur5_fit.h5", "--max-error", "1%", "--method", "plan", "-o", tmp_path / "p.h5", "-q", ok=True)
    return load(tmp_path / "p.h5")


def test_a_fitted_robot_file_is_a_robot_for_build_report_and_simulate(fitted, tmp_path):
    d, _, _ = fitted
    out = run_cli("build", d / "ur5_fit.h5", "--method", "plan", "--max-error", "2%", "-o", tmp_path / "p.h5",
                  "-q", ok=True)
    assert out.exit_code == 0 and load(tmp_path / "p.h5").provenance.friction is not None
    report = run_cli("report", d / "ur5_fit.h5", "--sweep", "4", "--samples", "30", "--target", "none", "--format",
                     "json", "-q", ok=True)
    assert json.loads(report.output)["robot"] == "ur5" and json.loads(report.output)["source"].startswith("fit:")
    sim = run_cli("simulate", d / "ur5_fit.h5", "--table", d / "ur5_fit.h5", "--controllers", "pd,inverse", "--speed",
                  "4", "--dt", "0.002", "--substeps", "1", "--format", "json", "-q", ok=True)
    data = json.loads(sim.output)
    assert max(data["inverse"]["max"]) < max(data["pd"]["max"])
    refused = run_cli("build", d / "ur5_fit.h5", "--lock", "wrist_3_joint=0")
    assert refused.exit_code == 1 and "keeps the options it was fitted with" in refused.output


def test_recorded_accelerations_are_used_as_given(tmp_path):
    simulated_log(truth(), tmp_path / "log.csv", seconds=8, rate=200, seed=5, noise=0.0, accelerations=True)
    out = run_cli("fit", "ur5", "--data", tmp_path / "log.csv", "--method", "compute", "-o", tmp_path / "f.h5",
                  ok=True).output
    assert "qdd as recorded (no filtering)" in out
    rms = json.loads(run_cli("inspect", tmp_path / "f.h5", "--format", "json", ok=True).output)["fit"]["rms"]
    held, prior = np.array(rms["held_out"]), np.array(rms["prior_held_out"])
    assert np.all(held <= 1e-3 * prior)  # noise-free, exact accelerations: the truth, up to the pull to the prior


def _write(path: Path, header: list[str], rows: np.ndarray) -> Path:
    path.write_text(",".join(header) + "\n" + "\n".join(",".join(repr(float(x)) for x in r) for r in rows) + "\n")
    return path


def _log_rows(seconds: float = 4, rate: float = 100) -> tuple[list[str], np.ndarray]:
    t, q, qd, qdd = excitation(load_robot("ur5"), seconds, rate, seed=9)
    tau = Dynamics(load_robot("ur5")).torque(q, qd, qdd)
    return columns(6, False), np.hstack([t[:, None], q, qd, tau])


@pytest.mark.parametrize("case,pattern", [
    ("missing", r"missing columns qd6, tau1"),
    ("time", r"log.csv:5: time 0\.01 s does not increase \(previous row 0\.02 s\)"),
    ("nan", r"q3 is nan"),
    ("degrees", r"look like degrees"),
    ("still", r"excites too little: the condition number .* is (inf|[0-9.e+]+)"),
    ("short", r"a fit of 78 parameters needs many more"),
    ("holdout", r"--holdout 1.5: give a fraction between 0 and 1"),
    ("gap", r"log.csv:12: a gap of 1.01 s in the recording \(101x the median step\).*qdd1..qdd6 columns"),
])
def test_bad_logs_get_one_line_errors(tmp_path, case, pattern):
    header, rows = _log_rows()
    if case == "missing":
        header, rows = [h for h in header if h not in ("qd6", "tau1")], np.delete(rows, [12, 13], axis=1)
    elif case == "time":
        rows[3, 0] = rows[1, 0]
    elif case == "nan":
        rows[7, 3] = math.nan
    elif case == "degrees":
        rows[:, 1:7] = np.degrees(rows[:, 1:7]) * 8  # spans over 40 pi: degrees on a periodic joint
    elif case == "still":
        rows[:, 1:7] = rows[0, 1:7]
        rows[:, 7:13] = 0.0
    elif case == "short":
        rows = rows[:60]
    elif case == "gap":
        rows[10:, 0] += 1.0
    extra = ["--holdout", "1.5"] if case == "holdout" else []
    result = run_cli("fit", "ur5", "--data", _write(tmp_path / "log.csv", header, rows), "-o", tmp_path / "f.h5",
                     *extra)
    assert result.exit_code == 1, result.output
    lines = [line for line in result.output.splitlines() if line.startswith("Error")]
    assert len(lines) == 1 and "Traceback" not in result.output
    import re

    assert re.search(pattern, lines[0]), lines[0]
    assert not (tmp_path / "f.h5").exists()  # nothing half-written


def test_fit_runs_as_a_real_subprocess(tmp_path):
    simulated_log(truth(), tmp_path / "log.csv", seconds=6, rate=100, seed=4, noise=0.01, accelerations=False)
    done = subprocess.run([sys.executable, "-m", "cstab", "fit", "ur5", "--data", str(tmp_path / "log.csv"),
                           "--max-error", "2%", "--method", "compute", "-o", str(tmp_path / "f.h"), "-q"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "joint friction identified by cstab fit" in (tmp_path / "f.h").read_text()


def test_friction_columns_reproduce_the_friction_torque():
    rng = np.random.default_rng(1)
    fr = Friction(rng.uniform(0, 1, 3), rng.uniform(0, 1, 3), rng.uniform(-1, 1, 3), np.full(3, 0.02))
    qd = rng.normal(size=(20, 3))
    assert np.allclose(fr.columns(qd) @ fr.parameters(), fr.torque(qd), atol=1e-14)
    assert np.all(np.abs(fr.torque(np.zeros((1, 3))) - fr.offset) == 0)  # the smooth sign of 0 is 0


def test_log_split_keeps_time_order():
    t = np.arange(10.0)
    log = Log(t, t[:, None], t[:, None], t[:, None], t[:, None], "x", "")
    train, test = log.split(0.3)
    assert len(train) == 7 and len(test) == 3 and train.t[-1] < test.t[0]


def test_directions_the_data_hardly_excite_are_reported_and_kept_at_the_prior(tmp_path):
    """The last wrist barely moves: its friction is weakly excited and listed; the rest is still fitted."""
    r = truth()
    t, q, qd, qdd = excitation(r, 10, 100, seed=6)
    q[:, 5], qd[:, 5], qdd[:, 5] = 1e-4 * np.sin(t), 1e-4 * np.cos(t), -1e-4 * np.sin(t)
    tau = Dynamics(r).torque(q, qd, qdd)
    log = _write(tmp_path / "log.csv", columns(6, True), np.hstack([t[:, None], q, qd, qdd, tau]))
    run_cli("fit", "ur5", "--data", log, "--method", "compute", "-o", tmp_path / "f.h5", ok=True)
    fit = json.loads(run_cli("inspect", tmp_path / "f.h5", "--format", "json", ok=True).output)["fit"]
    assert fit["unexcited"] and all("joint 6" in d for d in fit["unexcited"])  # its friction, nothing else
    assert fit["condition"] > 100  # worse conditioned than a full excitation, and still fitted
    assert max(fit["rms"]["held_out"]) <= 1e-3 * max(fit["rms"]["prior_held_out"])


def test_jittery_time_steps_are_resampled_and_the_window_is_stated(tmp_path):
    r = truth()
    t, q, qd, qdd = excitation(r, 8, 200, seed=8)
    t = t + np.random.default_rng(2).uniform(-0.4, 0.4, len(t)) / 200  # +-40% of the step
    t[0] = 0.0
    tau = Dynamics(r).torque(q, qd, qdd)
    log = _write(tmp_path / "log.csv", columns(6, False), np.hstack([t[:, None], q, qd, tau]))
    out = run_cli("fit", "ur5", "--data", log, "--window", "0.03", "--method", "compute", "-o", tmp_path / "f.h5",
                  ok=True).output
    assert "resampled linearly to a uniform 0.00499 s" in out and "7 samples = 0.0349 s" in out


def test_a_fit_whose_prior_misses_far_more_than_the_fit_warns_of_another_robot():
    from cstab.cli.fit import warn_if_another_robot
    from cstab.model.robots import load_robot

    said = []

    class Ctx:
        def warn(self, message):
            said.append(message)

    r = load_robot("rod3")
    warn_if_another_robot(Ctx(), r, {"prior_held_out": [0.1, 38.9, 1.0], "held_out": [0.1, 0.42, 0.9]})
    assert len(said) == 1 and "theta2" in said[0] and "another robot" in said[0]
    warn_if_another_robot(Ctx(), r, {"prior_held_out": [0.5, 2.0, 1.0], "held_out": [0.1, 0.42, 0.9]})
    assert len(said) == 1

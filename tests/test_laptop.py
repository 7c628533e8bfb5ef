"""A new user's defaults and conventions: grids sized to fit, a fast report, `cstab excite`, one CSV
rule, eval --mode, --method grid with --max-error, did-you-mean, the report's and simulate's
wording and figures."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import eval_values, exact, robot, run_cli

from cstab import load
from cstab.forms.grid.axes import uniform
from cstab.forms.grid.build import DEFAULT_MAX_SIZE, fitting_resolution
from cstab.model.coefficients import CoefficientSet


# --- a grid's size: chosen to fit unless --resolution says ------------------------------------
@pytest.mark.parametrize("name, gone, m", [("ur5", {0}, 8), ("panda", set(), 3)])
def test_the_default_resolution_is_the_largest_that_fits_64_mib(name, gone, m):
    r = robot(name)
    node = CoefficientSet(r.dof).size * 8
    assert fitting_resolution(r, (), gone, node, DEFAULT_MAX_SIZE) == m
    assert uniform(r.joints, m, gone).size * node <= DEFAULT_MAX_SIZE < uniform(r.joints, m + 1, gone).size * node


def test_build_without_resolution_fits_max_size_and_says_so(fresh_dir):
    res = run_cli("build", "rod3", "-o", "t.h5", "--max-size", "1MiB")
    assert res.exit_code == 0, res.output
    m = int(re.search(r"resolution M = (\d+): the largest", res.stderr).group(1))
    assert "--max-error 1%" in res.stderr and "certified bound" in res.stdout
    said = float(re.search(r"certified within ([\d.e+-]+) N·m or N \(linear", res.stderr).group(1))
    assert said == pytest.approx(max(load("t.h5").certified_error("linear")), rel=1e-2)
    t = load("t.h5")
    assert {a.sections for a in t.grid.axes} == {m} and Path("t.h5").stat().st_size <= 2**20
    assert run_cli("build", "rod3", "-o", "u.h5", "--resolution", "4", "--max-size", "1MiB").exit_code == 1
    header = run_cli("build", "rod3", "-o", "t.h", "--max-size", "256KiB")
    assert header.exit_code == 0 and Path("t.h").stat().st_size <= 256 * 1024  # a header's printed numbers
    big = run_cli("build", "rod3", "-o", "u.h5", "--max-size", "300MiB")
    assert big.exit_code == 1 and "needs an explicit --resolution" in big.output and not Path("u.h5").exists()


def test_fit_without_max_error_builds_a_grid_that_fits_on_a_seven_joint_arm(fresh_dir):
    lock = ["--lock", "panda_finger_joint1=0", "--lock", "panda_finger_joint2=0"]
    run_cli("excite", "panda", *lock, "--simulate", "--seconds", "4", "--rate", "100", "-o", "log.csv", ok=True)
    res = run_cli("fit", "panda", *lock, "--data", "log.csv", "-o", "fit.h5", "--holdout", "0.2")
    assert res.exit_code == 0, res.output
    assert re.search(r"resolution M = \d+: the largest", res.stderr) and Path("fit.h5").stat().st_size <= DEFAULT_MAX_SIZE


def test_report_defaults_to_a_resolution_a_laptop_builds_in_seconds(fresh_dir):
    data = json.loads(run_cli("report", "rod3", "--samples", "50", "--target", "none", "--format", "json",
                              ok=True).stdout)
    assert [r["resolution"] for r in data["results"]] == [8]


# --- cstab excite: the trajectory to record, and its simulated log ------------------------------
def test_excite_stays_within_ranges_velocity_and_acceleration_limits(fresh_dir):
    run_cli("excite", "ur5", "-o", "traj.csv", "--seconds", "3", "--rate", "200", ok=True)
    text = Path("traj.csv").read_text().splitlines()
    assert text[0].startswith("#") and text[1].split(",")[:3] == ["t", "q1", "q2"]
    data = np.array([[float(x) for x in line.split(",")] for line in text[2:]])
    r = robot("ur5")
    q, qd, qdd = data[:, 1:7], data[:, 7:13], data[:, 13:19]
    lower, upper = np.array([j.lower for j in r.joints]), np.array([j.upper for j in r.joints])
    assert len(data) == 600 and np.all(q >= lower) and np.all(q <= upper)
    assert np.all(np.abs(qd) <= 0.7 * np.array([j.velocity for j in r.joints]) + 1e-9)
    assert np.all(np.abs(qdd) <= 0.7 * np.array([j.acceleration for j in r.joints]) + 1e-9)
    assert np.allclose(np.gradient(q, data[:, 0], axis=0)[5:-5], qd[5:-5], atol=2e-3)  # consistent derivatives
    run_cli("excite", "rod3", "-o", "rod3.csv", "--seconds", "2", "--rate", "100", ok=True)
    sim = run_cli("simulate", "rod3", "--trajectory", "rod3.csv", "--controllers", "pd", "--format", "json")
    assert sim.exit_code == 0, sim.output  # the trajectory plays, header and all


def test_excite_simulate_writes_a_log_the_fit_recovers(fresh_dir):
    run_cli("excite", "rod3", "--simulate", "--noise", "0", "--friction", "0.2,0.3", "--seconds", "6", "--rate",
            "200", "-o", "log.csv", ok=True)
    lines = Path("log.csv").read_text().splitlines()
    assert lines[1] == "t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3,tau1,tau2,tau3"
    data = np.array([[float(x) for x in line.split(",")] for line in lines[2:]])
    q, qd, qdd, tau = data[:, 1:4], data[:, 4:7], data[:, 7:10], data[:, 10:13]
    friction = 0.2 * qd + 0.3 * qd / (np.abs(qd) + 0.01)
    assert np.allclose(tau, exact("rod3", q, qd, qdd) + friction, atol=1e-9)
    res = run_cli("fit", "rod3", "--data", "log.csv", "--max-error", "1%", "-o", "fit.h5", "--summary", "json")
    assert res.exit_code == 0, res.output
    got = json.loads(res.stdout)["friction"]
    assert got["viscous"] == pytest.approx([0.2] * 3, abs=0.02) and got["coulomb"] == pytest.approx([0.3] * 3, abs=0.02)


def test_excite_refuses_noise_without_simulate_and_bad_values(fresh_dir):
    assert "add --simulate" in run_cli("excite", "rod3", "--noise", "0.1", "-o", "x.csv").output
    assert "must be >= 0" in run_cli("excite", "rod3", "--simulate", "--friction", "-1,0", "-o", "x.csv").output
    assert "positive values" in run_cli("excite", "rod3", "--seconds", "0", "-o", "x.csv").output
    assert not Path("x.csv").exists()


# --- one CSV rule: an optional header naming the columns -------------------------------------
def test_eval_output_has_a_header_of_joint_names_and_reads_back_as_states(fresh_dir):
    run_cli("build", "rod3", "--resolution", "4", "-o", "t.h5", "-q", ok=True)
    out = run_cli("eval", "t.h5", "--q", "0.3,0.8,-0.4", ok=True).stdout
    assert out.splitlines()[0] == "theta1,theta2,theta3"
    matrix = run_cli("eval", "t.h5", "--q", "0.3,0.8,-0.4", "--quantity", "mass-matrix", ok=True).stdout
    assert matrix.splitlines()[0].split(",")[:2] == ["theta1:theta1", "theta1:theta2"]
    Path("s.csv").write_text("qd1,q1,q2,q3,qd2,qd3\n0.5,0.3,0.8,-0.4,-1,2\n")  # by name, in any order
    by_name = eval_values(run_cli("eval", "t.h5", "--states", "s.csv", ok=True).stdout)[0]
    assert by_name == pytest.approx(load("t.h5").torque([0.3, 0.8, -0.4], [0.5, -1, 2]), abs=1e-12)
    Path("bad.csv").write_text("a,b,c\n1,2,3\n")
    assert "names no column q1, q2, q3" in run_cli("eval", "t.h5", "--states", "bad.csv").output


def test_fit_log_and_trajectory_read_with_or_without_a_header(fresh_dir):
    run_cli("excite", "rod3", "--simulate", "--noise", "0", "--seconds", "4", "--rate", "100", "-o", "log.csv", ok=True)
    lines = Path("log.csv").read_text().splitlines()
    Path("bare.csv").write_text("\n".join(lines[2:]) + "\n")  # t, q, qd, qdd, tau by position
    a = json.loads(run_cli("fit", "rod3", "--data", "log.csv", "--max-error", "1%", "-o", "a.h5", "--summary", "json",
                           ok=True).stdout)
    b = json.loads(run_cli("fit", "rod3", "--data", "bare.csv", "--max-error", "1%", "-o", "b.h5", "--summary",
                           "json", ok=True).stdout)
    assert a["friction"] == b["friction"]
    traj = "t,q1,q2,q3\n" + "".join(f"{k / 100},{0.1 * k / 100},0.2,0.3\n" for k in range(50))
    Path("traj.csv").write_text(traj)
    assert run_cli("simulate", "rod3", "--trajectory", "traj.csv", "--controllers", "pd").exit_code == 0
    Path("traj.csv").write_text("x,y\n1,2\n")
    assert "names no column t, q1" in run_cli("simulate", "rod3", "--trajectory", "traj.csv").output


# --- eval --mode, and --interp an alias for grids -------------------------------------------
def test_eval_mode_evaluates_a_computed_form_in_float(fresh_dir):
    run_cli("build", "rod3", "--max-error", "1%", "--method", "compute", "-o", "c.h5", "-q", ok=True)
    q = [0.3, 0.8, -0.4]
    got = eval_values(run_cli("eval", "c.h5", "--q", ",".join(map(str, q)), "--mode", "float", ok=True).stdout)[0]
    assert np.array_equal(got, load("c.h5").torque(q, mode="float"))
    assert "does not interpolate; its modes are double, float" in run_cli("eval", "c.h5", "--q", "0,0,0", "--interp",
                                                                         "linear").output
    assert "default: linear" not in run_cli("eval", "--help").output
    run_cli("build", "rod3", "--resolution", "4", "-o", "t.h5", "-q", ok=True)
    assert "give one" in run_cli("eval", "t.h5", "--q", "0,0,0", "--interp", "cubic", "--mode", "linear").output


def test_coefficient_torque_takes_what_coefficient_values_returns(fresh_dir):
    run_cli("build", "rod3", "--resolution", "4", "-o", "t.h5", "-q", ok=True)
    t = load("t.h5")
    q, qd, qdd = np.array([[0.3, 0.8, -0.4]]), np.array([[0.5, -1, 2]]), np.array([[1, 0, -3.0]])
    ids, values = t.coefficient_values(q)
    assert np.allclose(t.coefficient_torque(ids, values, qd, qdd), t.torque(q, qd, qdd), atol=1e-12)
    assert np.allclose(t.coefficient_torque(ids, values), t.torque(q), atol=1e-12)


# --- --method grid with --max-error -------------------------------------------------------
def test_method_grid_with_max_error_builds_the_certified_grid(fresh_dir):
    res = run_cli("build", "rod3", "--method", "grid", "--max-error", "1%", "-o", "g.h5", "--summary", "json")
    assert res.exit_code == 0, res.output
    info = json.loads(res.stdout)
    t = load("g.h5")
    target = 0.01 * np.array([max(j.effort, 1e-12) if j.effort else np.inf for j in t.joints])
    bound = np.array(info["certified_error"]["linear"])
    assert np.all(bound <= np.minimum(target, np.array(t.tolerance) * 10) * (1 + 1e-9))
    rng = np.random.default_rng(3)
    r = robot("rod3")
    lo, hi = np.array([j.lower for j in r.joints]), np.array([j.upper for j in r.joints])
    v, a = np.array([j.velocity for j in r.joints]), np.array([j.acceleration for j in r.joints])
    q = rng.uniform(lo, hi, (300, 3))
    qd, qdd = rng.choice([-1, 1], (300, 3)) * v, rng.choice([-1, 1], (300, 3)) * a  # corners of the state box
    assert np.all(np.abs(t.torque(q, qd, qdd, "linear") - exact("rod3", q, qd, qdd)) <= bound)
    big = run_cli("build", "ur5", "--method", "grid", "--max-error", "1%", "-o", "u.h5")
    assert big.exit_code == 1 and re.search(r"linear needs M = [\d,]+ per joint", big.output)
    assert "derives M" in run_cli("build", "rod3", "--method", "grid", "--max-error", "1%", "--resolution", "4").output


# --- names: did you mean -------------------------------------------------------------------
def test_unknown_joint_names_suggest_the_closest_and_long_lists_are_cut(fresh_dir):
    assert "did you mean elbow_joint?" in run_cli("build", "ur5", "--range", "elbo=0:1").output
    out = run_cli("build", "panda", "--lock", "panda_finger_joint=0").output
    assert "did you mean panda_finger_joint" in out and len(out.strip().splitlines()) == 1


# --- the report's and simulate's wording and figures ------------------------------------------
def test_report_sweep_prints_the_forms_that_do_not_depend_on_m_once(fresh_dir):
    out = run_cli("report", "rod3", "--sweep", "2,4", "--samples", "50", "--target", "none", ok=True).stdout
    assert out.count("cstab computed  ") <= 2 and out.count("any M") == 1
    assert out.count("M = 2 ") == 1 and out.count("M = 4 ") == 1
    assert "configuration_space" not in out and "full_calculation" not in out


def test_report_plot_draws_the_computed_forms_beside_the_tables(fresh_dir, monkeypatch):
    import matplotlib.figure

    seen = {}

    def capture(fig, path, *args, **kwargs):
        ax = fig.axes[0]
        seen["labels"] = [t.get_text() for t in ax.get_legend().get_texts()]
        seen["title"] = ax.get_title()

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", capture)
    from cstab.analysis.report import measure, render

    data = measure.report(robot("rod3"), (2, 4), samples=50, target="none")
    render.plot(data, "r.png")
    assert any(label.startswith("cstab computed (") for label in seen["labels"])
    assert any(label.startswith("full calculation (") for label in seen["labels"])
    assert "0 bytes, exact" not in seen["title"]


def test_simulate_plot_draws_each_controller_in_its_own_style(fresh_dir, monkeypatch):
    import matplotlib.figure

    seen = {}

    def capture(fig, path, *args, **kwargs):
        Path(path).write_bytes(b"\x89PNG")
        seen["styles"] = [(line.get_linestyle(), line.get_linewidth()) for line in fig.axes[0].get_lines()
                          if line.get_label() in ("pd", "feedforward", "inverse", "exact")]

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", capture)
    run_cli("simulate", "rod1", "--plot", "s.png", ok=True)
    assert len(seen["styles"]) == 4 and len(set(seen["styles"])) == 4
    assert "Tracking error" in run_cli("simulate", "--help").output

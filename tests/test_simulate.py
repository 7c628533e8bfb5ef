"""cstab simulate: pole placement with an exact inverse, table error bounds, pd against inverse with
speed; refusals (another arm's table unless forced, a trajectory in degrees, a period the loop
cannot be stable at), its text with units and its plot, one style per controller."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import robot, run, run_cli
from test_plan import plan  # 1%, shared with the other modules

from cstab.analysis.simulate.closed_loop import (
    Trajectory,
    exact_inverse,
    make_plant,
    point_to_point,
    run_all,
)

# The closed-loop properties below hold at any stable control period: they are checked at 2 ms, the
# plant integrated (RK4) in 1 ms steps, a third of the work of the default 1 ms and 0.25 ms.
DT, SUBSTEPS = 2e-3, 2




def test_exact_inverse_gives_the_chosen_second_order_system():
    """Figure 10 with an exact inverse: e(t) = e0 (1 + w t) exp(-w t), the double pole at -w."""
    r = robot("rod3")
    omega, e0 = 10.0, np.array([0.0, 0.05, -0.08])
    t = np.arange(0.0, 1.0, 1e-3)
    target = np.tile([0.2, 0.6, -0.5], (len(t), 1))
    traj = Trajectory(t, target, np.zeros_like(target), np.zeros_like(target))
    from cstab.analysis.simulate.closed_loop import simulate

    res = simulate(r, exact_inverse(r), traj, make_plant(r), "exact", omega=omega, q0=target[0] - e0)
    expected = e0[None, :] * ((1 + omega * t) * np.exp(-omega * t))[:, None]
    assert np.abs(res["_error"] - expected).max() <= 0.02 * np.abs(e0).max()


def test_table_inverse_tracks_within_its_error_bound():
    """|e_table - e_exact| <= max ||M^-1|| * (torque error bound) / w^2 (impulse response of 1/(s+w)^2)."""
    r = robot("ur5")
    p = plan("ur5")
    traj = point_to_point(r, 1.0, DT)
    omega = 20.0
    res = run_all(r, p, traj, make_plant(r), ("inverse", "exact"), omega=omega, substeps=SUBSTEPS)
    data = r.model.createData()
    minv = max(np.abs(pin.computeMinverse(r.model, data, r.configuration(q[None])[:, 0])).sum(axis=1).max()
               for q in traj.q[::50])
    bound = minv * float(p.error_bound.max()) / omega**2
    gap = np.abs(res["inverse"]["_error"] - res["exact"]["_error"]).max()
    assert gap <= bound


@pytest.mark.parametrize("name", ["rod3", "ur5"])
def test_pd_degrades_with_speed_while_inverse_does_not(name):
    r = robot(name)
    out = {}
    for speed in (0.5, 2.0):
        res = run_all(r, plan(name), point_to_point(r, speed, DT), make_plant(r), ("pd", "inverse"), substeps=SUBSTEPS)
        out[speed] = {c: max(v["max"]) for c, v in res.items()}
    assert out[2.0]["pd"] > 3 * out[0.5]["pd"]
    assert out[2.0]["inverse"] < 0.1 * out[2.0]["pd"]
    assert out[0.5]["inverse"] < 0.1 * out[0.5]["pd"]


def test_mismatch_is_left_to_feedback():
    """With an unmodelled payload and friction the inverse controllers still beat the plain servo,
    and the mismatch is felt: the exact inverse tracks every joint at least 10x worse (RMS) than on
    the arm it models."""
    r = robot("rod3")
    traj = point_to_point(r, 1.0, DT)
    res = run_all(r, plan("rod3"), traj, make_plant(r, payload=0.5, viscous=0.3, coulomb=0.2),
                  ("pd", "inverse", "exact"), substeps=SUBSTEPS)
    worst = {c: max(v["max"]) for c, v in res.items()}
    assert worst["inverse"] < worst["pd"] and worst["exact"] < worst["pd"]
    modelled = run_all(r, plan("rod3"), traj, make_plant(r), ("exact",), substeps=SUBSTEPS)["exact"]
    assert np.all(np.array(res["exact"]["rms"]) >= 10 * np.array(modelled["rms"]))


def test_cli_json_csv_plot_and_table_check(fresh_dir):
    assert run_cli("build", "rod3", "--resolution", "16", "-o", "t.h5", "-q").exit_code == 0
    res = run_cli("simulate", "rod3", "--table", "t.h5", "--speed", "4", "--format", "json", "--plot", "s.png", "-q")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert list(data) == ["setup", "pd", "feedforward", "inverse", "exact"]
    for c in ("pd", "feedforward", "inverse", "exact"):
        assert set(data[c]) == {"rms", "max", "peak_torque", "effort_exceeded", "diverged"}
    assert (fresh_dir / "s.png").read_bytes()[:4] == b"\x89PNG"
    csv = run_cli("simulate", "rod1", "--format", "csv", "--controllers", "pd,inverse", "--speed", "4").stdout
    rows = csv.splitlines()
    assert rows[0] == ("controller,joint,rms_error,max_error,error_unit,peak_torque,torque_unit,effort_limit,"
                       "status") and len(rows) == 3
    assert all(r.split(",")[4] == "rad" and r.split(",")[6] == "N·m" and r.split(",")[-1] in ("ok", "EXCEEDED")
               for r in rows[1:])
    res = run_cli("simulate", "rod1", "--table", "t.h5")
    assert res.exit_code == 1 and "not the robot's" in res.output
    assert run_cli("simulate", "rod1", "--controllers", "lqr").exit_code == 1


def test_simulate_repeats_itself_to_the_byte(fresh_dir):
    """The same command twice, the table it builds by default included, prints the same bytes."""
    args = ["simulate", "rod3", "--controllers", "pd,inverse", "--speed", "4", "--format", "json", "-q"]
    first, second = run_cli(*args), run_cli(*args)
    assert first.exit_code == 0 and first.stdout == second.stdout and json.loads(first.stdout)["inverse"]["rms"]


def test_csv_trajectory(fresh_dir):
    t = np.linspace(0, 1, 101)
    q = np.stack([0.5 * np.sin(2 * np.pi * t)], axis=1)
    np.savetxt("traj.csv", np.hstack([t[:, None], q]), delimiter=",")
    res = run_cli("simulate", "rod1", "--trajectory", "traj.csv", "--format", "json", "-q")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["setup"]["duration"] == pytest.approx(1.0) and max(data["inverse"]["max"]) < max(data["pd"]["max"])
    for rows, message in (("0,1\n0,2\n", "need >= 3 rows"), ("0,1\n0,2\n0,3\n", "times must increase")):
        with open("bad.csv", "w") as f:
            f.write(rows)
        res = run_cli("simulate", "rod1", "--trajectory", "bad.csv")
        assert res.exit_code == 1 and message in res.output, rows


def test_simulate_plot_draws_each_controller_in_its_own_style(fresh_dir, monkeypatch):
    import matplotlib.figure

    seen = {}

    def capture(fig, path, *args, **kwargs):
        Path(path).write_bytes(b"\x89PNG")
        seen["styles"] = [(line.get_linestyle(), line.get_linewidth()) for line in fig.axes[0].get_lines()
                          if line.get_label() in ("pd", "feedforward", "inverse", "exact")]

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", capture)
    run_cli("simulate", "rod1", "--plot", "s.png", "--speed", "4", ok=True)
    assert len(seen["styles"]) == 4 and len(set(seen["styles"])) == 4
    assert "Tracking error" in run_cli("simulate", "--help").output


def test_simulate_text_keeps_columns_apart_with_units(fresh_dir):
    assert run("build", "rod1", "--max-error", "1%", "-o", "r.h5", "-q").exit_code == 0
    res = run("simulate", "rod1", "--controllers", "pd,exact", "--table", "r.h5", "-q")
    assert res.exit_code == 0, res.output
    rows = [line for line in res.output.splitlines() if line.startswith(("pd", "exact"))]
    assert rows and all(" rad " in r and " N·m " in r and "rad0" not in r for r in rows)


def test_simulate_refuses_a_table_built_for_another_robot_unless_forced(fresh_dir):
    """Refused naming --force; with --force the other arm's table is the inverse system: the run
    goes on, and tracks the heavier link at least 10x worse than the arm's own form does."""
    run_cli("build", "rod3", "--max-error", "1%", "-o", "rod3.h5", ok=True)
    res = run_cli("simulate", "rod3", "--param", "m2=2", "--table", "rod3.h5")
    assert res.exit_code == 1 and "was built for rod3" in res.output and "--force uses it anyway" in res.output
    args = ("simulate", "rod3", "--param", "m2=2", "--controllers", "inverse", "--speed", "4", "--format", "json")
    forced = run_cli(*args, "--table", "rod3.h5", "--force", ok=True)
    assert "was built for" not in forced.output
    data = json.loads(forced.stdout)
    assert data["setup"]["table"] == "rod3.h5" and not data["inverse"]["diverged"]
    own = json.loads(run_cli(*args, ok=True).stdout)  # the heavier rod3's own form, chosen at 1%
    assert own["setup"]["table"] == "plan --max-error 1%"
    assert data["inverse"]["rms"][1] > 10 * own["inverse"]["rms"][1]  # theta2: link 2, twice as heavy


def test_simulate_refuses_a_trajectory_in_degrees(fresh_dir):
    t = np.linspace(0, 2, 50)
    degrees = np.column_stack([30 * np.sin(t), 90 + 20 * np.sin(t), -45 + 0 * t, -30 + 0 * t, 0 * t, 20 + 0 * t])
    np.savetxt(fresh_dir / "deg.csv", np.column_stack([t, degrees]), delimiter=",")
    res = run_cli("simulate", "so100", "--trajectory", "deg.csv")
    assert res.exit_code == 1 and "--trajectory" in res.output and "degrees" in res.output


def test_simulate_refuses_a_control_period_the_loop_cannot_be_stable_at_and_never_prints_nan_as_ok():
    res = run_cli("simulate", "rod3", "--dt", "0.5")
    assert res.exit_code == 1 and "the largest dt is 0.025 s" in res.output and "Traceback" not in res.output
    from cstab.analysis.simulate.render import text
    from cstab.model.robots import load_robot

    r = load_robot("rod1")
    res = {"pd": {"rms": [np.nan], "max": [np.nan], "peak_torque": [np.nan], "effort_exceeded": [False],
                  "diverged": True}}
    setup = {"robot": "rod1", "table": "t", "trajectory": "x", "duration": 1.0, "dt": 1e-3, "substeps": 4,
             "omega": 20.0, "payload": 0.0, "viscous": 0.0, "coulomb": 0.0, "joints": r.joint_names}
    out = text(res, r, setup)
    assert " ok" not in out and "diverged" in out

"""cstab excite: the trajectory to record, within the joint ranges and the velocity and
acceleration limits, and with --simulate the log it would give, which cstab fit recovers; bad
values refused."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import exact, robot, run_cli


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

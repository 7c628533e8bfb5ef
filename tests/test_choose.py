"""Store or compute? `--max-error`'s candidates (forms/choose.py): one rule for every form's
candidacy (a float header whose bound exceeds the target is none), an exact target built and
why no grid is said, and --method grid: the grid whose certified bound meets the target, or the
M it would need."""

from __future__ import annotations

import json
import re

import numpy as np
from conftest import exact, robot, run_cli

from cstab import load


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


def test_a_float_header_whose_bound_exceeds_a_tiny_target_is_not_a_candidate(fresh_dir):
    res = run_cli("build", "ur5", "--max-error", "1e-9", "-o", "ur5.h")
    assert res.exit_code == 1 and "Traceback" not in res.output
    assert "plan: its certified error in float" in res.output and "compute: its certified error in float" in res.output
    assert not (fresh_dir / "ur5.h").exists()


def test_an_exact_target_builds_and_says_why_no_grid(fresh_dir):
    res = run_cli("build", "ur5", "--max-error", "0", "-o", "ur5.h5")
    assert res.exit_code == 0, res.output
    assert "an exact target (0) needs an infinitely fine grid" in res.output

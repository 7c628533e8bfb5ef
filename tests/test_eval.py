"""cstab eval: velocity and acceleration at rest unless given, the states outside the bounds
counted on stderr, --mode (a computed form in float), --interp only where a form interpolates."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import eval_values, run, run_cli

from cstab import load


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


def test_eval_defaults_velocity_and_acceleration_to_rest(rod3_table):
    res = run("eval", "t.h5", "--q", "0.3,0.8,-0.4")
    assert res.exit_code == 0, res.output
    tau = eval_values(res.output)[0]
    assert tau == pytest.approx(load("t.h5").torque([0.3, 0.8, -0.4], [0, 0, 0], [0, 0, 0]), abs=1e-12)


def test_eval_warns_with_the_count_of_states_outside_the_bounds(rod3_table):
    Path("s.csv").write_text("0.3,0.8,-0.4,0,0,0,0,0,0\n0.3,0.8,-0.4,0,0,90,0,0,0\n0.3,0.8,-0.4,0,0,0,0,0,900\n")
    res = run_cli("eval", "t.h5", "--states", "s.csv")
    assert res.exit_code == 0 and "2 of 3 states lie outside" in res.stderr and "outside" not in res.stdout

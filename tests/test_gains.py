"""cstab gains: the LQR gain K(q) tabulated on the configuration, against an independent Riccati
solve (SciPy, from Pinocchio's M and finite differences of its gravity), its closed loop, C, HDF5,
inspect, eval and the lqr and scheduled controllers of simulate."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest
from cbuild import C_FLAGS, CXX_FLAGS
from conftest import run_cli

from cstab.model.robots import load_robot
from cstab.reduce.target import Target

TARGET = 0.05


@pytest.fixture(scope="module")
def rod3_table():
    from cstab.forms.gains.build import build_gains
    from cstab.forms.gains.lqr import Weights

    r = load_robot("rod3")
    return r, build_gains(r, Weights.bryson(r), ("4",))


def independent_lqr(r, q, position=0.01, velocity=0.1, share=0.25):
    """K at q from SciPy's Riccati solver, M from crba and dg/dq by central differences of gravity."""
    import pinocchio as pin
    from scipy.linalg import solve_continuous_are

    n, data = r.dof, r.model.createData()
    config = r.configuration_of(q)
    mass = pin.crba(r.model, data, config)
    mass = np.triu(mass) + np.triu(mass, 1).T
    h, stiffness = 1e-6, np.zeros((n, n))
    for j in range(n):
        up, down = q.copy(), q.copy()
        up[j] += h
        down[j] -= h
        stiffness[:, j] = (pin.computeGeneralizedGravity(r.model, data, r.configuration_of(up))
                           - pin.computeGeneralizedGravity(r.model, data, r.configuration_of(down))) / (2 * h)
    inverse = np.linalg.inv(mass)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-inverse @ stiffness, np.zeros((n, n))]])
    B = np.vstack([np.zeros((n, n)), inverse])
    Q = np.diag(np.r_[np.full(n, position**-2), np.full(n, velocity**-2)])
    R = np.diag((share * np.array([j.effort for j in r.joints])) ** -2)
    return np.linalg.solve(R, B.T @ solve_continuous_are(A, B, Q, R)), A, B


def held_out(r, count=12, seed=99):
    rng = np.random.default_rng(seed)
    return rng.uniform([j.lower for j in r.joints], [j.upper for j in r.joints], (count, r.dof))


def test_each_row_matches_an_independent_lqr_within_5_percent_and_the_loop_is_stable_at_held_out_states(rod3_table):
    r, table = rod3_table
    assert [d.name for d in table.dropped] == ["theta1"]  # the base axis is parallel to gravity
    assert table.grid.joints == [1, 2]
    for q in held_out(r):
        truth, A, B = independent_lqr(r, q)
        K = table.gains(q)[0]
        assert K.shape == (3, 6)
        assert np.all(np.abs(K - truth).max(axis=1) <= TARGET * np.abs(truth).max(axis=1))
        assert np.linalg.eigvals(A - B @ K).real.max() < 0
    assert table.measured["margin"] < 0 and max(table.measured["row_error"]) <= TARGET


def test_a_table_whose_closed_loop_is_unstable_at_a_checked_state_is_refused_naming_it(monkeypatch):
    from cstab.errors import UnstableGains
    from cstab.forms.gains import build
    from cstab.forms.gains.lqr import Weights

    r = load_robot("double_pendulum", effort=("all=10",))
    monkeypatch.setattr(build, "closed_loop_margin", lambda robot, q, gains: np.where(np.arange(len(q)) == 3, 0.5, -1))
    with pytest.raises(UnstableGains, match=r"unstable at q = .*real part is 0\.5"):
        build.build_gains(r, Weights.bryson(r), ("2",))


def test_an_arm_without_effort_limits_is_refused_in_one_line_naming_effort():
    result = run_cli("gains", "double_pendulum", "-o", "x.h5")
    assert result.exit_code == 1 and "--effort" in result.output and "Traceback" not in result.output


def _compile(tmp_path, lang):
    compiler = shutil.which("cc" if lang == "c" else "c++")
    if compiler is None:
        pytest.skip("no C compiler")
    flags = C_FLAGS if lang == "c" else CXX_FLAGS
    exe = tmp_path / f"gains_{lang}"
    subprocess.run([compiler, *flags, "-x", "c" if lang == "c" else "c++", str(tmp_path / "main.c"), "-o", str(exe)],
                   check=True, capture_output=True, text=True, timeout=120)
    return exe


@pytest.mark.parametrize("lang", ["c", "c++"])
def test_the_header_compiles_beside_the_dynamics_header_and_gives_the_tables_gains(tmp_path, rod3_table, lang):
    from cstab.cgen import generate
    from cstab.forms.gains.c import generate as gains_header
    from cstab.forms.grid.build import build

    r, table = rod3_table
    grid = build(r, resolution=["2"], tolerance=Target.parse("0.1%"))[0]
    (tmp_path / "rod3.h").write_text(generate(grid, "rod3", real="double"))
    (tmp_path / "rod3_gains.h").write_text(gains_header(table, "rod3", "double", "rod3_gains.h"))
    q = held_out(r, 5)
    rows = "\n".join("    {" + ", ".join(repr(float(x)) for x in row) + "}," for row in q)
    (tmp_path / "main.c").write_text(f"""#define CSTAB_ROD3_IMPLEMENTATION
#define CSTAB_ROD3_GAINS_IMPLEMENTATION
#include "rod3.h"
#include "rod3_gains.h"
#include <stdio.h>
static const double states[5][3] = {{
{rows}
}};
int main(void)
{{
    int s, j;
    double K[CSTAB_ROD3_GAINS_ROWS * CSTAB_ROD3_GAINS_COLS], tau[3];
    const double zero[3] = {{0, 0, 0}};
    for (s = 0; s < 5; ++s) {{
        cstab_rod3_gains(states[s], K);
        cstab_rod3_torque(states[s], zero, zero, tau);
        for (j = 0; j < CSTAB_ROD3_GAINS_ROWS * CSTAB_ROD3_GAINS_COLS; ++j)
            printf("%.17g ", K[j]);
        printf("\\n");
    }}
    return 0;
}}
""")
    out = subprocess.run([str(_compile(tmp_path, lang))], check=True, capture_output=True, text=True).stdout
    got = np.array([[float(x) for x in line.split()] for line in out.splitlines()])
    assert np.allclose(got, table.gains(q).reshape(5, -1), rtol=1e-12, atol=1e-9)


def test_hdf5_round_trip_schema_inspect_and_eval_quantity_gains(tmp_path):
    import jsonschema

    from cstab import load
    from cstab.files.hdf5 import describe
    from cstab.resources import data_dir

    path = tmp_path / "g.h5"
    out = run_cli("gains", "rod3", "-o", path, "--resolution", "3", ok=True).output
    assert "measured at 64 held-out states (not certified)" in out and "closed loop stable" in out
    jsonschema.validate(describe(path), json.loads((data_dir("schemas") / "gains.schema.json").read_text()))
    table = load(path)
    q = np.array([0.1, 0.4, -0.7])
    assert table.gains(q).shape == (1, 3, 6)
    text = run_cli("inspect", path, ok=True).output
    assert "gains    LQR K(q), 3 x 6" in text and "theta2:3 x theta3:3 = 9 nodes" in text
    s = json.loads(run_cli("inspect", path, "--format", "json", ok=True).output)
    assert s["kind"] == "gains" and s["shape"] == [3, 6] and s["nodes"] == 9
    csv = run_cli("eval", path, "--q", "0.1,0.4,-0.7", "--quantity", "gains", ok=True).output.splitlines()
    assert csv[0].split(",")[:4] == ["theta1:q_theta1", "theta1:q_theta2", "theta1:q_theta3", "theta1:qd_theta1"]
    assert np.allclose([float(x) for x in csv[1].split(",")], table.gains(q).ravel(), rtol=1e-12)
    refused = run_cli("eval", path, "--q", "0.1,0.4,-0.7")
    assert refused.exit_code == 1 and "--quantity gains" in refused.output


def test_simulate_with_gains_runs_lqr_and_scheduled_and_refuses_an_unstable_control_period(tmp_path):
    gains = tmp_path / "g.h5"
    run_cli("gains", "rod3", "-o", gains, "--resolution", "3", "--torque-share", "0.1", ok=True)
    table = tmp_path / "rod3.h5"
    run_cli("build", "rod3", "--resolution", "4", "-o", table, ok=True)
    t = np.arange(0, 0.2, 0.01)
    rows = ["t,q1,q2,q3"] + [f"{x:g},{0.3 * np.sin(3 * x):.9g},{0.5 * x:.9g},{-0.2 * x:.9g}" for x in t]
    (tmp_path / "traj.csv").write_text("\n".join(rows) + "\n")
    out = run_cli("simulate", "rod3", "--table", table, "--gains", gains, "--trajectory", tmp_path / "traj.csv",
                  "--load", "1", "--controllers", "inverse,lqr,scheduled", "--format", "json", ok=True).output
    results = json.loads(out[out.index("{"):])
    assert {"inverse", "lqr", "scheduled"} <= set(results)
    assert not results["lqr"]["diverged"] and not results["scheduled"]["diverged"]
    assert results["lqr"]["rms"] != results["scheduled"]["rms"]  # the looked-up gain is not the nominal one
    unstable = tmp_path / "u.h5"
    run_cli("gains", "rod3", "-o", unstable, "--resolution", "1", ok=True)
    refused = run_cli("simulate", "rod3", "--table", table, "--gains", unstable, "--trajectory", tmp_path / "traj.csv")
    assert refused.exit_code == 1 and "spectral radius" in refused.output and "--dt" in refused.output
    assert "--gains" in run_cli("simulate", "rod3", "--table", table, "--controllers", "lqr").output

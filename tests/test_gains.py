"""cstab gains: the LQR gain K(q) tabulated on the configuration, against an independent Riccati
solve (SciPy, from Pinocchio's M and finite differences of its gravity), its closed loop, C, HDF5,
inspect, eval and the lqr and scheduled controllers of simulate."""

from __future__ import annotations

import json
import re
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


def test_simulate_with_gains_runs_lqr_and_scheduled_and_refuses_an_unstable_control_period_it_is_given(tmp_path):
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
    refused = run_cli("simulate", "rod3", "--table", table, "--gains", unstable, "--trajectory", tmp_path / "traj.csv",
                      "--dt", "1e-3")
    assert refused.exit_code == 1 and "spectral radius" in refused.output
    assert re.search(r"--dt [\d.e-]+ is the longest dt/2\^k at which it is stable", refused.output), refused.output
    assert "--gains" in run_cli("simulate", "rod3", "--table", table, "--controllers", "lqr").output


def test_simulate_with_gains_and_no_dt_runs_at_the_longest_halved_period_that_is_stable_and_says_so(tmp_path):
    from cstab.forms.gains.lqr import sampled_radius
    from cstab.reduce.economies import reference_values

    gains = tmp_path / "u.h5"
    run_cli("gains", "rod3", "-o", gains, "--resolution", "1", ok=True)  # stiff: unstable held over 1 ms
    table = tmp_path / "rod3.h5"
    run_cli("build", "rod3", "--resolution", "4", "-o", table, ok=True)
    (tmp_path / "traj.csv").write_text("t,q1,q2,q3\n0,0,0.1,0.2\n0.01,0,0.11,0.2\n0.02,0,0.12,0.2\n")
    result = run_cli("simulate", "rod3", "--table", table, "--gains", gains, "--trajectory", tmp_path / "traj.csv",
                     "--controllers", "lqr,scheduled", "--format", "json", ok=True)
    said = [line for line in result.stderr.splitlines() if line.startswith("--dt ")]
    assert len(said) == 1 and "the default 0.001 s halved" in said[0] and "spectral radius" in said[0], result.stderr
    dt = float(said[0].split()[1].rstrip(":"))
    assert json.loads(result.stdout)["setup"]["dt"] == dt
    r = load_robot("rod3")
    from cstab import load
    from cstab.analysis.simulate.closed_loop import table_gains

    nominal = table_gains(load(gains), r)[0]
    k = round(np.log2(1e-3 / dt))
    assert k >= 1 and dt == 1e-3 / 2**k
    assert sampled_radius(r, reference_values(r), nominal, dt) < 1 <= sampled_radius(r, reference_values(r), nominal,
                                                                                      2 * dt)


def test_node_counts_are_singular_at_one_node_in_every_output(tmp_path):
    from cstab.forms.gains.c import generate
    from cstab.forms.gains.table import nodes

    assert (nodes(1), nodes(9216)) == ("1 node", "9,216 nodes")
    path = tmp_path / "g.h5"
    result = run_cli("gains", "rod3", "-o", path, "--resolution", "1", ok=True)  # both axes periodic: 1 x 1
    from cstab import load

    texts = [result.output, run_cli("inspect", path, ok=True).output, generate(load(path), "rod3"), repr(load(path))]
    assert "= 1 node " in result.output and "= 1 node:" in result.output
    for text in texts:
        assert "1 nodes" not in text, text
    assert "= 1 node," in texts[1] and "= 1 node\n" in texts[2]


def test_the_resolution_search_meets_the_goal_with_the_fewest_nodes_coarsens_and_keeps_to_its_budget():
    """choice.choose on a model whose error is the sum of each axis's c/s² (the leading order of
    linear interpolation): from one section, or from too many, the fewest nodes that meet the goal
    (rod3's two axes are periodic: nodes = sections); within a budget that cannot, the least error."""
    import itertools
    import math

    from cstab.forms.gains import choice

    class Model:
        robot = load_robot("rod3")

        def predict(self, sections):
            return 1.0 / sections[1] ** 2 + 0.25 / sections[2] ** 2

    options = [dict(zip((1, 2), p)) for p in itertools.product(choice.SECTIONS, repeat=2)]
    fewest = min(math.prod(p.values()) for p in options if Model().predict(p) <= 0.05)
    for start in ({1: 1, 2: 1}, {1: 32, 2: 32}):
        sections, err = choice.choose(Model(), start, [1, 2], 10_000, 0.05)
        assert err <= 0.05 and math.prod(sections.values()) == fewest == 24, sections  # 8 x 3 or 6 x 4
    sections, err = choice.choose(Model(), {1: 1, 2: 1}, [1, 2], 8, 0.05)
    assert choice.size(Model.robot, sections) <= 8
    assert err == min(Model().predict(p) for p in options if math.prod(p.values()) <= 8) > 0.05


def test_a_target_beyond_the_node_budget_gives_the_table_within_it_its_measured_error_and_a_warning(tmp_path,
                                                                                                    monkeypatch):
    import jsonschema

    from cstab import load
    from cstab.files.hdf5 import describe
    from cstab.forms.gains import build
    from cstab.resources import data_dir

    monkeypatch.setattr(build, "TARGET", 0.001)
    monkeypatch.setattr(build, "MAX_NODES", 36)
    path = tmp_path / "g.h5"
    result = run_cli("gains", "rod3", "-o", path, ok=True)
    t = load(path)
    assert t.grid.size <= 36 and t.measured["budget"] == 36 and max(t.measured["row_error"]) > 0.001
    assert re.search(r"tabulating K over theta2:\d+ x theta3:\d+ = \d+ nodes?: [\d.]+ [KM]?i?B in float64, about "
                     r"[\d.e-]+ s at the [\d.e-]+ ms a Riccati solve took here", result.stderr), result.stderr
    jsonschema.validate(describe(path), json.loads((data_dir("schemas") / "gains.schema.json").read_text()))
    assert "warning: the table misses the 0.1% target: it needs more than the 36 nodes" in result.stderr
    assert f"{100 * max(t.measured['row_error']):.3g}%" in result.stdout


def test_the_help_states_the_node_budget():
    from cstab.forms.gains.build import MAX_NODES

    assert f"up to {MAX_NODES:,}" in " ".join(run_cli("gains", "--help", ok=True).output.split())


def test_a_target_beyond_the_finest_sections_says_so_not_that_it_needs_more_nodes(tmp_path, monkeypatch):
    """Where every axis is at the most sections the choice tries and the table still misses, the
    warning names that limit, not the node budget (which the table is far within)."""
    from cstab.forms.gains import build, choice

    monkeypatch.setattr(build, "TARGET", 1e-6)
    monkeypatch.setattr(build, "SECTIONS", (1, 2))
    monkeypatch.setattr(choice, "SECTIONS", (1, 2))
    result = run_cli("gains", "rod3", "-o", tmp_path / "g.h5", ok=True)
    assert "with every axis at the 2 sections cstab chooses at most without --resolution" in result.stderr
    assert "needs more than" not in result.stderr

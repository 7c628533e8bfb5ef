"""Plans (`cstab build --max-error`): exact expansions, error targets met (a tiny one with a printed
bound above what it measures), both writers, budgets."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from cbuild import compile_harness, run_harness
from closed_forms import rod3
from conftest import eval_values, exact, robot, run_cli

from cstab import load
from cstab.cgen import generate, header_bound
from cstab.errors import UnmetTarget
from cstab.files import hdf5
from cstab.forms.plan.compile import compile_plan
from cstab.model.robots import load_robot
from cstab.model.sampling import sample_states
from cstab.reduce.target import Target
from cstab.resources import data_dir

# One worker runs this module (pytest-xdist --dist loadgroup): its plans are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("plan")

PRISMATIC = """<?xml version="1.0"?>
<robot name="telescope">
  <link name="base"/>
  <joint name="swing" type="revolute"><parent link="base"/><child link="boom"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="80" velocity="2"/></joint>
  <link name="boom"><inertial><origin xyz="0 0 0.2"/><mass value="2"/><inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.005"/></inertial></link>
  <joint name="extend" type="prismatic"><parent link="boom"/><child link="slider"/><origin xyz="0 0 0.3"/><axis xyz="0 0.2 1"/>
    <limit lower="0" upper="0.5" effort="300" velocity="0.5"/></joint>
  <link name="slider"><inertial><origin xyz="0.05 0 0.1"/><mass value="1.5"/><inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.02" iyz="0" izz="0.003"/></inertial></link>
  <joint name="wrist" type="revolute"><parent link="slider"/><child link="tool"/><origin xyz="0 0 0.2"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="20" velocity="3"/></joint>
  <link name="tool"><inertial><origin xyz="0 0.05 0.05"/><mass value="0.5"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.002"/></inertial></link>
</robot>
"""


@functools.cache
def plan(name: str, target: str = "1%"):
    return compile_plan(robot(name), Target.parse(target))


@pytest.mark.parametrize("name", ["rod3", "ur5", "panda", "so101", "double_pendulum"])
def test_plan_meets_its_target_on_fresh_states(name):
    p = plan(name)
    r = robot(name)
    q, qd, qdd = sample_states(r, 1500, seed=12345)
    err = np.abs(p.torque(q, qd, qdd) - exact(name, q, qd, qdd)).max(axis=0)
    assert np.all(err <= p.tolerance) and np.all(err <= p.error_bound + 1e-9)
    assert np.all(p.error_bound <= p.tolerance * (1 + 1e-12))


def test_tight_target_is_exact_away_from_nodes():
    """With a tiny target the expansion reproduces rnea at arbitrary states (no grid, no interpolation)."""
    p = compile_plan(robot("ur5"), Target.parse("1e-9"))
    q, qd, qdd = sample_states(robot("ur5"), 500, seed=99)
    ref = exact("ur5", q, qd, qdd)
    assert np.abs(p.torque(q, qd, qdd) - ref).max() <= 1e-9 * np.abs(ref).max() + 6e-9


def test_rod3_plan_coefficients_equal_the_closed_forms():
    p = compile_plan(robot("rod3"), Target.parse("1e-10"))
    q = np.random.default_rng(5).uniform(-np.pi, np.pi, (50, 3))
    _, values = p.coefficient_values(q)
    names = [p.coefficients.name(*row) for row in p.ids]
    truth = [rod3(a) for a in q]
    for col, name in enumerate(names):
        expected = [row.get(name, 0.0) for row in truth]
        assert values[:, col] == pytest.approx(expected, abs=1e-9), name


def test_prismatic_joints_use_chebyshev_bases(tmp_path):
    path = tmp_path / "gantry.urdf"
    path.write_text(PRISMATIC)
    r = load_robot(str(path))
    p = compile_plan(r, Target.parse("0.5%"))
    assert {b.kind for b in p.bases} >= {"chebyshev", "trig"}
    q, qd, qdd = sample_states(r, 1000, seed=3)
    from cstab.model.dynamics import Dynamics

    err = np.abs(p.torque(q, qd, qdd) - Dynamics(r).torque(q, qd, qdd)).max(axis=0)
    assert np.all(err <= p.tolerance)


def test_ur5_plan_fits_a_microcontroller_and_beats_the_uniform_grid():
    """Issue target: at 1% of effort limits, at most 1 MiB and at least 20x smaller than the memo's grid."""
    p = plan("ur5")
    assert p.bytes <= 2**20
    from cstab.analysis.report.measure import uniform_equivalent

    u = uniform_equivalent(robot("ur5"), p)
    assert u["bytes_float32"] >= 20 * p.bytes
    assert u["sections"] >= 8


def test_plan_files_round_trip_and_match_the_schema(tmp_path):
    p = plan("ur5")
    hdf5.write(p, tmp_path / "a.h5")
    hdf5.write(p, tmp_path / "b.h5")
    assert (tmp_path / "a.h5").read_bytes() == (tmp_path / "b.h5").read_bytes()
    schema = json.loads((data_dir("schemas") / "plan.schema.json").read_text())
    jsonschema.validate(hdf5.describe(tmp_path / "a.h5"), schema)
    back = load(tmp_path / "a.h5")
    q, qd, qdd = sample_states(robot("ur5"), 50, seed=8)
    assert np.array_equal(back.torque(q, qd, qdd), p.torque(q, qd, qdd))
    assert back.bytes == p.bytes and back.measured == p.measured


@pytest.mark.parametrize("lang,real,rounding", [("c", "float", 3e-5), ("c++", "float", 3e-5), ("c", "double", 1e-12)])
def test_plan_header_runs_and_meets_the_target(tmp_path, lang, real, rounding):
    p = plan("ur5")
    exe = compile_harness(tmp_path, generate(p, name="ur5", real=real), "cstab_ur5", 6, lang)
    q, qd, qdd = sample_states(robot("ur5"), 400, seed=777)
    q, qd, qdd = (x.astype(np.float32).astype(np.float64) for x in (q, qd, qdd))
    got, inside = run_harness(exe, q, qd, qdd)
    ours = p.torque(q, qd, qdd)
    ref = exact("ur5", q, qd, qdd)
    assert np.abs(got - ours).max() <= rounding * np.abs(ref).max()
    assert np.all(np.abs(got - ref).max(axis=0) <= p.tolerance)
    assert np.all(inside == 1)


def test_plan_header_for_rod1_is_sin_exact(tmp_path):
    """The header's own sincos (no libm): rod1's gravity torque -k sin q to double rounding, wide range."""
    p = compile_plan(robot("rod1"), Target.parse("1e-9"))
    exe = compile_harness(tmp_path, generate(p, real="double"), "cstab_rod1", 1)
    q = np.linspace(-300.0, 300.0, 2001)[:, None]
    zero = np.zeros_like(q)
    got, _ = run_harness(exe, q, zero, zero)
    assert got[:, 0] == pytest.approx(-(9.81 / 2) * np.sin(q[:, 0]), abs=1e-11)


def test_budget_too_small_says_what_fits(fresh_dir):
    with pytest.raises(UnmetTarget, match=r"needs [\d,]+ bytes, over --budget 1,000; .* best worst-case error"):
        compile_plan(robot("ur5"), Target.parse("1%"), budget=1000)
    res = run_cli("build", "ur5", "--max-error", "1%", "--method", "plan", "--budget", "1000B", "-o", "p.h5")
    assert res.exit_code == 1 and "raise --budget" in res.output and not Path("p.h5").exists()


def test_cli_plan_build_inspect_eval(fresh_dir):
    res = run_cli("build", "rod3", "--max-error", "0.5%", "--method", "plan", "-o", "p.h5")
    assert res.exit_code == 0, res.output
    assert "exact trigonometric expansion" in res.output and "guaranteed bound" in res.output
    info = json.loads(run_cli("inspect", "p.h5", "--format", "json").output)
    jsonschema.validate(info, json.loads((data_dir("schemas") / "inspect.schema.json").read_text()))
    assert info["kind"] == "plan" and info["plan"]["terms"] > 0
    out = run_cli("eval", "p.h5", "--q", "0.3,0.8,-0.4", "--qd", "0.5,-1,2", "--qdd", "1,0,-3").output
    tau = eval_values(out)[0]
    ref = exact("rod3", [[0.3, 0.8, -0.4]], [[0.5, -1, 2]], [[1, 0, -3]])[0]
    assert np.all(np.abs(tau - ref) <= load("p.h5").tolerance)
    assert run_cli("build", "rod3", "--max-error", "1%", "--resolution", "4").exit_code == 1
    assert run_cli("build", "rod3", "--budget", "1KiB").exit_code == 1


def test_parallel_chains_get_cumulative_axes():
    """UR5's shoulder, elbow and wrist 1 turn about parallel axes: the plan uses q2, q2+q3, q2+q3+q4."""
    from cstab.model.expansion import parallel_chains

    r = robot("ur5")
    assert parallel_chains(r, [1, 2, 3, 4, 5]) == [(1, 2, 3)]
    sums = {b.joint: b.joints for b in plan("ur5").bases}
    assert sums[1] == (1,) and sums[2] == (1, 2) and sums[3] == (1, 2, 3) and sums[4] == (4,)
    assert plan("ur5").terms < 500  # against 855 in per-joint angles
    assert parallel_chains(robot("panda"), list(range(1, 7))) == []


def test_a_header_too_long_to_compile_is_refused_up_front(tmp_path, monkeypatch):
    """A plan whose straight-line torque is beyond what a compiler builds in minutes is refused
    before anything is written, with its size and what to do instead."""
    from conftest import run_cli

    import cstab.cli.build as build_command

    monkeypatch.setattr(build_command, "MAX_HEADER_OPERATIONS", 10)
    out = tmp_path / "rod3.h"
    result = run_cli("build", "rod3", "--method", "plan", "--max-error", "1%", "-o", out)
    assert result.exit_code == 1 and "operations of straight-line code" in result.output + result.stderr
    assert "--method compute" in result.output + result.stderr and not out.exists()
    assert run_cli("build", "rod3", "--method", "plan", "--max-error", "1%", "-o", tmp_path / "rod3.h5").exit_code == 0


def test_a_plan_whose_pruning_breaks_the_mass_matrix_prunes_its_terms_within_the_eigenvalue_bound():
    """500-2000 rad/s limits make the need (and so 1%) huge beside the inertia terms: pruned as the
    target allows, M is indefinite at a seeded state; the plan prunes M's terms within half of the
    exact M's (tight) eigenvalue bound instead, says so, its derived bound is positive and its M
    positive definite at fresh states, no eigenvalue below that bound."""
    r = load_robot(str(Path(__file__).parent / "urdf" / "fast_three_link.urdf"))
    p = compile_plan(r, Target.parse("1%"))
    assert p.notes and "pruned within 0.5 of the exact M's eigenvalue bound" in p.notes[0]
    bound = p.mass_matrix_eigenvalue_bound()
    assert bound is not None and bound >= 0.5 * p.eigenvalue_floor * (1 - 1e-9)
    q, _, _ = sample_states(r, 2000, seed=11)
    assert np.linalg.eigvalsh(p.mass_matrix(q)).min() >= bound


def test_a_plan_whose_mass_matrix_cannot_be_pruned_within_the_bound_keeps_every_inertia_term(monkeypatch):
    """The same arm with the exact M's bound taken as 1e-12 and every coefficient stored in float32: M's
    rounding alone is over half of it, so no pruning of M fits; every inertia term is kept, the note says so."""
    from cstab.forms.plan import compile as plan_compile

    monkeypatch.setattr(plan_compile, "robot_floor", lambda r, dyn: (1e-12, True))
    r = load_robot(str(Path(__file__).parent / "urdf" / "fast_three_link.urdf"))
    p = compile_plan(r, Target.parse("1%"), storage=("float32",))
    assert p.notes and "every inertia term is kept" in p.notes[0]
    q, qd, qdd = sample_states(r, 2000, seed=11)
    assert np.linalg.eigvalsh(p.mass_matrix(q)).min() > 0
    from cstab.model.dynamics import Dynamics

    err = np.abs(p.torque(q, qd, qdd) - Dynamics(r).torque(q, qd, qdd)).max(axis=0)
    assert np.all(err <= p.error_bound)


def test_the_readme_figures_of_the_panda_and_ur5_plans_are_what_the_plans_hold():
    """README (Plans): "On UR5 at 1%: 355 terms ...", "(Panda at 1%: N terms, B bytes, against UR5's 355)"."""
    text = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    import re

    terms, size, ur5 = re.search(r"\(Panda at 1%: ([\d,]+) terms, ([\d,]+) bytes, against UR5's (\d+)\)", text).groups()
    assert int(terms.replace(",", "")) == plan("panda").terms and int(size.replace(",", "")) == plan("panda").bytes
    assert int(ur5) == plan("ur5").terms == int(re.search(r"On UR5 at 1%: (\d+) terms", text).group(1))


def test_a_plan_at_a_tiny_target_prints_a_bound_above_what_it_measures_and_within_the_target():
    plan = compile_plan(robot("ur5"), Target.parse("1e-9"))
    bound = header_bound(plan, interp="exact", real="double")
    measured = np.maximum(plan.measured["samples"], plan.measured["held_out"])
    assert np.all(measured <= plan.certified_error()) and np.all(bound <= plan.tolerance)

"""Every printed number true at the edges (issue: truth at the edges): bounds never below what
cstab measures, one rule for every form's candidacy, no overflow at an exact target, the mass
matrix positive definite at every grid node, a computed form's bounds keyed by its modes."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import robot, run_cli, table

from cstab.cgen import header_bound
from cstab.forms.plan.compile import compile_plan
from cstab.model.coefficients import I
from cstab.reduce.target import Target


def test_a_float_header_whose_bound_exceeds_a_tiny_target_is_not_a_candidate(fresh_dir):
    res = run_cli("build", "ur5", "--max-error", "1e-9", "-o", "ur5.h")
    assert res.exit_code == 1 and "Traceback" not in res.output
    assert "plan: its certified error in float" in res.output and "compute: its certified error in float" in res.output
    assert not (fresh_dir / "ur5.h").exists()


def test_a_plan_at_a_tiny_target_prints_a_bound_above_what_it_measures_and_within_the_target():
    plan = compile_plan(robot("ur5"), Target.parse("1e-9"))
    bound = header_bound(plan, interp="exact", real="double")
    measured = np.maximum(plan.measured["samples"], plan.measured["held_out"])
    assert np.all(measured <= plan.certified_error()) and np.all(bound <= plan.tolerance)


def test_an_exact_target_builds_and_says_why_no_grid(fresh_dir):
    res = run_cli("build", "ur5", "--max-error", "0", "-o", "ur5.h5")
    assert res.exit_code == 0, res.output
    assert "an exact target (0) needs an infinitely fine grid" in res.output


def test_pruning_never_leaves_an_indefinite_mass_matrix_at_any_grid_node():
    """so101 at M = 8 pruned I_01 and I_03 into 3 indefinite nodes of 59,049; now every node's
    M is positive definite, so everywhere under nearest and linear look-up."""
    t = table("so101", ("8",), "0.1%")
    n = t.dof
    rows = np.asarray(t.data).reshape(t.grid.size, -1)
    tab = np.flatnonzero(t.status == 0)
    m = np.zeros((t.grid.size, n, n))
    for col, k in enumerate(tab):
        kind, i, j, _ = t.ids[k]
        if kind == I:
            m[:, i, j] = m[:, j, i] = rows[:, col]
    for k in np.flatnonzero((t.status == 1) & (t.ids[:, 0] == I)):
        _, i, j, _ = t.ids[k]
        m[:, i, j] = m[:, j, i] = t.constant[k]
    assert np.linalg.eigvalsh(m).min() > 0


def test_a_computed_forms_certified_error_is_keyed_by_its_modes(fresh_dir):
    run_cli("build", "rod3", "--max-error", "1%", "--method", "compute", "-o", "c.h5", ok=True)
    s = json.loads(run_cli("inspect", "c.h5", "--format", "json", ok=True).output)
    assert set(s["certified_error"]) == {"double", "float", "fixed32", "exact"}
    assert s["certified_error"]["exact"] == s["certified_error"]["double"]
    assert all(f > d for f, d in zip(s["certified_error"]["float"], s["certified_error"]["double"]) if d > 0)


@pytest.mark.parametrize("kind", ["compute", "plan"])
def test_a_computed_or_plan_header_wraps_a_periodic_joint_far_out_within_its_bound(tmp_path, kind):
    """At |q| near 1000 rad the float header's own sine and cosine were off beyond the printed bound
    while in_range() said 1, then in_range() said 0 there: now the header wraps the periodic joint
    (forms/wrap.py), so in_range() is 1 and the bound holds there as within the range; beyond the
    wrap's float limit state_in_range() is 0, and `cstab eval` warns beyond the double one."""
    from cbuild import compile_harness, run_parts_harness

    from cstab.cgen import generate
    from cstab.forms.computed.compile import compile_computation
    from cstab.forms.wrap import wrap_of

    r = robot("ur5")
    f = compile_computation(r, Target.parse("1%")) if kind == "compute" else compile_plan(r, Target.parse("1%"))
    exe = compile_harness(tmp_path, generate(f, name="ur5", real="float"), "cstab_ur5", r.dof)
    q, qd, qdd = (np.full((4, 6), 0.3) for _ in range(3))
    q[1, 1] = 1000.0
    q[2, 1] = -3.0
    q[3, 1] = 2 * wrap_of("float").limit
    out = run_parts_harness(exe, q, qd, qdd, ("torque",))
    assert out["in_range"].tolist() == [1, 1, 1, 1] and out["state_in_range"].tolist() == [1, 1, 1, 0]
    within = np.abs(out["torque"][:3] - f.torque(q[:3], qd[:3], qdd[:3]))
    assert np.all(within <= header_bound(f, interp="exact", real="float"))
    from cstab.files.hdf5 import write

    write(f, tmp_path / "f.h5")
    res = run_cli("eval", tmp_path / "f.h5", "--q", "0,1000,0,0,0,0")
    assert res.exit_code == 0 and "outside the joint ranges" not in res.output
    res = run_cli("eval", tmp_path / "f.h5", "--q", f"0,{2 * wrap_of('double').limit:g},0,0,0,0")
    assert res.exit_code == 0 and "outside the joint ranges" in res.output


def test_two_different_headers_of_one_prefix_in_one_translation_unit_are_an_error(tmp_path):
    import subprocess

    from cstab.cgen import generate
    from cstab.forms.computed.compile import compile_computation

    r = robot("rod3")
    (tmp_path / "a.h").write_text(generate(compile_computation(r, Target.parse("1%"))))
    (tmp_path / "b.h").write_text(generate(compile_plan(r, Target.parse("1%"))))
    (tmp_path / "twice.c").write_text('#include "a.h"\n#include "a.h"\nint main(void) { return 0; }\n')
    (tmp_path / "both.c").write_text('#include "a.h"\n#include "b.h"\nint main(void) { return 0; }\n')
    ok = subprocess.run(["cc", "-std=c99", "-Wall", "-Werror", "-c", "twice.c"], cwd=tmp_path, capture_output=True)
    bad = subprocess.run(["cc", "-std=c99", "-c", "both.c"], cwd=tmp_path, capture_output=True, text=True)
    assert ok.returncode == 0
    assert bad.returncode != 0 and "two different cstab headers with the prefix cstab_rod3" in bad.stderr
    assert "another --name" in bad.stderr


def test_a_robot_name_that_is_an_identifier_is_not_called_one_that_is_not(tmp_path):
    urdf = tmp_path / "UR.urdf"
    urdf.write_text('<?xml version="1.0"?><robot name="UR5"><link name="a"/><link name="b"><inertial><mass value="1"/>'
                    '<origin xyz="0.1 0 0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>'
                    '</inertial></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                    '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint></robot>')
    out = run_cli("build", urdf, "--max-error", "1%", "-o", tmp_path / "u.h", ok=True).output
    assert "robot name 'UR5' is not lower case; the header uses prefix cstab_ur5" in out
    assert "not a C identifier" not in out


@pytest.mark.parametrize("name,link,said", [("tiago_no_hand", "base_antenna_left_link", "so it is ignored"),
                                            ("hyq", "lf_foot", "a placeholder: used as given")])
def test_robots_with_a_bad_inertia_where_it_does_not_matter_load_with_a_warning(name, link, said):
    """tiago's antennas (fixed to the base, not positive semi-definite) are no part of any
    dynamics a table holds; hyq's feet (a placeholder inertia 1e-4 below the robot's, positive
    semi-definite) cannot make a mass matrix indefinite: both load, saying so."""
    from cstab.model.robots import load_robot

    r = load_robot(name, fixed_base=name == "hyq")  # hyq is a legged robot: its base bolted to the world
    assert any(w.startswith(f"link {link} ") and said in w for w in r.warnings), r.warnings
    q = np.zeros((1, r.dof))
    from cstab.model.dynamics import Dynamics

    dyn = Dynamics(r)
    m = dyn.coefficients.mass_matrix(dyn.evaluate(q), dyn.coefficients.ids)
    assert np.linalg.eigvalsh(m).min() > 0


def test_a_floating_base_robot_is_said_to_be_held_fixed_at_its_base():
    from cstab.errors import RobotError
    from cstab.model.robots import load_robot

    with pytest.raises(RobotError, match="talos is a floating-base robot.*--fixed-base"):
        load_robot("talos")
    talos = load_robot("talos", fixed_base=True)
    assert any(w.startswith("--fixed-base: talos is a floating-base robot") and "hanging from its base" in w
               for w in talos.warnings)
    assert not any("floating-base" in w for w in load_robot("ur5").warnings + load_robot("kinova").warnings)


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

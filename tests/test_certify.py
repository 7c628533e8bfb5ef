"""Certified errors hold at adversarial states, and are useful: on robots no other test names."""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest
from conftest import adversarial_states, eval_values, on_nodes, run_cli
from random_robots import scratch
from test_compute import chain, computed, telescope

from cstab.forms.grid.build import build
from cstab.model.dynamics import Dynamics
from cstab.model.robots import load_robot
from cstab.reduce.target import Target

# One worker runs this module (pytest-xdist --dist loadgroup): the chain's, telescope's and tilting arm's forms and grids are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("certify")

# A 4-link planar arm on a base that rolls +-0.25 rad: its worst case needs the arm stretched.
TILTING = """<?xml version="1.0"?>
<robot name="tilting">
  <link name="world"/>
  <joint name="roll" type="revolute"><parent link="world"/><child link="base"/><axis xyz="1 0 0"/>
    <limit lower="-0.25" upper="0.25" effort="200" velocity="0.01"/></joint>
  <link name="base"><inertial><origin xyz="0 0 0.05"/><mass value="3"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
""" + "".join(
    f"""  <joint name="pitch{i}" type="revolute"><parent link="{'base' if i == 1 else f'l{i - 1}'}"/><child link="l{i}"/>
    <origin xyz="0 0 {0.1 if i == 1 else 0.3}"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="60" velocity="0.01"/></joint>
  <link name="l{i}"><inertial><origin xyz="0.01 0 0.15"/><mass value="{2.0 - 0.3 * i}"/><inertia ixx="0.015" ixy="0" ixz="0" iyy="0.015" iyz="0" izz="0.002"/></inertial></link>
""" for i in range(1, 5)) + "</robot>\n"


@functools.cache
def tilting():
    path = scratch() / "tilting.urdf"
    path.write_text(TILTING)
    return load_robot(str(path), max_acceleration=("0.01",))


def stretched_states(r, count: int, seed: int):
    """The arm straight (pitch joints at 0) or folded at the range ends, base at its extremes."""
    rng = np.random.default_rng(seed)
    q = np.zeros((count, r.dof))
    q[:, 0] = rng.choice([r.joints[0].lower, r.joints[0].upper], count)
    vel = np.array([j.velocity for j in r.joints])
    acc = np.array([j.acceleration for j in r.joints])
    sign = rng.choice([-1.0, 1.0], (count, 1))
    return q, sign * vel, sign * acc


def node_states(t, r, count: int, seed: int):
    q, qd, qdd = adversarial_states(r, count, seed)
    return on_nodes(q, t, seed), qd, qdd


CASES = {"chain": (lambda: chain(7), "4", "0.1%"), "telescope": (telescope, "5", "0.1%"),
         "tilting": (tilting, "4", "5%")}


@functools.cache
def table(case: str):
    make, resolution, tolerance = CASES[case]
    return build(make(), resolution=[resolution], tolerance=Target.parse(tolerance))[0]


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("mode", ["nearest", "linear", "cubic"])
def test_no_adversarial_state_beats_the_certified_bound(case, mode):
    """Random states, range and velocity-box corners with aligned signs, grid nodes and (tilting)
    the stretched arm: the table never errs beyond its certified bound, and the bound is useful:
    the worst joint's measured error reaches at least 5% of it."""
    t, r = table(case), CASES[case][0]()
    bound = t.certified[mode]
    q, qd, qdd = (np.vstack(x) for x in zip(adversarial_states(r, 1500, 1), node_states(t, r, 500, 2),
                                             stretched_states(r, 300, 3)))
    err = np.abs(t.torque(q, qd, qdd, mode) - Dynamics(r).torque(q, qd, qdd)).max(axis=0)
    assert np.all(err <= bound * (1 + 1e-9) + 1e-12)
    worst = int(np.argmax(bound))
    assert err[worst] >= 0.05 * bound[worst]


def test_dropped_joint_bounds_are_derived_and_cover_the_stretched_arm():
    """The base roll's effect is bounded from the exact expansion over its whole range: the bound
    covers the stretched arm, where 48 random configurations can miss the worst case; and the
    tilting arm's plan (--max-error 1%, tiny velocity bounds) meets its bound there."""
    from cstab.forms.plan.compile import compile_plan
    from cstab.reduce.derived import derived_effects, robot_expansion
    from cstab.reduce.economies import joint_effects

    r = tilting()
    dyn = Dynamics(r)
    derived = derived_effects(robot_expansion(dyn, r), r, joint_effects(dyn, r))
    q, qd, qdd = stretched_states(r, 200, 5)
    level = q.copy()
    level[:, 0] = 0.0  # the roll's reference value
    change = np.abs(dyn.torque(q, qd, qdd) - dyn.torque(level, qd, qdd)).max(axis=0)
    assert derived.derived and np.all(change <= derived.effect[0] * (1 + 1e-9) + 1e-12)
    plan = compile_plan(r, Target.parse("1%"))
    err = np.abs(plan.torque(q, qd, qdd) - dyn.torque(q, qd, qdd)).max(axis=0)
    assert np.all(err <= plan.error_bound + 1e-12) and all(not d.reason.startswith("numerically") for d in plan.dropped)


def test_inspect_and_build_print_the_certified_bound(fresh_dir):
    res = run_cli("build", "rod3", "--resolution", "6", "-o", "t.h5")
    assert res.exit_code == 0 and "certified bound, nearest | linear | cubic" in res.output
    info = json.loads(run_cli("inspect", "t.h5", "--format", "json").output)
    assert set(info["certified_error"]) == {"nearest", "linear", "cubic"}
    assert all(m <= c for m, c in zip(info["measured_error"]["linear"], info["certified_error"]["linear"]))


def test_so100_joints_keep_their_own_torques_and_inverse_beats_pd(fresh_dir):
    """so100 gives every joint 35 N·m of effort, where its wrist needs 0.01: 1% is taken of the
    need, no joint's row vanishes, and with the default form (--max-error 1%) inverse control
    tracks better than pd on every joint (at a 2 ms period, the plant in 1 ms steps, as
    test_simulate.py's closed-loop checks; that a run repeats itself to the byte: there)."""
    r = load_robot("so100")
    form = computed("so100", "1%")
    assert np.all(form.tolerance <= 0.01 * 1.5 + 1e-12) and form.tolerance[-1] < 1e-3
    q, qd, qdd = adversarial_states(r, 200, 4)
    assert np.all(np.abs(form.torque(q, qd, qdd)).max(axis=0) > 0)
    first = run_cli("simulate", "so100", "--controllers", "pd,inverse", "--dt", "0.002", "--substeps", "2",
                    "--format", "json", "-q")
    assert first.exit_code == 0, first.output
    data = json.loads(first.stdout)  # stderr: the warning that 35 N·m on every joint looks like a placeholder
    assert not data["inverse"]["diverged"]
    assert all(i < p for i, p in zip(data["inverse"]["rms"], data["pd"]["rms"]))


def test_an_empty_plan_round_trips_and_keeps_each_joints_own_inertia(fresh_dir):
    """A target larger than every torque prunes the plan to its diagonal inertias' mean terms:
    they stay (no joint's row vanishes), and the file reads back and evaluates."""
    res = run_cli("build", "rod3", "--max-error", "1000", "--method", "plan", "-o", "p.h5")
    assert res.exit_code == 0, res.output
    info = json.loads(run_cli("inspect", "p.h5", "--format", "json").output)
    assert info["coefficients"]["constant"] == 3  # I11, I22, I33
    out = run_cli("eval", "p.h5", "--q", "0,0,0", "--qdd", "1,1,1")
    assert out.exit_code == 0 and all(x > 0 for x in eval_values(out.output)[0])


def test_grid_tables_keep_a_positive_definite_mass_matrix():
    """Each joint's own inertia is never pruned, and the build checks M(q) > 0 in both modes."""
    from cstab.reduce.economies import PRUNED, diagonal_inertia

    t = table("chain")
    assert not np.any(t.status[diagonal_inertia(t.ids)] == PRUNED)


def test_a_diverging_inverse_controller_is_reported_and_fails(fresh_dir):
    """An inverse system 400 times too heavy drives rod3 unstable: diverged is true, and simulate
    exits 1 with a one-line reason (after printing the results)."""
    build_args = ["build", "rod3", "--param", "m2=400", "--param", "m3=400", "--method", "compute", "-o", "heavy.h5"]
    assert run_cli(*build_args).exit_code == 0
    res = run_cli("simulate", "rod3", "--table", "heavy.h5", "--force", "--controllers", "pd,inverse", "--format",
                  "json", "-q")  # --force: a table of another (heavier) rod3, on purpose
    assert res.exit_code == 1 and "inverse controller diverged" in res.output
    data = json.loads(res.stdout)
    assert data["inverse"]["diverged"] and not data["pd"]["diverged"]


@pytest.mark.parametrize("interp", ["nearest", "linear", "cubic"])
def test_float_header_stays_within_the_bound_it_prints(tmp_path, interp):
    """The chain's grid header in float, compiled and run at adversarial states: within the
    certified bound plus the header's own rounding, as its comment says."""
    from cbuild import compile_harness, run_harness

    from cstab.cgen import generate, header_rounding

    t, r = table("chain"), chain(7)
    exe = compile_harness(tmp_path, generate(t, name="chain", real="float", interp=interp), "cstab_chain", r.dof)
    q, qd, qdd = (x.astype(np.float32).astype(np.float64) for x in adversarial_states(r, 300, 6))
    tau, _ = run_harness(exe, q, qd, qdd)
    err = np.abs(tau - Dynamics(r).torque(q, qd, qdd)).max(axis=0)
    assert np.all(err <= t.certified[interp] + header_rounding(t, interp=interp, real="float"))

"""Robots as they come: inconsistent inertias (--repair-inertia), placeholder limits (--effort,
--max-velocity all=V), floating bases (--fixed-base), and names and links offered only where
they are accepted. Small URDFs written here, and robots loaded without building them."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from conftest import robot, run_cli

from cstab.errors import InputError, RobotError
from cstab.model.inertia import TO_MOMENTS, margin_of, nearest_consistent, project_moments, second_moments
from cstab.model.robots import load_robot
from cstab.reduce.target import Target

BAD = np.array([1e-3, 1e-3, 5e-3])  # [kg·m²] principal moments: 5e-3 > 1e-3 + 1e-3
TURN = math.radians(30)  # the principal axes turned about z, so that the inertia is not diagonal
AXES = np.array([[math.cos(TURN), -math.sin(TURN), 0.0], [math.sin(TURN), math.cos(TURN), 0.0], [0.0, 0.0, 1.0]])


def two_links(inertia: np.ndarray, floating: bool = False) -> str:
    """A URDF of two revolute joints whose second link has `inertia` [kg·m²] (about its com);
    with `floating`, its base hangs from a `world` link on a floating joint."""
    i = np.asarray(inertia, dtype=float).tolist()
    second = (f'ixx="{i[0][0]!r}" ixy="{i[0][1]!r}" ixz="{i[0][2]!r}" iyy="{i[1][1]!r}" iyz="{i[1][2]!r}" '
              f'izz="{i[2][2]!r}"')
    world = ('<link name="world"/><joint name="float" type="floating"><parent link="world"/><child link="base"/>'
             '<origin xyz="0 0 1"/></joint>' if floating else "")
    return (f'<?xml version="1.0"?><robot name="two">{world}<link name="base"><inertial><mass value="2"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
            '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>'
            '<limit lower="-2" upper="2" effort="30" velocity="3"/></joint>'
            '<link name="l1"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>'
            '<inertia ixx="0.001" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial></link>'
            '<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0"/>'
            '<axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="12" velocity="4"/></joint>'
            f'<link name="l2"><inertial><origin xyz="0.1 0.02 0"/><mass value="0.5"/><inertia {second}/>'
            '</inertial></link></robot>')


def repaired_moments(moments: np.ndarray) -> np.ndarray:
    """The closed form where one triangle inequality is broken (λ3 > λ1 + λ2) and the others hold
    with room: the point of the plane λ1 + λ2 − λ3 = 2δ (s3 = δ) nearest to λ, λ + t (1, 1, −1)."""
    delta = margin_of(moments)
    t = (2 * delta - (moments[0] + moments[1] - moments[2])) / 3
    return moments + t * np.array([1.0, 1.0, -1.0])


# --- --repair-inertia ---------------------------------------------------------------------------
def test_the_repair_is_the_closed_form_projection_and_keeps_the_axes():
    inertia = AXES @ np.diag(BAD) @ AXES.T
    repaired, before, after = nearest_consistent(inertia)
    assert np.allclose(before, BAD, rtol=1e-12) and np.allclose(after, repaired_moments(BAD), rtol=1e-12)
    assert np.allclose(repaired, AXES @ np.diag(repaired_moments(BAD)) @ AXES.T, rtol=0, atol=1e-15)
    assert np.all(second_moments(np.linalg.eigvalsh(repaired)) > 0)  # strictly consistent, positive definite


def test_no_consistent_inertia_is_nearer_than_the_repair():
    """Frobenius distance to random strictly consistent inertias (any axes, moments A s with s >= δ)
    is never below the repair's: it is the nearest, whatever the axes."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        moments = rng.normal(size=3) * rng.uniform(0.1, 2.0, 3)
        axes = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        inertia = axes @ np.diag(moments) @ axes.T
        repaired, _, _ = nearest_consistent(inertia)
        best = np.linalg.norm(repaired - inertia)
        for _ in range(30):
            other_axes = np.linalg.qr(rng.normal(size=(3, 3)))[0]
            s = margin_of(moments) + np.abs(rng.normal(size=3)) * np.abs(moments).max()
            other = other_axes @ np.diag(TO_MOMENTS @ s) @ other_axes.T
            assert np.linalg.norm(other - inertia) >= best - 1e-12


def test_a_consistent_inertia_is_left_as_it_is():
    inertia = AXES @ np.diag([2e-3, 3e-3, 4e-3]) @ AXES.T
    assert np.array_equal(nearest_consistent(inertia)[0], 0.5 * (inertia + inertia.T))
    assert np.allclose(project_moments(np.array([2e-3, 3e-3, 4e-3])), [2e-3, 3e-3, 4e-3], rtol=1e-15)


@pytest.mark.parametrize("name", ["allegro_right_hand", "alex_psyonic_hands"])
def test_the_triangle_inequality_refusal_names_the_repair_flag(name):
    with pytest.raises(RobotError, match=r"violates the triangle inequality of inertia: .*--repair-inertia"):
        load_robot(name)


def test_pinocchio_model_holds_the_repaired_inertia_and_the_build_says_what_changed(tmp_path):
    import pinocchio as pin

    path = tmp_path / "two.urdf"
    path.write_text(two_links(AXES @ np.diag(BAD) @ AXES.T))
    with pytest.raises(RobotError, match="--repair-inertia"):
        load_robot(str(path))
    r = load_robot(str(path), repair_inertia=True)
    expected = AXES @ np.diag(repaired_moments(BAD)) @ AXES.T
    truth = pin.buildModelFromXML(two_links(expected))  # the URDF with the repaired inertia written in
    data, data_truth = r.model.createData(), truth.createData()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, v, a = rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2), rng.uniform(-10, 10, 2)
        assert np.allclose(pin.rnea(r.model, data, q, v, a), pin.rnea(truth, data_truth, q, v, a), rtol=0, atol=1e-14)
    said = [w for w in r.warnings if w.startswith("--repair-inertia")]
    change = np.linalg.norm(repaired_moments(BAD) - BAD) / np.linalg.norm(BAD)
    assert len(said) == 1 and "link l2" in said[0] and "[0.001, 0.001, 0.005] -> [0.002, 0.002, 0.004]" in said[0]
    assert f"a change of {change:.2%}" in said[0] and "certified against this repaired model" in said[0]
    assert "inertia repaired" in r.source
    out = run_cli("build", path, "--repair-inertia", "--max-error", "1%", "--method", "compute",
                  "-o", tmp_path / "two.h5", ok=True).output
    assert "--repair-inertia: link l2" in out


# --- placeholder limits ---------------------------------------------------------------------------
def test_placeholder_limits_warn_with_the_target_and_box_they_give():
    solo = load_robot("solo12", fixed_base=True)
    effort = [w for w in solo.warnings if "same effort limit" in w]
    speed = [w for w in solo.warnings if w.startswith("velocity limits")]
    assert len(effort) == 1 and "1000 N·m" in effort[0] and "1% = 10 N·m a joint" in effort[0]
    assert "--effort JOINT=E (or all=E)" in effort[0]
    assert len(speed) == 1 and "1000 rad/s" in speed[0] and "|qd| up to them" in speed[0]
    assert "--max-velocity JOINT=V (or all=V)" in speed[0]
    so100 = robot("so100")
    assert any("same effort limit, 35 N·m" in w and "1% = 0.35 N·m" in w for w in so100.warnings)


def test_honest_limits_do_not_warn():
    assert not any("placeholder" in w for w in robot("ur5").warnings)


def test_effort_and_velocity_options_set_the_target_and_the_box():
    solo = load_robot("solo12", fixed_base=True, effort=("all=2.5", "FL_KFE=4"), max_velocity=("all=10",))
    assert [j.effort for j in solo.joints if j.name != "FL_KFE"] == [2.5] * 11
    assert next(j.effort for j in solo.joints if j.name == "FL_KFE") == 4.0
    assert {j.velocity for j in solo.joints} == {10.0}
    assert not any("placeholder" in w for w in solo.warnings)
    target = Target.parse("1%").per_joint(solo, np.full(solo.dof, 1e9))  # of the effort limits set
    assert np.allclose(target, [0.04 if j.name == "FL_KFE" else 0.025 for j in solo.joints], rtol=1e-15)


def test_the_options_reach_the_build(tmp_path):
    out = run_cli("build", "rod3", "--effort", "all=2", "--effort", "theta3=1", "--max-velocity", "all=0.5",
                  "--tolerance", "1%", "--resolution", "2", "--summary", "json", "-o", tmp_path / "r.h5", "-q",
                  ok=True).output
    summary = json.loads(out[out.index("{"):])
    assert [j["effort"] for j in summary["joints"]] == [2.0, 2.0, 1.0]
    assert [j["velocity"] for j in summary["joints"]] == [0.5, 0.5, 0.5]
    assert summary["tolerance"] == pytest.approx([0.02, 0.02, 0.01], rel=1e-12)


def test_a_bad_effort_is_refused_naming_the_option():
    with pytest.raises(InputError, match=r"--effort theta2=-1: must be positive"):
        load_robot("rod3", effort=("theta2=-1",))


# --- floating bases --------------------------------------------------------------------------------
def test_a_floating_base_robot_is_refused_without_fixed_base(fresh_dir):
    done = run_cli("build", "solo12", "--max-error", "1%", "-o", "solo.h5")
    lines = done.output.strip().splitlines()
    assert done.exit_code == 1 and len(lines) == 1 and lines[0].startswith("Error")
    assert "floating-base robot" in lines[0] and "--fixed-base" in lines[0] and not (fresh_dir / "solo.h5").exists()


def test_fixed_base_bolts_a_floating_joint_at_its_reference_pose(tmp_path):
    import pinocchio as pin

    inertia = AXES @ np.diag([2e-3, 3e-3, 4e-3]) @ AXES.T
    path = tmp_path / "floating.urdf"
    path.write_text(two_links(inertia, floating=True))
    with pytest.raises(RobotError, match=r"joint float is a floating joint carrying its base.*--fixed-base"):
        load_robot(str(path))
    r = load_robot(str(path), fixed_base=True)
    assert r.dof == 2 and r.locked == {"float": 0.0} and "base fixed" in r.source
    said = [w for w in r.warnings if w.startswith("--fixed-base")]
    assert len(said) == 1 and "bolted to the world at its reference pose" in said[0]
    assert "6 degrees of freedom are not modelled" in said[0] and "hanging from its base" in said[0]
    bolted = pin.buildModelFromXML(two_links(inertia, floating=True).replace('type="floating"', 'type="fixed"'))
    q = np.array([0.3, -0.7])
    assert np.allclose(pin.computeGeneralizedGravity(r.model, r.model.createData(), q),
                       pin.computeGeneralizedGravity(bolted, bolted.createData(), q), rtol=0, atol=1e-13)


def test_a_fixed_multi_arm_robot_is_not_called_floating():
    baxter = load_robot("baxter")
    assert baxter.dof > 10 and not any("floating" in w for w in baxter.warnings)
    assert any(w.startswith("velocity limits of 10000 rad/s on head_pan") for w in baxter.warnings)


# --- names and links: only what is accepted -------------------------------------------------------
def test_robots_help_claims_no_other_package_names():
    assert "robot_descriptions" not in run_cli("robots", "--help", ok=True).output
    for name in ("iiwa", "iiwa14_description"):
        with pytest.raises(RobotError, match=rf"unknown robot '{name}'"):
            load_robot(name)
    with pytest.raises(RobotError, match=r"unknown robot 'ur5_description' \(did you mean ur5\?\)"):
        load_robot("ur5_description")


def test_payload_suggestions_list_only_the_links_it_accepts():
    from cstab.model.payload import payload_spec

    ur5 = robot("ur5")
    with pytest.raises(InputError) as refused:
        payload_spec(ur5, "nosuch")
    offered = re.search(r"valid links \(on the last moving body\): (.*)$", str(refused.value)).group(1).split(", ")
    assert "base" not in offered and "tool0" in offered
    for name in offered:
        assert payload_spec(ur5, name).frame == name
    with pytest.raises(InputError, match="rides on the fixed base"):
        payload_spec(ur5, "base")

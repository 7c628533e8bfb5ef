"""Frame kinematics programs (cstab/forms/computed/kinematics/): pose, world-aligned Jacobian and J̇ q̇.

Against Pinocchio (forwardKinematics + updateFramePlacements, computeJointJacobians +
getFrameJacobian(LOCAL_WORLD_ALIGNED), forwardKinematics(q, v, 0) +
getFrameClassicalAcceleration(LOCAL_WORLD_ALIGNED)) at seeded states and at range and velocity
corners, on rod3, UR5, the Panda (fingers locked) and a seeded random tree with prismatic joints,
in both frame conventions: to 1e-9 in double, and within each output's derived bound in double,
float and fixed32. One program printed as C computes Python's float numbers bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from cbuild import C_FLAGS
from conftest import adversarial_states, robot
from random_robots import is_tree, random_urdf_file

from cstab.forms.computed.frames import CONVENTIONS, KINEMATICS_SNAP, frames, resnapped
from cstab.forms.computed.program import NEG
from cstab.forms.computed.kinematics import PARTS, compile_kinematics, evaluate, tip_frame
from cstab.forms.computed.kinematics.build import body_frames
from cstab.forms.computed.kinematics.c import fused_program
from cstab.forms.computed.kinematics.check import reference  # Pinocchio's, as the build checks
from cstab.model.robots import load_robot

RANDOM_SEED = 5  # a tree (random_robots.is_tree) with a prismatic joint
NAMES = ("rod3", "ur5", "panda", f"random{RANDOM_SEED}")
REFERENCE = 1e-13  # Pinocchio's own float64 rounding, relative to the part's largest value (and 1): an exact 0
# of the model (the angular J̇ q̇ below a single revolute joint) comes out of it as 1e-16


def _robot(name: str):
    return load_robot(random_urdf_file(RANDOM_SEED)) if name.startswith("random") else robot(name)


def _states(r):
    q, qd, _ = adversarial_states(r, 25, 7)  # seeded, then range corners at velocity corners
    return q, qd


def _frames(r) -> list[str]:
    """The tip, and a frame on a body halfway up the chain."""
    middle = next(f.name for f in r.model.frames if int(f.parentJoint) == max(1, r.dof // 2))
    return [tip_frame(r), middle]


def _cases(r, q, qd):
    """(convention, kinematics, frame index, its FrameKinematics, part, Pinocchio's values of the
    part at the states) for every frame convention, frame of _frames and part, in the body frames
    a build compiles them in (body_frames: "dh" with a leaf turned by the tip frame)."""
    for convention in CONVENTIONS:
        kin = compile_kinematics(r, body_frames(r, convention, _frames(r)), _frames(r))
        for f, fk in enumerate(kin.frames):
            truth = reference(r, fk.frame.name, q, qd)
            for part in PARTS:
                yield convention, kin, f, fk, part, truth[part]


@pytest.mark.parametrize("name", NAMES)
def test_pose_jacobian_and_jdot_qd_equal_pinocchio_to_1e_9_in_double_at_seeded_and_corner_states(name):
    r = _robot(name)
    q, qd = _states(r)
    for convention, kin, f, fk, part, truth in _cases(r, q, qd):
        got = evaluate(kin, f, part, q, qd, "double")
        assert got.shape == truth.shape
        assert np.max(np.abs(got - truth)) <= 1e-9, (convention, fk.frame.name, part)


@pytest.mark.parametrize("name", NAMES)
def test_every_output_stays_within_its_derived_bound_in_double_float_and_fixed32(name):
    r = _robot(name)
    q, qd = _states(r)
    for convention, kin, f, fk, part, truth in _cases(r, q, qd):
        for real in ("double", "float", "fixed32"):
            bound = fk.certified(part, real)
            miss = np.abs(evaluate(kin, f, part, q, qd, real) - truth).reshape(len(q), -1)
            slack = REFERENCE * (np.abs(truth).max() + 1.0)
            assert np.all(miss <= bound + slack), (convention, fk.frame.name, part, real,
                                                   np.max(miss / (bound + slack)))
        rows = fk.rows(part, "float", r.dof)
        assert rows.shape == {"pose": (16,), "jacobian": (6,), "jacobian_dot_qd": (6,)}[part]


CHAIN_SEED = 4003  # a random chain (no tree), revolute, prismatic and continuous joints, 5 of them


def test_the_minimal_parameter_chain_of_a_random_chain_gives_pinocchios_pose_jacobian_and_jdot_qd_within_its_bounds():
    """A random chain in minimal parameters (body_frames, as a build compiles it): each link a turn
    about x and one about the joint's z, its offset along x and z in the placement's own axes, the
    tip frame's turn about the leaf joint's axis in that joint's angle offset; fewer operations than
    in the plain Denavit-Hartenberg frames, and Pinocchio's pose, Jacobian and J̇ q̇ within every
    output's derived bound in double, float and fixed32 (and to 1e-9 in double) at seeded states
    and at range and velocity corners, for the tip and a frame halfway up."""
    r = load_robot(random_urdf_file(CHAIN_SEED))
    assert not is_tree(CHAIN_SEED) and {j.type for j in r.joints} == {"revolute", "prismatic", "continuous"}
    names = _frames(r)
    chosen = body_frames(r, "dh", names)
    links = resnapped(chosen, KINEMATICS_SNAP).links
    inner = [link for link in links[1:] if link.inner is not None]
    assert inner and all(link.inner[1] == 0.0 for link in inner)  # (a, 0, d) where (a, -sin(alpha) d, cos(alpha) d)
    for link in links[1:]:
        if not link.prismatic:  # Rx(alpha): the joint's own turn about z is its angle offset
            assert np.array_equal(link.rotation[0], [1.0, 0.0, 0.0]) and link.rotation[1, 0] == link.rotation[2, 0] == 0.0
    kin = compile_kinematics(r, chosen, names)
    plain = compile_kinematics(r, frames(r, "dh"), names)
    tip = kin.frames[0]
    assert tip.frame.body == r.dof - 1 and tip.frame.rotation[0, 2] == 0.0  # Rx(beta) Rz(delta): x normal to its z
    assert fused_program(tip).size < fused_program(plain.frames[0]).size
    q, qd = _states(r)
    for f, fk in enumerate(kin.frames):
        truth = reference(r, fk.frame.name, q, qd)
        for part in PARTS:
            slack = REFERENCE * (np.abs(truth[part]).max() + 1.0)
            assert np.max(np.abs(evaluate(kin, f, part, q, qd, "double") - truth[part])) <= 1e-9, (fk.frame.name, part)
            for real in ("double", "float", "fixed32"):
                miss = np.abs(evaluate(kin, f, part, q, qd, real) - truth[part]).reshape(len(q), -1)
                assert np.all(miss <= fk.certified(part, real) + slack), (fk.frame.name, part, real)


def test_the_random_robot_is_a_tree_with_a_prismatic_joint():
    r = _robot(NAMES[-1])
    assert is_tree(RANDOM_SEED) and any(j.type == "prismatic" for j in r.joints)


def test_the_default_frame_is_the_tool_on_the_body_every_deepest_branch_passes_through():
    assert tip_frame(robot("ur5")) == "tool0"
    assert tip_frame(robot("panda")) == "panda_hand_tcp"
    # fingertips fixed beside the end effector on the last body: the frame named as the tool
    assert tip_frame(robot("kinova")) == "j2s6s200_end_effector"
    # a tree (torso, arm, head, hand, wheels): its hand, through which every deepest finger hangs,
    # not the wheel the model lists last
    assert tip_frame(load_robot("tiago")) == "hand_tool_link"
    kin = compile_kinematics(robot("ur5"), frames(robot("ur5"), "dh"))
    assert kin.names == ["tool0"]


def test_a_frame_on_the_base_has_a_constant_pose_and_exactly_zero_jacobian_and_jdot_qd():
    r = robot("ur5")
    kin = compile_kinematics(r, frames(r, "pinocchio"), ["base_link"])
    fk = kin.frames[0]
    assert fk.frame.body == -1
    assert fk.programs["pose"].size == 0 and fk.programs["jacobian"].size == 0
    q, qd = _states(r)
    truth = reference(r, "base_link", q, qd)
    for real in ("double", "float", "fixed32"):
        pose = evaluate(kin, 0, "pose", q, qd, real)
        miss = np.abs(pose - truth["pose"]).reshape(len(q), -1)
        assert np.all(pose == pose[0]) and np.all(miss <= fk.certified("pose", real) + 2 * REFERENCE)
        assert not np.any(evaluate(kin, 0, "jacobian", q, qd, real))
        assert not np.any(evaluate(kin, 0, "jacobian_dot_qd", q, qd, real))
    assert not np.any(truth["jacobian"]) and not np.any(truth["jacobian_dot_qd"])


def test_the_jacobian_of_a_frame_has_zero_columns_for_joints_not_above_it():
    r = _robot(NAMES[-1])
    kin = compile_kinematics(r, frames(r, "dh"), _frames(r))
    q, qd = _states(r)
    fk = kin.frames[1]
    above = set()
    body = fk.frame.body
    while body >= 0:
        above.add(body)
        body = r.model.parents[body + 1] - 1
    jac = evaluate(kin, 1, "jacobian", q, qd, "double")
    others = [j for j in range(r.dof) if j not in above]
    assert others and not np.any(jac[:, :, others])
    assert np.all(fk.certified("jacobian", "float").reshape(6, r.dof)[:, others] == 0.0)


def _c_source(kin, part: str, real: str) -> str:
    """frame 0's `part` program as a C function and a main printing it per state (q, qd on stdin),
    written with the computed form's own pieces (c.py: input names, sincos lines, operands)."""
    from cstab.forms.computed import c
    from cstab.resources import render

    program = kin.frames[0].programs[part]
    p, t = "cstab_k", {"float": "float", "double": "double"}[real]
    names = c._input_names(kin)
    lines = [line for i in c.trig_joints(kin, program) for line in c._sincos(kin, p, real, i)]
    operand = c._operand(program, names, real)
    for k, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        expr = f"-{operand(a)}" if op == NEG else f"{operand(a)} {c.C_OPERATORS[op]} {operand(b)}"
        lines.append(f"    const {p}_real t{k} = {expr};")
    lines += [f"    out[{col}] = {0 if k == program.ZERO else operand(k)};"
              for col, k in enumerate(program.outputs.tolist())]
    n, size = kin.dof, len(program.outputs)
    return "\n".join([
        "#include <stdint.h>", "#include <stdio.h>", f"typedef {t} {p}_real;", render(f"sincos_{real}.c.in", p=p),
        f"static void run(const {p}_real q[{n}], const {p}_real qd[{n}], {p}_real out[{size}])", "{",
        "    (void)q; (void)qd;", *lines, "}",
        "int main(void)", "{", f"    double x[{2 * n}]; {p}_real q[{n}], qd[{n}], out[{size}]; int i;",
        f"    for (;;) {{ for (i = 0; i < {2 * n}; ++i) if (scanf(\"%lf\", &x[i]) != 1) return 0;",
        f"        for (i = 0; i < {n}; ++i) {{ q[i] = ({p}_real)x[i]; qd[i] = ({p}_real)x[{n} + i]; }}",
        f"        run(q, qd, out); for (i = 0; i < {size}; ++i) printf(\"%.17g \", (double)out[i]);",
        "        printf(\"\\n\"); }",
        "}", ""])


def test_the_jdot_qd_program_printed_as_c_computes_pythons_float_numbers_bit_for_bit(tmp_path):
    import shutil
    import subprocess

    r = robot("panda")
    kin = compile_kinematics(r, frames(r, "dh"))
    source = tmp_path / "kinematics.c"
    source.write_text(_c_source(kin, "jacobian_dot_qd", "float"))
    exe = tmp_path / "kinematics"
    subprocess.run([shutil.which("cc") or "cc", *C_FLAGS, str(source), "-o", str(exe)], check=True,
                   capture_output=True, text=True, timeout=120)
    q, qd = _states(r)
    q32, qd32 = q.astype(np.float32).astype(np.float64), qd.astype(np.float32).astype(np.float64)
    text = "\n".join(" ".join(repr(float(v)) for v in row) for row in np.hstack([q32, qd32])) + "\n"
    done = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True, timeout=60)
    printed = np.array([[float(v) for v in line.split()] for line in done.stdout.strip().splitlines()])
    assert np.array_equal(printed, evaluate(kin, 0, "jacobian_dot_qd", q32, qd32, "float"))

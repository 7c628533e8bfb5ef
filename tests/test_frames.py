"""Frames in the product (issue 33): every form carries its frames' pose, Jacobian and J̇ q̇, in Python and in every header.

A 7-joint arm (the Panda, fingers locked) built as a user builds it: its header's
cstab_panda_pose, _jacobian and _jacobian_dot_qd, compiled strictly (tests/cbuild.py) and run
(and _pose_jacobian, both in one call: the same numbers bit for bit),
equal Pinocchio (updateFramePlacements, getFrameJacobian(LOCAL_WORLD_ALIGNED),
getFrameClassicalAcceleration(LOCAL_WORLD_ALIGNED)) within the bounds the header prints and to
1e-8 in double, and Python's form.pose, .jacobian, .jacobian_dot_qd bit for bit in float, double
and fixed32. Every family's header has the functions; the command line's --frame (a typo, none),
--parts pose, eval --quantity pose and the HDF5 round trip.
"""

from __future__ import annotations

import copy
import functools
import json
import re
import subprocess

import numpy as np
import pytest
from cbuild import compile_program
from conftest import adversarial_states, robot, run_cli, table
from test_compute import computed

from cstab.cgen import generate
from cstab.forms.computed.kinematics import kinematics_for
from cstab.forms.computed.kinematics.check import reference
from cstab.forms.parts import FRAME_PARTS
from cstab.reduce.target import Target

pytestmark = pytest.mark.xdist_group("frames")

ARM = "panda"
FRAMES = ("panda_hand_tcp", "panda_link4")  # the tip, and a frame halfway up


@functools.cache
def arm():
    """The Panda's computed form at 1%, carrying two frames (a copy: conftest's forms stay frameless)."""
    r = robot(ARM)
    form = copy.copy(computed(ARM, "1%"))
    form.kinematics = kinematics_for(r, FRAMES, form.kinematics_convention)
    return form


def states(r, count: int = 12):
    q, qd, _ = adversarial_states(r, count, 3)  # seeded, then range corners at velocity corners
    return q, qd


def main_source(name: str, kin, real: str) -> str:
    """A main reading q, qd per line and printing every frame's pose, J and J̇ q̇ (%.17g; fixed32:
    the header's own conversions, its binary points)."""
    p, P, n = f"cstab_{name}", f"CSTAB_{name.upper()}", kin.dof
    lines = ["#include <stdio.h>", '#include "table.h"', "int main(void)", "{",
             f"    double x[{2 * n}]; {p}_real q[{n}], qd[{n}], out[6 * {n} + 16]; int i, k;",
             f"    for (;;) {{ for (i = 0; i < {2 * n}; ++i) if (scanf(\"%lf\", &x[i]) != 1) return 0;"]
    if real == "fixed32":
        lines.append(f"        for (i = 0; i < {n}; ++i) {{ q[i] = {P}_TO_FIXED(x[i], {P}_Q_FRAC); "
                     f"qd[i] = {P}_TO_FIXED(x[{n} + i], {P}_QD_FRAC); }}")
    else:
        lines.append(f"        for (i = 0; i < {n}; ++i) {{ q[i] = ({p}_real)x[i]; qd[i] = ({p}_real)x[{n} + i]; }}")
    from cstab.forms.computed.kinematics.c import enum_names

    for f, tail in enumerate(enum_names(kin)):
        for part, fp in FRAME_PARTS.items():
            args = "q, qd, out" if "qd" in fp.inputs else "q, out"
            size = fp.size(n)
            value = (f"{P}_FROM_FIXED(out[k], {P}_FRAME_{tail}_{fp.output}_FRAC)" if real == "fixed32"
                     else "(double)out[k]")
            lines.append(f"        {p}_{part}({P}_FRAME_{tail}, {args}); "
                         f"for (k = 0; k < {size}; ++k) printf(\"%.17g \", {value});")
        lines.append(fused_call(p, P, f"{P}_FRAME_{tail}", n, real, tail))
    lines.append(fused_call(p, P, f"{P}_FRAMES", n, real, None))  # no such frame: zeros
    lines += ["        printf(\"\\n\"); }", "}", ""]
    return "\n".join(lines)


def fused_call(p: str, P: str, f: str, n: int, real: str, tail) -> str:
    """C printing what <p>_pose_jacobian(f, q, T, J) writes: T's 16, then J's 6n (fixed32: in the
    pose's and the Jacobian's binary points; frame `tail`, None for an f beyond the frames)."""
    def value(array: str, out: str) -> str:
        if real != "fixed32":
            return f"(double){array}[k]"
        return f"{P}_FROM_FIXED({array}[k], {P}_FRAME_{tail}_{out}_FRAC)" if tail else f"(double){array}[k]"
    return (f"        {{ {p}_real T[16], J[6 * {n}]; {p}_pose_jacobian({f}, q, T, J); "
            f"for (k = 0; k < 16; ++k) printf(\"%.17g \", {value('T', 'T')}); "
            f"for (k = 0; k < 6 * {n}; ++k) printf(\"%.17g \", {value('J', 'J')}); }}")


def run_header(tmp_path, form, real: str, q, qd, lang: str = "c") -> list[dict[str, np.ndarray]]:
    """Frame -> part -> (N, *shape) printed by the form's `real` header compiled and run."""
    import subprocess

    name = "panda" if form.robot == ARM else re.sub(r"\W", "_", form.robot).lower()
    header = generate(form, name, real=real)
    exe = compile_program(tmp_path / f"{real}_{lang}", header, f"cstab_{name}", main_source(name, form.kinematics, real),
                          lang)
    text = "\n".join(" ".join(repr(float(v)) for v in row) for row in np.hstack([q, qd])) + "\n"
    done = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True, timeout=120)
    rows = np.array([[float(v) for v in line.split()] for line in done.stdout.strip().splitlines()])
    n, at, out = form.dof, 0, []
    for _ in form.frame_names:
        parts = {}
        for part, fp in FRAME_PARTS.items():
            size = fp.size(n)
            parts[part] = rows[:, at : at + size].reshape(len(q), *fp.shape(n))
            at += size
        parts["pose_jacobian"] = rows[:, at : at + 16 + 6 * n]
        at += 16 + 6 * n
        out.append(parts)
    assert np.all(rows[:, at:] == 0) and at + 16 + 6 * n == rows.shape[1]  # pose_jacobian of no frame
    return out


def header_bounds(header: str, frame: str) -> dict[str, np.ndarray]:
    """The bounds the header's comment prints for `frame`: pose (16,) per entry (a rotation row's
    for its three, 0 for the last row), jacobian (6,) per row, jacobian_dot_qd (6,)."""
    block = header[header.index(f"] {frame} (") :].splitlines()[1:4]
    numbers = [[float(x) for x in re.findall(r"(?<=[ ,])[0-9.]+(?:e[-+][0-9]+)?(?=[,;]|$)", line.split(":", 1)[1])]
               for line in block]
    rot, org = numbers[0][:3], numbers[0][3:]
    pose = np.array([[rot[r]] * 3 + [org[r]] for r in range(3)] + [[0.0] * 4]).ravel()
    return {"pose": pose, "jacobian": np.array(numbers[1]), "jacobian_dot_qd": np.array(numbers[2])}


@pytest.mark.parametrize("real", ["double", "float", "fixed32"])
def test_the_arms_header_equals_pinocchio_within_its_printed_bounds_and_python_bit_for_bit(tmp_path, real):
    form = arm()
    r = robot(ARM)
    q, qd = states(r)
    if real == "float":
        q, qd = q.astype(np.float32).astype(np.float64), qd.astype(np.float32).astype(np.float64)
    printed = run_header(tmp_path, form, real, q, qd)
    header = generate(form, "panda", real=real)
    for f, frame in enumerate(form.frame_names):
        truth = reference(r, frame, q, qd)
        bounds = header_bounds(header, frame)
        python = {"pose": form.pose(q, frame, real=real), "jacobian": form.jacobian(q, f, real=real),
                  "jacobian_dot_qd": form.jacobian_dot_qd(q, qd, frame, real=real)}
        both = np.hstack([printed[f]["pose"].reshape(len(q), -1), printed[f]["jacobian"].reshape(len(q), -1)])
        assert np.array_equal(printed[f]["pose_jacobian"], both), frame  # the one call: the same numbers
        for part in FRAME_PARTS:
            assert np.array_equal(printed[f][part], python[part]), (frame, part)
            miss = np.abs(printed[f][part] - truth[part])
            if part == "jacobian":  # a row's bound is over |qd_j| <= 1: the sum of its entries' misses
                miss = miss.sum(axis=2)
            miss = miss.reshape(len(q), -1)
            assert np.all(miss <= bounds[part] + 1e-13 * (np.abs(truth[part]).max() + 1)), (frame, part)
            if real == "double":
                assert np.max(np.abs(printed[f][part] - truth[part])) <= 1e-8, (frame, part)


def test_the_arms_header_compiles_and_runs_as_cpp_with_the_same_numbers(tmp_path):
    form, r = arm(), robot(ARM)
    q, qd = states(r, 4)
    c, cpp = run_header(tmp_path, form, "double", q, qd), run_header(tmp_path, form, "double", q, qd, "c++")
    assert all(np.array_equal(a[p], b[p]) for a, b in zip(c, cpp) for p in FRAME_PARTS)


def test_every_family_gets_the_frame_functions_and_without_frames_none():
    from cstab.forms.choose import choose

    r = robot("rod3")
    forms = [copy.copy(table("rod3")), copy.copy(choose(r, Target.parse("1%"), None, "plan")[0]),
             copy.copy(choose(r, Target.parse("1%"), None, "compute")[0])]
    for form in forms:
        form.kinematics = kinematics_for(r)
        header = generate(form, "rod3", real="double")
        for part in (*FRAME_PARTS, "pose_jacobian"):
            assert f"void cstab_rod3_{part}(int f, " in header and f"#define CSTAB_ROD3_HAS_{part.upper()} 1" in header
        assert "enum { CSTAB_ROD3_FRAME_" in header and "#define CSTAB_ROD3_FRAMES 1" in header
        form.kinematics = None
        assert "_pose(" not in generate(form, "rod3", real="double")


def test_python_refuses_a_form_without_frames_and_an_unknown_frame():
    from cstab.errors import InputError

    form = copy.copy(table("rod3"))
    with pytest.raises(InputError, match="carries no frames"):
        form.pose(np.zeros(3))
    form.kinematics = kinematics_for(robot("rod3"))
    assert form.pose(np.zeros(3)).shape == (4, 4) and form.jacobian(np.zeros((5, 3))).shape == (5, 6, 3)
    with pytest.raises(InputError, match="did you mean"):
        form.pose(np.zeros(3), frame=form.frame_names[0] + "x")


def test_build_prints_the_default_tip_frame_and_a_typo_says_did_you_mean(fresh_dir):
    done = run_cli("build", "rod3", "--max-error", "1%", "-o", "rod3.h", ok=True)
    tip = robot("rod3").model.frames[-1].name
    assert f"CSTAB_ROD3_FRAME_{tip.upper()} = 0" in (fresh_dir / "rod3.h").read_text()
    assert "frames" in done.output and tip in done.output
    typo = run_cli("build", "rod3", "--max-error", "1%", "--frame", tip[:-1] + "q", "-o", "x.h")
    assert typo.exit_code != 0 and "did you mean" in typo.output and "Traceback" not in typo.output
    assert not (fresh_dir / "x.h").exists()


def test_frame_none_leaves_the_functions_out_and_parts_pose_keeps_only_the_pose(fresh_dir):
    run_cli("build", "rod3", "--max-error", "1%", "--frame", "none", "-o", "none.h", ok=True)
    assert "_pose(" not in (fresh_dir / "none.h").read_text()
    run_cli("build", "rod3", "--max-error", "1%", "--parts", "pose", "-o", "pose.h", ok=True)
    text = (fresh_dir / "pose.h").read_text()
    assert "void cstab_rod3_pose(int f" in text and "_jacobian(" not in text and "_torque(" not in text
    refused = run_cli("build", "rod3", "--max-error", "1%", "--frame", "none", "--parts", "pose", "-o", "x.h")
    assert refused.exit_code != 0 and "carries no frames" in refused.output


def test_eval_gives_the_pose_jacobian_and_jdot_qd_python_gives(fresh_dir):
    r = robot("rod3")
    run_cli("build", "rod3", "--max-error", "1%", "-o", "rod3.h5", ok=True)
    from cstab import load

    form = load(fresh_dir / "rod3.h5")
    assert form.frame_names == [robot("rod3").model.frames[-1].name]
    q, qd = "0.1,0.2,0.3", "0.4,-0.5,0.6"
    x, v = np.array([[0.1, 0.2, 0.3]]), np.array([[0.4, -0.5, 0.6]])
    expected = {"pose": form.pose(x), "jacobian": form.jacobian(x), "jacobian-dot-qd": form.jacobian_dot_qd(x, v)}
    for quantity, value in expected.items():
        done = run_cli("eval", "rod3.h5", "--quantity", quantity, "--q", q, "--qd", qd, "--format", "csv", ok=True)
        numbers = [float(s) for s in done.output.strip().splitlines()[-1].split(",")]
        assert np.allclose(numbers, value.ravel(), rtol=1e-15, atol=1e-15), quantity
    truth = reference(r, form.frame_names[0], x, v)
    assert np.max(np.abs(form.pose(x) - truth["pose"])) <= 1e-12
    # theta1 beyond the wrap's certified |q|: the dynamics read no theta1, the frames do
    from cstab.forms.wrap import periodic_joints, wrap_of

    assert 0 not in periodic_joints(form) and form.joints[0].periodic
    far = f"{2 * wrap_of('double').limit!r},0.2,0.3"
    warned = [("outside" in run_cli("eval", "rod3.h5", "--quantity", quantity, "--q", far, ok=True).stderr)
              for quantity in ("torque", "pose")]
    assert warned == [False, True]


def test_hdf5_round_trip_keeps_the_frames_and_an_old_file_has_none(fresh_dir):
    from cstab import load
    from cstab.files.hdf5 import write

    form = arm()
    write(form, fresh_dir / "arm.h5", False)
    back = load(fresh_dir / "arm.h5")
    assert back.frame_names == list(FRAMES)
    q, qd = states(robot(ARM), 4)
    for real in ("double", "float", "fixed32"):
        assert np.array_equal(back.pose(q, 1, real=real), form.pose(q, 1, real=real))
        assert np.array_equal(back.jacobian_dot_qd(q, qd, real=real), form.jacobian_dot_qd(q, qd, real=real))
    assert generate(back, "panda", real="fixed32") == generate(form, "panda", real="fixed32")
    import jsonschema

    from cstab.files.hdf5 import describe
    from cstab.resources import data_dir

    schema = json.loads((data_dir("schemas") / "compute.schema.json").read_text())
    jsonschema.validate(describe(fresh_dir / "arm.h5"), schema)
    bare = copy.copy(table("rod3"))
    write(bare, fresh_dir / "bare.h5", False)
    assert load(fresh_dir / "bare.h5").frame_names == []


def test_inspect_lists_the_frames_and_their_certified_rows_by_the_schema(fresh_dir):
    import jsonschema

    from cstab.resources import data_dir

    run_cli("build", "rod3", "--resolution", "4", "--frame", "link2", "--frame", "link3", "-o", "rod3.h5", ok=True)
    done = run_cli("inspect", "rod3.h5", "--format", "json", ok=True)
    s = json.loads(done.output)
    jsonschema.validate(s, json.loads((data_dir("schemas") / "inspect.schema.json").read_text()))
    assert [f["name"] for f in s["frames"]] == ["link2", "link3"] and [f["index"] for f in s["frames"]] == [0, 1]
    rows = s["certified_error_parts"]
    assert len(rows["pose:link3"]["double"]) == 16 and len(rows["jacobian:link2"]["float"]) == 6
    assert all(f["measured"][part] <= max(rows[f"{part}:{f['name']}"]["double"]) for f in s["frames"]
               for part in FRAME_PARTS)  # no bound below an error cstab measured
    text = run_cli("inspect", "rod3.h5", ok=True).output
    assert "[0] link2" in text and "[1] link3" in text and "measured" in text


def test_state_in_range_bounds_every_periodic_joint_the_frames_read(tmp_path):
    """UR5's grid reads no shoulder_pan (its dynamics cannot depend on it) and its frames do: the
    header wraps it for them, and state_in_range() accepts it within the wrap's certified |q| and
    refuses it beyond, as every joint it wraps."""
    from cstab.forms.wrap import wrap_of

    form = copy.copy(table("ur5", ("2",)))
    assert 0 not in form.read_joints and form.joints[0].periodic
    form.kinematics = kinematics_for(robot("ur5"))
    limit = wrap_of("double").limit
    main = ('#include <stdio.h>\n#include "table.h"\nint main(void) {\n'
            '    double q[6] = {0}, qd[6] = {0}, qdd[6] = {0};\n    int inside, beyond;\n'
            f'    q[0] = {0.5 * limit!r};\n    inside = cstab_ur5_state_in_range(q, qd, qdd);\n'
            f'    q[0] = {2.0 * limit!r};\n    beyond = cstab_ur5_state_in_range(q, qd, qdd);\n'
            '    printf("%d %d\\n", inside, beyond);\n    return 0;\n}\n')
    exe = compile_program(tmp_path, generate(form, "ur5", real="double"), "cstab_ur5", main)
    assert subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split() == ["1", "0"]

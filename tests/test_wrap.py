"""A header that knows what it is: its robot and URDF hash, its state bounds and state_in_range(), and
periodic joints wrapped (cstab/forms/wrap.py) so that the certificate holds at any angle up to the
wrap's limit, checked on rod3's continuous joints against rnea and Python's own float evaluation."""

from __future__ import annotations

import functools
import hashlib
import math
import subprocess
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from cbuild import C_FLAGS, compile_harness, run_parts_harness
from conftest import exact, robot, table

from cstab.cgen import generate, header_bound
from cstab.forms.computed.compile import compile_computation
from cstab.forms.plan.compile import compile_plan
from cstab.forms.wrap import TWO_PI, wrap, wrap_of
from cstab.model.robots import load_robot
from cstab.model.sampling import sample_states
from cstab.reduce.target import Target

TURNS = 10_000  # q + 2π·10⁴ [rad]: the angle


@functools.cache
def rod3(kind: str):
    r = robot("rod3")
    if kind == "grid":
        return table("rod3", ("8",), "0.1%")
    return compile_plan(r, Target.parse("1%")) if kind == "plan" else compile_computation(r, Target.parse("0"))


@pytest.mark.parametrize("real", ["float", "double"])
def test_the_wrap_stays_within_its_derived_error_and_magnitude(real):
    """|y - (q - 2π k)| <= error and |y| <= magnitude, in exact rational arithmetic, at seeded q
    up to the certified limit (and the wrap's edges)."""
    w = wrap_of(real)
    t = np.float32 if real == "float" else np.float64
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-w.limit, w.limit, 1500), [w.limit, -w.limit, 4.0, -3.2, math.pi * 1.0001]])
    x = x.astype(t)
    y = wrap(x, -math.pi, math.pi, t)
    for xi, yi in zip(x.tolist(), y.tolist()):
        if -math.pi <= xi <= math.pi:
            assert yi == xi  # inside the range: as given
            continue
        k = round(Fraction(xi) / TWO_PI)
        assert abs(Fraction(yi) - (Fraction(xi) - k * TWO_PI)) <= Fraction(w.error)
        assert abs(yi) <= w.magnitude


def test_the_wrap_takes_nan_and_angles_beyond_its_guard_as_zero():
    w = wrap_of("float")
    x = np.array([np.nan, 2 * math.pi * w.guard * 1.01, -1e30], dtype=np.float32)
    assert (wrap(x, -math.pi, math.pi, np.float32) == 0).all()


def _states_at_many_turns(count: int = 6):
    """(q, q with theta2 and theta3 (continuous, read by every rod3 form) 2π·10⁴ further), qd, qdd."""
    q, qd, qdd = sample_states(robot("rod3"), count, seed=5)
    far = q.copy()
    far[:, 1:] += 2 * math.pi * TURNS
    return q, far, qd, qdd


@pytest.mark.parametrize("kind,real,interp", [("compute", "float", "linear"), ("compute", "double", "linear"),
                                              ("plan", "float", "linear"), ("grid", "float", "linear")])
def test_header_at_q_plus_2pi_1e4_is_within_its_bound_and_state_in_range(tmp_path, kind, real, interp):
    """At q + 2π·10⁴ on rod3's continuous joints the compiled header's torque and gravity lie within
    the printed bound of rnea at the state it was given (that angle rounded to the header's type), as
    at q itself, so the two agree but for the bounds and what the input's rounding moves; in_range()
    and state_in_range() say 1; a computed form's float torque is Python's, bit for bit."""
    form = rod3(kind)
    header = generate(form, real=real, interp=interp, parts=("torque", "gravity"))
    exe = compile_harness(tmp_path, header, "cstab_rod3", 3, parts=("torque", "gravity"))
    q, far, qd, qdd = _states_at_many_turns()
    t = np.float32 if real == "float" else np.float64
    given = [x.astype(t).astype(np.float64) for x in (far, qd, qdd)]  # what the header receives
    out = run_parts_harness(exe, *given, ("torque", "gravity"))
    near = run_parts_harness(exe, q, qd, qdd, ("torque", "gravity"))
    bound = header_bound(form, interp=interp, real=real)
    assert np.all(np.abs(out["torque"] - exact("rod3", *given)) <= bound)
    gravity = exact("rod3", given[0], 0 * qd, 0 * qdd)
    assert np.all(np.abs(out["gravity"] - gravity) <= bound)  # the gravity bound is the torque's at most
    truth_near = exact("rod3", q, qd, qdd)
    assert np.all(np.abs(near["torque"] - truth_near) <= bound)  # and at q itself: the same certificate, so
    moved = np.abs(exact("rod3", *given) - truth_near)  # the two outputs differ by at most 2 bounds plus
    assert np.all(np.abs(out["torque"] - near["torque"]) <= 2 * bound + moved)  # what rounding the input moved
    assert out["in_range"].all() and out["state_in_range"].all()
    if kind == "compute" and real == "float":
        assert np.array_equal(out["torque"], form.torque(*given, mode="float").astype(np.float32))


def test_fixed32_header_takes_any_int32_angle_of_a_periodic_joint(tmp_path):
    """fixed32: q near INT32's ends on a periodic joint (its sincos wraps a turn exactly; the frame
    offset is added in 64 bits) is in range, within the fixed32 bound of rnea, and bit for bit Python's."""
    from cstab.forms.computed.fixed import fixed_plan, formats, to_fixed

    form = rod3("compute")
    exe = compile_harness(tmp_path, generate(form, real="fixed32", parts=("torque",)), "cstab_rod3", 3)
    fmt = formats(form)
    q, qd, qdd = sample_states(robot("rod3"), 4, seed=9)
    ints = [to_fixed(x, k) for x, k in ((q, fmt.q), (qd, fmt.qd), (qdd, fmt.qdd))]
    ints[0][:, 1] = [2**31 - 1, -(2**31), 2**31 - 7, -(2**31) + 3]
    ints[0][:, 2] = [-(2**31), 2**31 - 1, 12345, -(2**30)]
    out = run_parts_harness(exe, *ints, ("torque",))
    tau = out["torque"] * 2.0 ** -fixed_plan(form, "torque").out_frac
    reals = [x / 2.0**k for x, k in zip(ints, (fmt.q, fmt.qd, fmt.qdd))]
    assert np.array_equal(tau, form.torque(*reals, mode="fixed32"))
    assert np.all(np.abs(tau - exact("rod3", *reals)) <= form.certified_error("fixed32"))
    assert out["in_range"].all() and out["state_in_range"].all()


def test_state_in_range_says_0_outside_the_certified_box(tmp_path):
    """Just beyond a state bound (qd, qdd), a bounded joint's range, or the wrap's limit: 0; inside: 1."""
    r = load_robot("rod3", ranges=("theta2=-1:1",))
    form = compile_plan(r, Target.parse("1%"))
    exe = compile_harness(tmp_path, generate(form, real="float", parts=("torque",)), "cstab_rod3", 3)
    v = np.array([j.velocity for j in r.joints])
    a = np.array([j.acceleration for j in r.joints])
    limit = wrap_of("float").limit
    q = np.zeros((6, 3))
    qd = np.zeros((6, 3))
    qdd = np.zeros((6, 3))
    qd[0] = 0.999 * v
    qdd[0] = -0.999 * a
    q[0] = [0.0, 0.999, limit]  # inside: theta3 periodic, at the wrap's limit
    qd[1, 2] = v[2] * 1.001
    qdd[2, 1] = -a[1] * 1.001
    q[3, 1] = 1.001  # theta2 bounded to [-1, 1]
    q[4, 2] = limit * 1.001
    q[5, 2] = np.nan
    out = run_parts_harness(exe, q, qd, qdd, ("torque",))
    assert out["state_in_range"].tolist() == [1, 0, 0, 0, 0, 0]
    assert out["in_range"].tolist() == [1, 1, 1, 0, 1, 1]  # in_range: the bounded joints' ranges only


def test_every_header_kind_says_its_robot_urdf_hash_and_state_bounds():
    """CSTAB_<NAME>_ROBOT, _URDF_SHA256 (of the rod's URDF text), _QD_MAX[] and _QDD_MAX[] (rounded
    towards 0) and state_in_range() in every kind, built under another --name."""
    r = robot("rod3")
    digest = hashlib.sha256(r.urdf_text.encode()).hexdigest()
    cases = [(rod3("grid"), "float", "cubic"), (rod3("plan"), "double", "linear"), (rod3("compute"), "float", "linear"),
             (rod3("compute"), "fixed32", "linear")]
    for form, real, interp in cases:
        text = generate(form, name="ur5", real=real, interp=interp, parts=("torque",))
        assert '#define CSTAB_UR5_ROBOT "rod3"' in text
        assert f'#define CSTAB_UR5_URDF_SHA256 "{digest}"' in text
        assert "extern const cstab_ur5_real CSTAB_UR5_QD_MAX[CSTAB_UR5_DOF];" in text
        assert "extern const cstab_ur5_real CSTAB_UR5_QDD_MAX[CSTAB_UR5_DOF];" in text
        assert "int cstab_ur5_state_in_range(const cstab_ur5_real q[CSTAB_UR5_DOF]" in text
    float_text = generate(rod3("plan"), real="float")
    assert "CSTAB_ROD3_QD_MAX[CSTAB_ROD3_DOF] = {3.1415925f, 3.1415925f, 3.1415925f}" in float_text  # below π


def test_a_program_can_refuse_a_header_of_another_robot(tmp_path):
    """A ur10 header built --name ur5 is caught: the program compares CSTAB_<NAME>_ROBOT and
    _URDF_SHA256 with what it was written for and refuses the header of another robot."""
    (tmp_path / "arm.h").write_text(generate(rod3("plan"), name="ur5", real="float", parts=("gravity",)))
    (tmp_path / "main.c").write_text(
        '#include <stdio.h>\n#include <string.h>\n#include "arm.h"\n'
        "int main(int argc, char **argv)\n{\n    (void)argc;\n"
        '    if (strcmp(CSTAB_UR5_ROBOT, argv[1]) != 0 || strcmp(CSTAB_UR5_URDF_SHA256, argv[2]) != 0) {\n'
        '        printf("header of %s, not %s\\n", CSTAB_UR5_ROBOT, argv[1]);\n        return 1;\n    }\n'
        "    return 0;\n}\n")
    exe = tmp_path / "main"
    subprocess.run(["cc", *C_FLAGS, str(tmp_path / "main.c"), "-o", str(exe)], check=True, timeout=120)
    digest = hashlib.sha256(robot("rod3").urdf_text.encode()).hexdigest()
    assert subprocess.run([str(exe), "rod3", digest], check=False).returncode == 0
    refused = subprocess.run([str(exe), "ur5", digest], check=False, capture_output=True, text=True)
    assert refused.returncode == 1 and refused.stdout == "header of rod3, not ur5\n"


def test_a_urdf_hash_is_of_the_file_bytes_crlf_included(tmp_path):
    source = Path(__file__).parent / "urdf" / "tilted_base.urdf"
    crlf = tmp_path / "crlf.urdf"
    crlf.write_bytes(source.read_bytes().replace(b"\n", b"\r\n"))
    for path in (source, crlf):
        assert load_robot(str(path)).sha256 == hashlib.sha256(path.read_bytes()).hexdigest()

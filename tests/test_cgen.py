"""Generated C headers: golden files, strict C99 and C++17 builds, and numbers checked by running
them; a periodic joint far out wrapped within its bound, one prefix per header in a translation
unit, the prefix made from the robot's name, the storage build prints."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from cbuild import compile_harness, run_harness
from conftest import eval_values, exact, random_states, robot, run, run_cli, table

from cstab import load
from cstab.cgen import c_name, generate, header_bound, literal, operation_count
from cstab.files import hdf5
from cstab.forms.grid.build import build
from cstab.forms.plan.compile import compile_plan
from cstab.reduce.target import Target

# One worker runs this module (pytest-xdist --dist loadgroup): its grids are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("cgen")

GOLDEN = Path(__file__).parent / "golden"


@pytest.mark.parametrize("name", ["rod1"])  # rod3 headers of every kind: test_golden.py
def test_golden_headers(name):
    """The header for the built-in rods is exactly the reviewed one (UPDATE_GOLDEN=1 rewrites it)."""
    text = generate(table(name, ("8",), "0.1%"), filename=f"{name}.h")
    path = GOLDEN / f"{name}.h"
    if os.environ.get("UPDATE_GOLDEN"):
        path.write_text(text)
    assert text == path.read_text()


def _check_against_eval_and_rnea(t, name, header, prefix, tmp_path, interp, lang, seed, tol_float):
    r = robot(name)
    exe = compile_harness(tmp_path / lang, header, prefix, r.dof, lang)
    for on_nodes in (True, False):
        q, qd, qdd = random_states(r, 300, seed=seed + on_nodes, on_nodes_of=t if on_nodes else None)
        # the harness reads float: evaluate Python on the same (rounded) states
        q, qd, qdd = (x.astype(np.float32).astype(np.float64) for x in (q, qd, qdd))
        got, inside = run_harness(exe, q, qd, qdd)
        ref = exact(name, q, qd, qdd)
        ours = t.torque(q, qd, qdd, interp)
        scale = np.abs(ref).max()
        assert np.all(inside == 1)
        assert np.abs(got - ours).max() <= tol_float * scale  # C == cstab eval to float rounding
        if on_nodes:
            assert np.abs(got - ref).max() <= tol_float * scale + t.error_bound.max()
        else:  # within the interpolation error that cstab eval shows, plus rounding
            assert np.all(np.abs(got - ref) <= np.abs(ours - ref) + tol_float * scale)


@pytest.mark.parametrize("lang", ["c", "c++"])
@pytest.mark.parametrize("interp", ["nearest", "linear", "cubic"])
def test_rod3_header_runs_like_eval_and_rnea(tmp_path, lang, interp):
    t = table("rod3", ("8",), "0")
    header = generate(t, real="float", interp=interp)
    _check_against_eval_and_rnea(t, "rod3", header, "cstab_rod3", tmp_path, interp, lang, 20, 2e-6)


@pytest.mark.parametrize("interp", ["nearest", "linear", "cubic"])
def test_ur5_header_in_double(tmp_path, interp):
    t = table("ur5", ("3",), "0.1%")
    header = generate(t, name="arm", real="double", interp=interp)
    _check_against_eval_and_rnea(t, "ur5", header, "cstab_arm", tmp_path, interp, "c", 30, 1e-12)


def test_panda_bounded_joints_clamp_and_report_out_of_range(tmp_path):
    t = table("panda", ("2",), "0.1%")
    exe = compile_harness(tmp_path, generate(t, real="double"), "cstab_panda", 7, "c")
    r = robot("panda")
    q, qd, qdd = random_states(r, 20, seed=40)
    upper = np.array([j.upper for j in r.joints])
    lower = np.array([j.lower for j in r.joints])
    beyond = q.copy()
    beyond[:, 3] = upper[3] + 0.5  # joint 4 is bounded
    clamped = q.copy()
    clamped[:, 3] = upper[3]
    got_beyond, inside = run_harness(exe, beyond, qd, qdd)
    got_clamped, inside_clamped = run_harness(exe, clamped, qd, qdd)
    assert np.all(inside == 0) and np.all(inside_clamped == 1)
    assert got_beyond == pytest.approx(got_clamped, abs=1e-12)
    below = q.copy()
    below[:, 1] = lower[1] - 1.0
    assert np.all(run_harness(exe, below, qd, qdd)[1] == 0)


def test_periodic_joints_wrap(tmp_path):
    t = table("rod3", ("8",), "0")
    exe = compile_harness(tmp_path, generate(t, real="double"), "cstab_rod3", 3)
    q, qd, qdd = random_states(robot("rod3"), 50, seed=41)
    shifted = q + np.array([0.0, 2 * np.pi, -4 * np.pi])
    a, _ = run_harness(exe, q, qd, qdd)
    b, inside = run_harness(exe, shifted, qd, qdd)
    assert np.all(inside == 1) and a == pytest.approx(b, abs=1e-9)


def test_header_numbers_are_the_hdf5_numbers(tmp_path):
    """One engine, two writers: the header's table is the float32 (or float64) HDF5 table."""
    for real, dtype in (("float", "float32"), ("double", "float64")):
        t, _ = build(robot("rod3"), resolution=["6"], tolerance=Target.parse("0.1%"), dtype=dtype)
        hdf5.write(t, tmp_path / f"{real}.h5")
        data = load(tmp_path / f"{real}.h5").data
        t64, _ = build(robot("rod3"), resolution=["6"], tolerance=Target.parse("0.1%"))
        header = generate(t64, real=real)
        block = header.split("_table[CSTAB_ROD3_NODES][CSTAB_ROD3_COEFFS] = {", 1)[1].split("};", 1)[0]
        numbers = np.array([float(x.rstrip("f")) for x in re.findall(r"[-+0-9.e]+f?(?=[,}])", block)])
        assert numbers.astype(data.dtype).tolist() == data.ravel().tolist()


def test_literals_round_trip():
    for value in (np.pi, -1e-30, 1.0, 123456789.0, 1 / 3, -0.0):
        assert np.float32(literal(value, "float").rstrip("f")) == np.float32(value)
        assert float(literal(value, "double")) == value


def test_same_table_same_header_bytes(fresh_dir):
    for out in ("a.h", "b.h"):
        res = run_cli("build", "rod3", "--resolution", "4", "-o", out, "-q")
        assert res.exit_code == 0, res.output
    assert Path("a.h").read_text().replace("a.h", "X") == Path("b.h").read_text().replace("b.h", "X")
    assert "Generated by cstab" in Path("a.h").read_text() and not re.search(r"20\d\d-\d\d-\d\d", Path("a.h").read_text())


def test_no_libm_no_heap_no_stdio(tmp_path):
    """The implementation's object file needs no library symbol (the compiler may use mem*)."""
    for interp in ("nearest", "linear"):
        (tmp_path / "t.h").write_text(generate(table("ur5", ("3",), "0.1%"), name="ur5", interp=interp))
        (tmp_path / "impl.c").write_text('#define CSTAB_UR5_IMPLEMENTATION\n#include "t.h"\n')
        obj = tmp_path / "impl.o"
        subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-c",
                        str(tmp_path / "impl.c"), "-o", str(obj)], check=True, timeout=120)
        undefined = subprocess.run(["nm", "-u", str(obj)], capture_output=True, text=True, check=True).stdout.split()
        names = {u for u in undefined if u != "U"}
        assert names <= {"memset", "memcpy", "memmove"}, names


def test_c_names_are_identifiers():
    assert c_name("UR5-e") == "ur5_e" and c_name("2dof_planar") == "r2dof_planar"
    assert c_name("ünïcode arm") == "n_code_arm"


def test_operation_count_matches_the_memo_for_the_torque_part():
    """Without pruning, the emitted torque is n(n+1)/2 + n multiply-adds per joint (the memo's
    count), plus the n(n+1)/2 velocity products once; nearest look-up adds one multiplication
    and two additions per grid axis."""
    from cstab.forms.grid.lazy import LazyTable
    from cstab.model.dynamics import Dynamics

    r = robot("rod3")
    full = LazyTable.of(r, Dynamics(r), 4)  # every coefficient kept
    n, axes = r.dof, len(full.grid.axes)
    per_joint = n * (n + 1) // 2 + n
    assert operation_count(full, interp="nearest") == {"multiplications": n * per_joint + n * (n + 1) // 2 + axes,
                                                "additions": n * per_joint + 2 * axes}
    reduced = operation_count(table("rod3", ("4",), "0"), interp="nearest")  # exact zeros pruned: fewer
    assert reduced["multiplications"] < n * per_joint + n * (n + 1) // 2 + axes


def test_cross_compile_for_cortex_m4(tmp_path):
    gcc = shutil.which("arm-none-eabi-gcc")
    if gcc is None:
        if os.environ.get("CSTAB_REQUIRE_CROSS"):
            pytest.fail("arm-none-eabi-gcc is required here (make test installs gcc-arm-none-eabi)")
        pytest.skip("arm-none-eabi-gcc not installed (make test installs gcc-arm-none-eabi)")
    (tmp_path / "t.h").write_text(generate(table("rod3", ("8",), "0.1%")))
    (tmp_path / "impl.c").write_text('#define CSTAB_ROD3_IMPLEMENTATION\n#include "t.h"\n')
    obj = tmp_path / "impl.o"
    subprocess.run([gcc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-mcpu=cortex-m4", "-mthumb",
                    "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-Os", "-c", str(tmp_path / "impl.c"), "-o", str(obj)],
                   check=True, timeout=120)
    size = subprocess.run(["arm-none-eabi-size", str(obj)], capture_output=True, text=True, check=True).stdout
    text, data = (int(x) for x in size.splitlines()[1].split()[:2])
    assert 0 < text + data < 64 * 1024
    undefined = subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], capture_output=True, text=True).stdout.split()
    assert {u for u in undefined if u != "U"} <= {"memset", "memcpy"}


def test_cubic_header_with_bounded_axes_matches_eval(tmp_path):
    """Cubic on bounded axes (quadratic ghost nodes at the ends), C against the Python evaluation, on
    so101 (every joint bounded; the Panda's bounded joints: test_panda_bounded_joints_clamp...)."""
    t = table("so101", ("3",), "0.1%")  # M = 3: every cell touches an end
    exe = compile_harness(tmp_path, generate(t, real="double", interp="cubic"), "cstab_so101", 6)
    q, qd, qdd = random_states(robot("so101"), 100, seed=42)
    got, _ = run_harness(exe, q, qd, qdd)
    assert got == pytest.approx(t.torque(q, qd, qdd, "cubic"), abs=1e-9 * np.abs(got).max())


def test_c_matches_the_cstab_eval_command(fresh_dir):
    """The compiled header and `cstab eval` on the same states file (float rounding apart)."""
    assert run_cli("build", "rod3", "--resolution", "8", "-o", "t.h5", "-q").exit_code == 0
    assert run_cli("build", "rod3", "--resolution", "8", "-o", "t.h", "-q").exit_code == 0
    q, qd, qdd = random_states(robot("rod3"), 60, seed=43)
    q, qd, qdd = (x.astype(np.float32).astype(np.float64) for x in (q, qd, qdd))
    np.savetxt("s.csv", np.hstack([q, qd, qdd]), delimiter=",", fmt="%.17g")
    out = run_cli("eval", "t.h5", "--states", "s.csv").stdout
    evald = eval_values(out)
    exe = compile_harness(fresh_dir / "c", Path("t.h").read_text(), "cstab_rod3", 3)
    got, _ = run_harness(exe, q, qd, qdd)
    assert np.abs(got - evald).max() <= 2e-6 * np.abs(evald).max()


def test_build_and_header_agree_on_the_headers_storage(fresh_dir):
    res = run("build", "rod3", "--resolution", "4", "-o", "r.h")
    assert res.exit_code == 0
    line = next(x for x in res.output.splitlines() if x.startswith("header "))
    count = int(line.split()[1].replace(",", ""))
    text = Path("r.h").read_text()
    assert f"#define CSTAB_ROD3_TABLE_BYTES {count}u" in text and f"{count} bytes of float in this header" in text


@pytest.mark.parametrize("kind", ["compute", "plan"])
def test_a_computed_or_plan_header_wraps_a_periodic_joint_far_out_within_its_bound(tmp_path, kind):
    """At |q| near 1000 rad the float header's own sine and cosine were off beyond the printed bound
    while in_range() said 1, then in_range() said 0 there: now the header wraps the periodic joint
    (forms/wrap.py), so in_range() is 1 and the bound holds there as within the range; beyond the
    wrap's float limit state_in_range() is 0, and `cstab eval` warns beyond the double one."""
    from cbuild import compile_harness, run_parts_harness
    from test_compute import computed
    from test_plan import plan

    from cstab.cgen import generate
    from cstab.forms.wrap import wrap_of

    r = robot("ur5")
    f = computed("ur5", "1%") if kind == "compute" else plan("ur5", "1%")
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

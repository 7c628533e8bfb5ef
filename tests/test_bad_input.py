"""Bad input: one clear line on stderr (an unknown joint's closest name suggested, a tolerance
above 100% refused), a non-zero exit, no traceback, nothing half-written."""

from __future__ import annotations

import re
from pathlib import Path

import h5py
import pytest
from conftest import run, run_cli

from cstab.model.robots import erd_robots

UR5 = erd_robots()["ur5_robot"].read_text()


def mutate(old: str, new: str, count: int = 1, regex: bool = False) -> str:
    text = re.sub(old, new, UR5, count=count, flags=re.S) if regex else UR5.replace(old, new, count)
    assert text != UR5, old
    return text


URDF_CASES = {
    "empty": ("", "the file is empty"),
    "not_xml": ("this is not <xml", "not valid XML"),
    "not_urdf": ('<?xml version="1.0"?><sdf><model/></sdf>', "not a URDF"),
    "negative_mass": (mutate('<mass value="8.393"/>', '<mass value="-8.393"/>'), "mass -8.393"),
    "massless_joint": (mutate(r'<link name="wrist_3_link">.*?</link>', '<link name="wrist_3_link"/>', regex=True)
                       .replace('<link name="ee_link">', '<link name="ee_x">').replace('link="ee_link"', 'link="ee_x"'),
                       "moves no mass"),
    "not_positive_definite": (mutate('ixx="0.22689067591"', 'ixx="-1.0"'), "not positive semi-definite"),
    "triangle_inequality": (mutate(r'(<link name="upper_arm_link">.*?<inertia )ixx="[^"]+"', r'\1ixx="5.0"', regex=True),
                            "triangle inequality"),
    "empty_range": (mutate('lower="-3.14159265359" upper="3.14159265359"', 'lower="1.0" upper="-1.0"'), "empty range"),
    "zero_axis": (mutate('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>'), "zero axis"),
    "duplicate_joint": (mutate('name="wrist_1_joint"', 'name="elbow_joint"'), "duplicate joint name"),
    "duplicate_link": (UR5.replace("</robot>", '<link name="forearm_link"/></robot>'), "duplicate link name"),
    "kinematic_loop": (UR5.replace("</robot>", '<joint name="loopy" type="fixed"><parent link="base_link"/>'
                                   '<child link="wrist_3_link"/></joint></robot>'), "kinematic loop"),
    "floating_base": (mutate('<joint name="shoulder_pan_joint" type="revolute">',
                             '<joint name="shoulder_pan_joint" type="floating">'),
                      "joint shoulder_pan_joint is a floating joint carrying its base.*--fixed-base"),
    "floating_joint": (mutate('<joint name="elbow_joint" type="revolute">',
                              '<joint name="elbow_joint" type="floating">'), "--lock elbow_joint"),
    "planar": (mutate('<joint name="elbow_joint" type="revolute">', '<joint name="elbow_joint" type="planar">'),
               "--lock elbow_joint"),
}
MIMIC = mutate('<joint name="elbow_joint" type="revolute">',
               '<joint name="elbow_joint" type="revolute"><mimic joint="shoulder_lift_joint"/>')


invoke = run_cli


def assert_one_line_error(result, pattern: str, code: int = 1):
    assert result.exit_code == code, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert "Traceback" not in result.output
    lines = [line for line in result.output.splitlines() if line.startswith("Error")]
    assert len(lines) == 1 and re.search(pattern, lines[0]), result.output


@pytest.mark.parametrize("case", sorted(URDF_CASES))
def test_bad_urdf_is_refused_clearly(fresh_dir, case):
    text, pattern = URDF_CASES[case]
    Path("bad.urdf").write_text(text)
    result = invoke("build", "bad.urdf", "--resolution", "2", "-o", "out.h5")
    assert_one_line_error(result, pattern)
    assert not Path("out.h5").exists() and not list(fresh_dir.glob(".out.h5.*"))


def test_bad_files(fresh_dir, monkeypatch):
    assert_one_line_error(invoke("build", "missing.urdf"), "no such file")
    Path("adir.urdf").mkdir()
    assert_one_line_error(invoke("build", "adir.urdf"), "is a directory")
    Path("secret.urdf").write_text(UR5)
    original = Path.read_bytes  # a URDF is read as its bytes (its sha256 is theirs)

    def deny(self, *args, **kwargs):
        if self.name == "secret.urdf":
            raise PermissionError(13, "Permission denied")
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Path, "read_bytes", deny)  # as root, chmod cannot make a file unreadable
    assert_one_line_error(invoke("build", "secret.urdf"), "permission denied")


def test_warnings_not_errors(fresh_dir):
    """A revolute joint without limits, missing meshes, a name that is not a C identifier: warn and build."""
    text = UR5.replace('<limit effort="150.0" lower="-3.14159265359" upper="3.14159265359" velocity="3.15"/>', "", 1)
    text = text.replace("package://example-robot-data/robots/ur_description/meshes/ur5/visual/base.dae",
                        "meshes/missing.dae", 1)
    text = re.sub(r'<robot name="[^"]*"', '<robot name="ur5-e arm"', text, count=1)
    Path("arm.urdf").write_text(text)
    result = invoke("build", "arm.urdf", "--resolution", "2", "-o", "arm.h")
    assert result.exit_code == 0, result.output
    assert "revolute without limits" in result.output
    assert "mesh file(s) not found" in result.output
    assert "not a C identifier" in result.output and "cstab_ur5_e_arm" in result.output
    assert "cstab_ur5_e_arm_torque(" in Path("arm.h").read_text()


# Each option's check on rod3 where the arm does not matter: rod3's reduction (which runs before
# the grid's options are checked) takes milliseconds, UR5's a second. UR5 where it does: a bounded
# joint (rod3's are periodic), a robot that is not a built-in model.
@pytest.mark.parametrize("name,args,pattern", [
    ("rod3", ["--resolution", "0"], r"--resolution 0: must be 1"),
    ("rod3", ["--resolution", "-3"], r"must be 1 to"),
    ("rod3", ["--resolution", "1000000"], r"must be 1 to 100000"),
    ("rod3", ["--resolution", "x"], r"not a whole number"),
    ("rod3", ["--resolution", "foo=3"], r"no joint 'foo'; valid joints: theta1, theta2, theta3"),
    ("rod3", ["--range", "foo=0:1"], r"no joint 'foo'"),
    ("rod3", ["--range", "theta2=2:1"], r"LO must be below HI"),
    ("rod3", ["--range", "theta2"], r"JOINT=LO:HI"),
    ("rod3", ["--lock", "foo=0"], r"no joint 'foo'"),
    ("ur5", ["--lock", "elbow_joint=9"], r"outside the joint's range"),
    ("rod3", ["--lock", "theta2"], r"JOINT=VALUE"),
    ("rod3", ["--tolerance", "-1"], r"zero or positive"),
    ("rod3", ["--tolerance", "abc"], r"not a number"),
    ("rod3", ["--max-velocity", "0"], r"must be positive"),
    ("rod3", ["--max-acceleration", "theta2=nan"], r"not a finite number"),
    ("rod3", ["--max-memory", "1MiB", "--resolution", "5000"], r"needs 5.0 GiB .* --max-memory"),
    ("rod3", ["--max-memory", "lots"], r"give a size"),
    ("ur5", ["--param", "m=1"], r"--param applies to the built-in models only"),
    ("rod3", ["--max-error", "abc"], r"^Error: --max-error: 'abc' is not a number$"),  # said once, not per form
    ("rod3", ["--max-error", "200%"], r"^Error: --max-error 200%: above 100%"),
])
def test_bad_build_options(fresh_dir, name, args, pattern):
    assert_one_line_error(invoke("build", name, "-o", "t.h5", *args), pattern)
    assert not Path("t.h5").exists()


def test_header_too_large_for_firmware_is_refused_before_the_work(fresh_dir):
    result = invoke("build", "rod3", "-o", "rod3.h", "--resolution", "2000")  # 412 MiB of numbers
    assert_one_line_error(result, r"C header .* would hold up to .* --max-error")
    assert not Path("rod3.h").exists()


def test_bad_params_and_robot_names(fresh_dir):
    assert_one_line_error(invoke("build", "rod3", "--param", "mass=1"), r"valid names: I1, m2")
    assert_one_line_error(invoke("build", "rod3", "--param", "m2=-1"), r"must be positive")
    assert_one_line_error(invoke("build", "rod3", "--param", "m2=heavy"), r"not a number")
    assert_one_line_error(invoke("build", "nosuchrobot"), r"unknown robot 'nosuchrobot'.*ur5")


def test_bad_outputs(fresh_dir):
    assert_one_line_error(invoke("build", "rod1", "-o", "nodir/t.h5"), "does not exist")
    assert_one_line_error(invoke("build", "rod1", "-o", "/proc/t.h5"), "cannot write")
    Path("t.h5").write_text("precious")
    assert_one_line_error(invoke("build", "rod1", "-o", "t.h5"), "--force")
    assert Path("t.h5").read_text() == "precious"
    Path("d.h5").mkdir()
    assert_one_line_error(invoke("build", "rod1", "-o", "d.h5"), "is a directory", code=2)  # click: a usage error


def test_bad_tables(fresh_dir):
    Path("x.h5").write_text("not hdf5")
    assert_one_line_error(invoke("inspect", "x.h5"), "not an HDF5 file")
    with h5py.File("other.h5", "w") as f:
        f["a"] = 1
    assert_one_line_error(invoke("eval", "other.h5", "--q", "0"), "not a cstab table")
    assert invoke("build", "rod3", "-o", "t.h5", "-q", "--resolution", "4").exit_code == 0
    data = Path("t.h5").read_bytes()
    Path("cut.h5").write_bytes(data[: len(data) // 3])
    assert_one_line_error(invoke("inspect", "cut.h5"), "truncated or corrupt|not an HDF5")
    Path("new.h5").write_bytes(data)
    with h5py.File("new.h5", "a") as f:
        f.attrs["schema_version"] = 7
    assert_one_line_error(invoke("inspect", "new.h5"), "newer cstab")
    with h5py.File("gutted.h5", "w") as f:
        f.attrs["format"] = "cstab-table"
        f.attrs["schema_version"] = 1
    assert_one_line_error(invoke("inspect", "gutted.h5"), "truncated or corrupt")


@pytest.mark.parametrize("args,pattern", [
    (["--q", "0,0", "--qd", "0,0,0", "--qdd", "0,0,0"], r"has 2 values but the table has dof=3"),
    (["--q", "0,0,nan", "--qd", "0,0,0", "--qdd", "0,0,0"], r"NaN or infinity"),
    (["--q", "0,0,inf", "--qd", "0,0,0", "--qdd", "0,0,0"], r"NaN or infinity"),
    (["--q", "0,a,0", "--qd", "0,0,0", "--qdd", "0,0,0"], r"not a comma-separated list"),
    (["--qd", "0,0,0"], r"--q is missing"),
])
def test_bad_eval_states(fresh_dir, args, pattern):
    assert invoke("build", "rod3", "-o", "t.h5", "-q", "--resolution", "4").exit_code == 0
    assert_one_line_error(invoke("eval", "t.h5", *args), pattern)


def test_bad_states_file(fresh_dir):
    assert invoke("build", "rod3", "-o", "t.h5", "-q", "--resolution", "4").exit_code == 0
    Path("s.csv").write_text("0,0,0,0,0,0,0,0,0\n1,2,3,4\n")  # q alone (3) or q, qd (6) would be fine
    assert_one_line_error(invoke("eval", "t.h5", "--states", "s.csv"), r"s.csv:2: 4 values where line 1 has 9")
    Path("w.csv").write_text("# a comment\n1,2,3,4\n")
    assert_one_line_error(invoke("eval", "t.h5", "--states", "w.csv"), r"w.csv:2: 4 values \(expected 3, 6 or 9: q1")
    Path("n.csv").write_text("0,0,0,0,0,0,0,0,nan\n")
    assert_one_line_error(invoke("eval", "t.h5", "--states", "n.csv"), r"NaN or infinity")
    assert_one_line_error(invoke("eval", "t.h5", "--states", "none.csv"), r"no such file")


def test_usage_errors_exit_2():
    result = invoke("build")
    assert result.exit_code == 2 and "Missing argument" in result.output
    assert invoke("build", "rod1", "--interp", "quintic").exit_code == 2
    assert "Exit codes: 0 success, 1 error, 2 usage error" in invoke("--help").output


def test_mimic_joints_are_held_at_their_reference_with_a_notice_naming_them(fresh_dir):
    """A joint that follows another is not modelled: the pair is locked at its reference (0 within
    its range), a one-line warning names both, and the build goes on; --lock chooses the values."""
    Path("mimic.urdf").write_text(MIMIC)
    result = invoke("build", "mimic.urdf", "--resolution", "2", "-o", "out.h5")
    assert result.exit_code == 0, result.output
    warning = [line for line in result.stderr.splitlines() if "mimic joints" in line]
    assert len(warning) == 1 and "shoulder_lift_joint=0" in warning[0] and "elbow_joint=0" in warning[0]
    from cstab import load

    assert load("out.h5").provenance.locked == {"shoulder_lift_joint": 0.0, "elbow_joint": 0.0}
    chosen = invoke("build", "mimic.urdf", "--resolution", "2", "-o", "mine.h5",
                    "--lock", "shoulder_lift_joint=0.5", "--lock", "elbow_joint=0.5")
    assert chosen.exit_code == 0 and "mimic joints" not in chosen.stderr
    assert load("mine.h5").provenance.locked == {"shoulder_lift_joint": 0.5, "elbow_joint": 0.5}


def test_unknown_joint_names_suggest_the_closest_and_long_lists_are_cut(fresh_dir):
    assert "did you mean elbow_joint?" in run_cli("build", "ur5", "--range", "elbo=0:1").output
    out = run_cli("build", "panda", "--lock", "panda_finger_joint=0").output
    assert "did you mean panda_finger_joint" in out and len(out.strip().splitlines()) == 1


def test_tolerance_above_100_percent_is_refused(fresh_dir):
    res = run("build", "rod3", "--tolerance", "200%")
    assert res.exit_code == 1 and "at most 100%" in res.output

"""What a new user tries next (issue: README examples, defaults, names, formats, help), through the real CLI."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import eval_values, run_cli

from cstab import load

run = run_cli


@pytest.fixture
def rod3_table(fresh_dir):
    assert run("build", "rod3", "--resolution", "4", "-o", "t.h5", "-q").exit_code == 0
    return fresh_dir / "t.h5"


def test_eval_defaults_velocity_and_acceleration_to_rest(rod3_table):
    res = run("eval", "t.h5", "--q", "0.3,0.8,-0.4")
    assert res.exit_code == 0, res.output
    tau = eval_values(res.output)[0]
    assert tau == pytest.approx(load("t.h5").torque([0.3, 0.8, -0.4], [0, 0, 0], [0, 0, 0]), abs=1e-12)


def test_states_csv_with_header_row_and_comments(rod3_table):
    Path("s.csv").write_text("q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3\n# a comment\n0.3,0.8,-0.4,0,0,0,0,0,0\n")
    res = run("eval", "t.h5", "--states", "s.csv")
    lines = res.output.strip().splitlines()
    assert res.exit_code == 0 and lines[0] == "theta1,theta2,theta3" and len(lines) == 2, res.output


def test_eval_warns_with_the_count_of_states_outside_the_bounds(rod3_table):
    Path("s.csv").write_text("0.3,0.8,-0.4,0,0,0,0,0,0\n0.3,0.8,-0.4,0,0,90,0,0,0\n0.3,0.8,-0.4,0,0,0,0,0,900\n")
    res = run_cli("eval", "t.h5", "--states", "s.csv")
    assert res.exit_code == 0 and "2 of 3 states lie outside" in res.stderr and "outside" not in res.stdout


def test_tolerance_above_100_percent_is_refused(fresh_dir):
    res = run("build", "rod3", "--tolerance", "200%")
    assert res.exit_code == 1 and "at most 100%" in res.output


@pytest.mark.parametrize("name, suffix", [("rod3.txt", "unknown suffix"), ("rod3.hpp", None), ("rod3.hdf5", None)])
def test_output_suffix_picks_or_refuses_the_format(fresh_dir, name, suffix):
    res = run("build", "rod3", "--resolution", "4", "-o", name, "-q")
    if suffix:
        assert res.exit_code == 1 and suffix in res.output and not Path(name).exists()
    else:
        assert res.exit_code == 0
        head = Path(name).read_bytes()[:8]
        assert head.startswith(b"/*") == name.endswith(".hpp") and head.startswith(b"\x89HDF") == name.endswith(".hdf5")


def test_format_contradicting_the_suffix_and_ignored_options_are_refused(fresh_dir):
    assert "contradicts" in run("build", "rod3", "--format", "c", "-o", "x.h5").output
    assert "--dtype sets an HDF5" in run("build", "rod3", "-o", "x.h", "--dtype", "float32").output
    assert "--real sets a C header" in run("build", "rod3", "-o", "x.h5", "--real", "double").output
    assert not list(Path(".").iterdir())


def test_dash_writes_the_header_to_stdout(fresh_dir):
    done = subprocess.run([sys.executable, "-m", "cstab", "build", "rod3", "--resolution", "4", "-o", "-"],
                          capture_output=True, text=True, cwd=fresh_dir, timeout=120)
    assert done.returncode == 0 and done.stdout.startswith("/*\n * rod3.h -- cstab")
    assert "wrote" not in done.stdout and "grid" in done.stderr and not (fresh_dir / "-").exists()
    assert "cannot be written to stdout" in run("build", "rod3", "-o", "-", "--format", "hdf5").output


def test_robots_into_a_closed_pipe_exits_cleanly():
    done = subprocess.run(f"set -o pipefail; {sys.executable} -m cstab robots | head -1", shell=True,
                          executable="/bin/bash", capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.startswith("rod1") and "Error" not in done.stderr


def test_unknown_name_suggests_the_closest(fresh_dir):
    res = run("build", "ur55")
    assert res.exit_code == 1 and "did you mean ur5?" in res.output and len(res.output) < 200


@pytest.mark.parametrize("name", ["UR5", "ur5_limited", "talos_arm"])
def test_names_in_any_case_and_from_the_loaders(fresh_dir, name):
    res = run("build", name, "--max-error", "1%", "--method", "compute", "-o", "x.h5", "-q")
    assert res.exit_code == 0, res.output


def test_a_directory_does_not_hide_a_robot_name(fresh_dir):
    Path("ur5").mkdir()
    assert run("build", "ur5", "--max-error", "1%", "--method", "compute", "-o", "x.h5", "-q").exit_code == 0


def test_shell_completion_offers_robot_names():
    done = subprocess.run([sys.executable, "-m", "cstab"], capture_output=True, text=True, timeout=120,
                          env={"_CSTAB_COMPLETE": "bash_complete", "COMP_WORDS": "cstab build ur", "COMP_CWORD": "2",
                               "PATH": "/usr/bin:/bin"})
    assert "plain,ur5" in done.stdout.splitlines()


@pytest.mark.parametrize("plot", ["r", "r.jpg"])
def test_plot_suffix_is_checked_before_any_work(fresh_dir, plot):
    res = run("report", "rod3", "--plot", plot)
    assert res.exit_code == 1 and ".png, .svg, .pdf" in res.output and "Format" not in res.output


def test_every_subcommand_shows_an_example_and_the_list_is_not_cut():
    top = run("--help").output
    assert "..." not in top.split("Commands:")[1]
    for command in ("robots", "build", "excite", "fit", "inspect", "eval", "report", "simulate"):
        text = run(command, "--help").output
        assert "Examples:" in text and f"cstab {command}" in text, command
    assert "Seed of the random states" in run("report", "--help").output
    assert "interpolates between nodes" in run("eval", "--help").output
    assert "Tabulate JOINT" not in run("simulate", "--help").output


def test_repr_of_a_loaded_table_is_one_short_line(rod3_table):
    text = repr(load("t.h5"))
    assert text.startswith("<cstab grid of rod3") and len(text) < 120


def test_simulate_text_keeps_columns_apart_with_units(fresh_dir):
    assert run("build", "rod1", "--max-error", "1%", "-o", "r.h5", "-q").exit_code == 0
    res = run("simulate", "rod1", "--controllers", "pd,exact", "--table", "r.h5", "-q")
    assert res.exit_code == 0, res.output
    rows = [line for line in res.output.splitlines() if line.startswith(("pd", "exact"))]
    assert rows and all(" rad " in r and " N·m " in r and "rad0" not in r for r in rows)


def test_json_numbers_are_tidy():
    from cstab.cli.context import to_json

    text = to_json({"x": 0.1 * 3.5, "big": 2**60, "n": 3, "nan": float("nan")})
    assert '"x": 0.35' in text and "0.35000000000000003" not in text
    assert '"big": 1.152921504606847e+18' in text and '"n": 3' in text and '"nan": null' in text


def test_inspect_says_periodic_instead_of_a_turn_of_limits(fresh_dir):
    assert run("build", "ur5", "--max-error", "1%", "--method", "compute", "-o", "u.h5", "-q").exit_code == 0
    text = run("inspect", "u.h5").output
    assert "shoulder_pan_joint periodic" in text and "3.142" not in text
    info = __import__("json").loads(run("inspect", "u.h5", "--format", "json").output)
    assert all(j["periodic"] for j in info["joints"])


def test_build_and_header_agree_on_the_headers_storage(fresh_dir):
    res = run("build", "rod3", "--resolution", "4", "-o", "r.h")
    assert res.exit_code == 0
    line = next(x for x in res.output.splitlines() if x.startswith("header "))
    count = int(line.split()[1].replace(",", ""))
    text = Path("r.h").read_text()
    assert f"#define CSTAB_ROD3_TABLE_BYTES {count}u" in text and f"{count} bytes of float in this header" in text


def test_json_output_through_the_cli_has_no_float_noise(fresh_dir):
    import json

    res = run("simulate", "rod1", "--controllers", "pd", "--dt", "0.0035", "--format", "json", "-q")
    assert res.exit_code == 0 and '"dt": 0.0035' in res.output

    def floats(value):
        if isinstance(value, float):
            yield value
        elif isinstance(value, dict):
            for v in value.values():
                yield from floats(v)
        elif isinstance(value, list):
            for v in value:
                yield from floats(v)

    assert all(float(f"{x:.15g}") == x for x in floats(json.loads(res.output)))


def test_eval_states_take_q_alone_or_q_and_qd_with_the_rest_at_rest(fresh_dir):
    """One rule with --q/--qd/--qdd: rows of n, 2n or 3n values, the missing ones 0."""
    run_cli("build", "rod3", "--max-error", "1%", "-o", "rod3.h5", ok=True)
    (fresh_dir / "q.csv").write_text("q1,q2,q3\n0.3,0.8,-0.4\n")
    (fresh_dir / "qqd.csv").write_text("0.3,0.8,-0.4,0.5,-1.0,2.0\n")
    only_q = run_cli("eval", "rod3.h5", "--states", "q.csv", ok=True).output
    assert only_q == run_cli("eval", "rod3.h5", "--q", "0.3,0.8,-0.4", ok=True).output
    with_qd = run_cli("eval", "rod3.h5", "--states", "qqd.csv", ok=True).output
    assert with_qd == run_cli("eval", "rod3.h5", "--q", "0.3,0.8,-0.4", "--qd", "0.5,-1.0,2.0", ok=True).output
    (fresh_dir / "bad.csv").write_text("1,2,3,4\n")
    bad = run_cli("eval", "rod3.h5", "--states", "bad.csv")
    assert bad.exit_code == 1 and "expected 3, 6 or 9" in bad.output


def test_python_torque_defaults_qd_and_qdd_to_rest_like_the_cli():
    from conftest import table

    t = table("rod3", ("4",))
    q = np.array([[0.3, 0.8, -0.4]])
    assert np.array_equal(t.torque(q), t.torque(q, np.zeros_like(q), np.zeros_like(q)))
    assert np.array_equal(t.torque(q), t.gravity(q))


def test_inspect_or_eval_of_a_header_says_headers_are_for_c(fresh_dir):
    run_cli("build", "rod3", "--max-error", "1%", "-o", "rod3.h", ok=True)
    for cmd in (["inspect", "rod3.h"], ["eval", "rod3.h", "--q", "0,0,0"]):
        res = run_cli(*cmd)
        assert res.exit_code == 1 and "a C header, for firmware" in res.output and "rod3.h5" in res.output


def test_report_help_names_its_columns_as_they_are():
    out = run_cli("report", "--help", ok=True).output
    assert "fifth" not in out and "two more" in out

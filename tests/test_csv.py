"""One CSV rule for every file cstab reads and writes (schemas/csv.md): an optional header row
naming the columns (by name in any order, else by position), `#` comments, rows of q alone or of
q and qd with the rest at rest; eval's output, states, motion logs and trajectories alike."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import eval_values, run, run_cli

from cstab import load


def test_eval_output_has_a_header_of_joint_names_and_reads_back_as_states(fresh_dir):
    run_cli("build", "rod3", "--resolution", "4", "-o", "t.h5", "-q", ok=True)
    out = run_cli("eval", "t.h5", "--q", "0.3,0.8,-0.4", ok=True).stdout
    assert out.splitlines()[0] == "theta1,theta2,theta3"
    matrix = run_cli("eval", "t.h5", "--q", "0.3,0.8,-0.4", "--quantity", "mass-matrix", ok=True).stdout
    assert matrix.splitlines()[0].split(",")[:2] == ["theta1:theta1", "theta1:theta2"]
    Path("s.csv").write_text("qd1,q1,q2,q3,qd2,qd3\n0.5,0.3,0.8,-0.4,-1,2\n")  # by name, in any order
    by_name = eval_values(run_cli("eval", "t.h5", "--states", "s.csv", ok=True).stdout)[0]
    assert by_name == pytest.approx(load("t.h5").torque([0.3, 0.8, -0.4], [0.5, -1, 2]), abs=1e-12)
    Path("bad.csv").write_text("a,b,c\n1,2,3\n")
    assert "names no column q1, q2, q3" in run_cli("eval", "t.h5", "--states", "bad.csv").output


def test_fit_log_and_trajectory_read_with_or_without_a_header(fresh_dir):
    run_cli("excite", "rod3", "--simulate", "--noise", "0", "--seconds", "4", "--rate", "100", "-o", "log.csv", ok=True)
    lines = Path("log.csv").read_text().splitlines()
    Path("bare.csv").write_text("\n".join(lines[2:]) + "\n")  # t, q, qd, qdd, tau by position
    a = json.loads(run_cli("fit", "rod3", "--data", "log.csv", "--max-error", "1%", "-o", "a.h5", "--summary", "json",
                           ok=True).stdout)
    b = json.loads(run_cli("fit", "rod3", "--data", "bare.csv", "--max-error", "1%", "-o", "b.h5", "--summary",
                           "json", ok=True).stdout)
    assert a["friction"] == b["friction"]
    traj = "t,q1,q2,q3\n" + "".join(f"{k / 100},{0.1 * k / 100},0.2,0.3\n" for k in range(50))
    Path("traj.csv").write_text(traj)
    assert run_cli("simulate", "rod3", "--trajectory", "traj.csv", "--controllers", "pd").exit_code == 0
    Path("traj.csv").write_text("x,y\n1,2\n")
    assert "names no column t, q1" in run_cli("simulate", "rod3", "--trajectory", "traj.csv").output


def test_states_csv_with_header_row_and_comments(rod3_table):
    Path("s.csv").write_text("q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3\n# a comment\n0.3,0.8,-0.4,0,0,0,0,0,0\n")
    res = run("eval", "t.h5", "--states", "s.csv")
    lines = res.output.strip().splitlines()
    assert res.exit_code == 0 and lines[0] == "theta1,theta2,theta3" and len(lines) == 2, res.output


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

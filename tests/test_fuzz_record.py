"""The property tests' recorder (fuzz_record.py): what a check records is read back, and the summary
counts the robots, checks and states and names the worst ratio where it occurred; a figure it
rounds is never printed below itself."""

from __future__ import annotations

import fuzz_record
import numpy as np


def test_the_summary_names_the_worst_recorded_check_and_counts_what_was_tried(tmp_path, monkeypatch):
    monkeypatch.setattr(fuzz_record, "_root", [lambda: tmp_path])
    fuzz_record.record("robot a", "1%", "plan", "float", "torque", 300, [1e-3, 4e-3], [2e-3, 5e-3])
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw1")  # another process's file
    err = np.array([[1e-6, 2e-6], [3e-6, 1e-6]])
    fuzz_record.record("robot b", "0.1%", "compute", "double", "gravity", 200, err, [4e-6, 4e-6], [3e-6, 3e-6])
    records = fuzz_record.read(tmp_path)
    assert len(records) == 2 and {r["robot"] for r in records} == {"robot a", "robot b"}
    a = next(r for r in records if r["robot"] == "robot a")
    assert (a["index"], a["error"], a["bound"], a["ratio"]) == (1, 4e-3, 5e-3, 4e-3 / 5e-3)
    lines = fuzz_record.summary(records)
    assert lines[0].startswith("2 robots, 2 checks") and "500 states" in lines[0] and "0 checks over" in lines[0]
    assert lines[2] == ("worst ratio: 0.8 (measured error 0.004, certified bound 0.005) on robot a at 1%, plan, "
                        "float, torque[1]")
    assert any(line.strip().startswith("gravity (1 checks): 0.75 ") and "gravity[0]" in line for line in lines)


def test_a_rounded_ratio_or_bound_is_never_printed_below_itself():
    rng = np.random.default_rng(0)
    for x in np.concatenate([10.0 ** rng.uniform(-15, 6, 2000), [1.0, 1 + 2**-52, 0.3 + 2**-54, 9.99999]]):
        assert float(fuzz_record.up(x)) >= x, x
    assert fuzz_record.up(0.000758) == "0.000758" and fuzz_record.up(1.00001) == "1.001"


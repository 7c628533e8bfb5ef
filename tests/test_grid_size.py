"""A grid's size (the M that fits): without --resolution, build and fit take the largest M whose
file fits --max-size (64 MiB by default) and say so, a header counting its printed numbers;
report's default M is one a laptop builds in seconds."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from conftest import robot, run_cli

from cstab import load
from cstab.forms.grid.axes import uniform
from cstab.forms.grid.build import DEFAULT_MAX_SIZE, fitting_resolution
from cstab.model.coefficients import CoefficientSet


@pytest.mark.parametrize("name, gone, m", [("ur5", {0}, 8), ("panda", set(), 3)])
def test_the_default_resolution_is_the_largest_that_fits_64_mib(name, gone, m):
    r = robot(name)
    node = CoefficientSet(r.dof).size * 8
    assert fitting_resolution(r, (), gone, node, DEFAULT_MAX_SIZE) == m
    assert uniform(r.joints, m, gone).size * node <= DEFAULT_MAX_SIZE < uniform(r.joints, m + 1, gone).size * node


def test_build_without_resolution_fits_max_size_and_says_so(fresh_dir):
    res = run_cli("build", "rod3", "-o", "t.h5", "--max-size", "1MiB")
    assert res.exit_code == 0, res.output
    m = int(re.search(r"resolution M = (\d+): the largest", res.stderr).group(1))
    assert "--max-error 1%" in res.stderr and "certified bound" in res.stdout
    said = float(re.search(r"certified within ([\d.e+-]+) N·m or N \(linear", res.stderr).group(1))
    assert said == pytest.approx(max(load("t.h5").certified_error("linear")), rel=1e-2)
    t = load("t.h5")
    assert {a.sections for a in t.grid.axes} == {m} and Path("t.h5").stat().st_size <= 2**20
    assert run_cli("build", "rod3", "-o", "u.h5", "--resolution", "4", "--max-size", "1MiB").exit_code == 1
    header = run_cli("build", "rod3", "-o", "t.h", "--max-size", "256KiB")
    assert header.exit_code == 0 and Path("t.h").stat().st_size <= 256 * 1024  # a header's printed numbers
    big = run_cli("build", "rod3", "-o", "u.h5", "--max-size", "300MiB")
    assert big.exit_code == 1 and "needs an explicit --resolution" in big.output and not Path("u.h5").exists()


def test_fit_without_max_error_builds_a_grid_that_fits_on_a_seven_joint_arm(fresh_dir):
    lock = ["--lock", "panda_finger_joint1=0", "--lock", "panda_finger_joint2=0"]
    run_cli("excite", "panda", *lock, "--simulate", "--seconds", "4", "--rate", "100", "-o", "log.csv", ok=True)
    res = run_cli("fit", "panda", *lock, "--data", "log.csv", "-o", "fit.h5", "--holdout", "0.2")
    assert res.exit_code == 0, res.output
    assert re.search(r"resolution M = \d+: the largest", res.stderr) and Path("fit.h5").stat().st_size <= DEFAULT_MAX_SIZE


def test_report_defaults_to_a_resolution_a_laptop_builds_in_seconds(fresh_dir):
    data = json.loads(run_cli("report", "rod3", "--samples", "50", "--target", "none", "--format", "json",
                              ok=True).stdout)
    assert [r["resolution"] for r in data["results"]] == [8]

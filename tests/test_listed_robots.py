"""Every robot `cstab robots` lists, as it comes, built at 0.1%, 1% and 5% as a user builds it
(CSTAB_LISTED_TARGETS: a comma-separated subset), its bound checked
against Pinocchio at random, corner and searched states (the slow tier: `make fuzz`, or
CSTAB_LISTED_ROBOTS=1). A floating-base robot, refused in one line, is built again with
--fixed-base, and one whose float rounding alone exceeds the target with --real double (the fix the
refusal names), as its user would. A robot the build refuses with a one-line error (an inertia that
breaks the triangle inequality, a bound over the target in double too) or that takes over a minute is
skipped with the reason; an internal error, or a state over the bound, fails.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from test_random_robots import check_torque, corner_states, searched

from cstab import load
from cstab.model.dynamics import Dynamics
from cstab.model.robots import load_robot, robot_names
from cstab.model.sampling import sample_states

pytestmark = pytest.mark.skipif(not os.environ.get("CSTAB_LISTED_ROBOTS"), reason="the slow tier (make fuzz)")
MINUTE = 60  # [s] a build longer than this is skipped, as the "builds within a minute"
TARGETS = os.environ.get("CSTAB_LISTED_TARGETS", "0.1%,1%,5%").split(",")


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("name", sorted(robot_names()))
def test_listed_robot_builds_at_each_target_within_its_bound(tmp_path, name, target):
    out = tmp_path / f"{name}.h5"
    command = [sys.executable, "-m", "cstab", "build", name, "--max-error", target, "-o", str(out), "-q"]
    try:
        done = subprocess.run(command, check=False, capture_output=True, text=True, timeout=MINUTE)
        fixed_base = done.returncode != 0 and "--fixed-base" in done.stderr  # a legged robot: as a user goes on
        if fixed_base:
            command = command + ["--fixed-base"]
            done = subprocess.run(command, check=False, capture_output=True, text=True, timeout=MINUTE)
        if done.returncode != 0 and "--real double" in done.stderr:  # float's rounding over the target: its fix
            done = subprocess.run(command + ["--real", "double"], check=False, capture_output=True, text=True,
                                  timeout=MINUTE)
    except subprocess.TimeoutExpired:
        pytest.skip(f"{name} at {target}: over {MINUTE} s")
    assert "internal error" not in done.stderr and "Traceback" not in done.stderr, done.stderr
    if done.returncode != 0:
        pytest.skip(f"{name} at {target}: refused: {done.stderr.strip().splitlines()[-1]}")
    form = load(out)
    r = load_robot(name, lock=tuple(f"{k}={v}" for k, v in form.provenance.locked.items()), fixed_base=fixed_base)
    dyn = Dynamics(r, threads=1)
    q, qd, qdd = sample_states(r, 300, 5)
    cq, cqd, cqdd = corner_states(r, 300, 6)
    q, qd, qdd = np.vstack([q, cq]), np.vstack([qd, cqd]), np.vstack([qdd, cqdd])
    for mode in form.modes:
        if form.certified_error(mode) is None:
            continue
        sq, sqd, sqdd = searched(form, dyn, mode, q, qd, qdd, 7)
        ratio = check_torque(name + " --fixed-base" * fixed_base, target, form.kind, form, dyn, mode,
                             np.vstack([q, sq]), np.vstack([qd, sqd]), np.vstack([qdd, sqdd]))
        assert ratio <= 1.0, f"{name} at {target}: the {form.kind} form in {mode} exceeds its bound {ratio:.3g}x"

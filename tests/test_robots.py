"""A ROBOT argument: names in any case and from example-robot-data's loaders, the closest name
suggested, a directory of the same name no obstacle, shell completion; robots whose inertias are
bad where it does not matter load with a warning, a floating-base robot is said to be held fixed
at its base."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import run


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


@pytest.mark.parametrize("name,link,said", [("tiago_no_hand", "base_antenna_left_link", "so it is ignored"),
                                            ("hyq", "lf_foot", "a placeholder: used as given")])
def test_robots_with_a_bad_inertia_where_it_does_not_matter_load_with_a_warning(name, link, said):
    """tiago's antennas (fixed to the base, not positive semi-definite) are no part of any
    dynamics a table holds; hyq's feet (a placeholder inertia 1e-4 below the robot's, positive
    semi-definite) cannot make a mass matrix indefinite: both load, saying so."""
    from cstab.model.robots import load_robot

    r = load_robot(name, fixed_base=name == "hyq")  # hyq is a legged robot: its base bolted to the world
    assert any(w.startswith(f"link {link} ") and said in w for w in r.warnings), r.warnings
    q = np.zeros((1, r.dof))
    from cstab.model.dynamics import Dynamics

    dyn = Dynamics(r)
    m = dyn.coefficients.mass_matrix(dyn.evaluate(q), dyn.coefficients.ids)
    assert np.linalg.eigvalsh(m).min() > 0


def test_a_floating_base_robot_is_said_to_be_held_fixed_at_its_base():
    from cstab.errors import RobotError
    from cstab.model.robots import load_robot

    with pytest.raises(RobotError, match="talos is a floating-base robot.*--fixed-base"):
        load_robot("talos")
    talos = load_robot("talos", fixed_base=True)
    assert any(w.startswith("--fixed-base: talos is a floating-base robot") and "hanging from its base" in w
               for w in talos.warnings)
    assert not any("floating-base" in w for w in load_robot("ur5").warnings + load_robot("kinova").warnings)

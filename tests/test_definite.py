"""The mass matrix's derived lower eigenvalue bound (forms/definite.py) against Pinocchio's crba."""

from __future__ import annotations

import itertools
import json
import re

import jsonschema
import numpy as np
import pinocchio as pin
import pytest
from conftest import robot, table
from random_robots import is_tree, random_urdf, random_urdf_file
from scipy.optimize import minimize

from cstab.files.summary import summary
from cstab.forms.definite import floor, pivots
from cstab.forms.definite import search as definite
from cstab.forms.plan import compile as plan_compile
from cstab.model.dynamics import Dynamics
from cstab.model.robots import load_robot
from cstab.reduce.target import Target
from cstab.resources import data_dir
from cstab.units import downward

ARMS = ["ur5", "panda", "kinova", "z1", "xarm7"]


def crba_smallest(r, q: np.ndarray) -> np.ndarray:
    """(N,) the smallest eigenvalue of Pinocchio's crba at joint values q (N, n) [kg·m² or kg]."""
    return np.linalg.eigvalsh(crba_matrices(r, q))[:, 0]


def seeded_and_corners(r, count: int, seed: int) -> np.ndarray:
    """`count` seeded joint values in the ranges and every corner of the box (up to 64 of them)."""
    lower = np.array([j.lower for j in r.joints])
    upper = np.array([j.upper for j in r.joints])
    q = np.random.default_rng(seed).uniform(lower, upper, (count, r.dof))
    corners = np.array(list(itertools.product(*zip(lower, upper))))[:64]
    return np.vstack([q, corners])


def locally_minimised(r, q: np.ndarray) -> float:
    """The smallest eigenvalue of crba a local minimiser (Nelder-Mead, in the ranges) reaches from the
    lowest of the states q (N, n) [kg·m² or kg]."""
    lower = np.array([j.lower for j in r.joints])
    upper = np.array([j.upper for j in r.joints])
    start = q[np.argmin(crba_smallest(r, q))]
    found = minimize(lambda x: crba_smallest(r, np.clip(x, lower, upper)[None, :])[0], start, method="Nelder-Mead",
                     options={"maxfev": 400, "xatol": 1e-6, "fatol": 1e-12})
    return min(float(found.fun), float(crba_smallest(r, start[None, :])[0]))


def random_robot(directory):
    """tests/random_robots.py's chain of seed 11 with all but its first three joints locked (a search of seconds)."""
    path = random_urdf_file(11, directory)
    names = load_robot(path).joint_names
    return load_robot(path, lock=tuple(f"{n}=0.3" for n in names[3:]))


@pytest.mark.parametrize("name", ["rod3", "double_pendulum", "random"])
def test_the_derived_eigenvalue_bound_is_positive_and_below_every_sampled_eigenvalue_of_crba(name, tmp_path):
    r = random_robot(tmp_path) if name == "random" else robot(name)
    found = definite.exact_floor(r, Dynamics(r, threads=1))
    q = seeded_and_corners(r, 2000, 5)
    assert found is not None and 0 < found.bound <= crba_smallest(r, q).min()
    assert found.bound <= found.sampled and found.bound <= locally_minimised(r, q)


def test_the_eigenvalue_bound_of_a_budget_cut_search_is_still_below_crba_on_ur5():
    r = robot("ur5")
    found = definite.exact_floor(r, Dynamics(r, threads=1), max_cells=1000, max_seconds=1.0)
    assert found is not None and found.bound <= crba_smallest(r, seeded_and_corners(r, 300, 6)).min()


def test_a_plan_whose_eigenvalue_bound_is_not_positive_even_unpruned_is_the_pruned_one_and_says_its_figure(monkeypatch):
    # an exact M barely positive definite, tightly, and every coefficient stored in int16: even unpruned, M's
    # rounding alone is over the bound, so no pruning of M fits within it either
    monkeypatch.setattr(plan_compile, "robot_floor", lambda r, dyn: (1e-12, True))
    plan = plan_compile.compile_plan(robot("rod3"), Target.parse("1%"), samples=100, storage=("int16",))
    assert plan.mass_matrix_eigenvalue_bound() <= 0
    assert len(plan.notes) == 1 and re.search(r"bound is -?\d.*not proven positive definite", plan.notes[0])


def test_inspect_json_has_the_mass_matrix_eigenvalue_bound_and_is_schema_valid():
    plan = plan_compile.compile_plan(robot("rod3"), Target.parse("1%"), samples=100)
    s = json.loads(json.dumps(summary(plan)))
    jsonschema.validate(s, json.loads((data_dir("schemas") / "inspect.schema.json").read_text()))
    bound = s["mass_matrix_eigenvalue_bound"]["exact"]
    assert 0 < bound <= crba_smallest(robot("rod3"), seeded_and_corners(robot("rod3"), 500, 7)).min()


@pytest.mark.parametrize("name", ARMS + ["random0", "random1", "random3", "random4"])
def test_the_chain_bound_is_positive_and_below_every_seeded_corner_and_locally_minimised_eigenvalue_of_crba(
        name, tmp_path):
    r = load_robot(random_urdf_file(int(name[6:]), tmp_path)) if name.startswith("random") else robot(name)
    bound = definite.chain_floor(r)
    q = seeded_and_corners(r, 400, 8)
    assert bound is not None and 0 < bound <= crba_smallest(r, q).min()
    assert bound <= locally_minimised(r, q)


def test_a_tree_has_no_chain_bound(tmp_path):
    seed = 2
    assert is_tree(seed)
    assert definite.chain_floor(load_robot(random_urdf_file(seed, tmp_path))) is None


def test_an_arm_whose_mass_matrix_depends_on_five_joints_gets_no_search_and_without_the_recursion_the_chain_bound(
        monkeypatch):
    r = robot("ur5")
    monkeypatch.setattr(floor, "_FOUND", {})
    monkeypatch.setattr(floor, "exact_floor", lambda *a, **k: pytest.fail("searched"))
    monkeypatch.setattr(floor, "articulated_floor", lambda robot: None)  # tests/test_articulated.py has it
    bound, tight = floor.robot_floor(r, Dynamics(r, threads=1))
    assert bound == definite.chain_floor(r) and bound > 0 and not tight


def test_a_robot_differing_only_in_its_joint_axes_gets_its_own_bound_not_the_one_found_before(monkeypatch, tmp_path):
    """robot_floor's once-per-robot search, keyed by what M is made of: the same bodies and placements with two
    joints turning about other axes (random seed 9014, a 5-joint tree the search proves tightly) is another
    robot; its bound found first, the original's must still be below every seeded eigenvalue of its crba."""
    monkeypatch.setattr(floor, "_FOUND", {})
    text = random_urdf(9014)
    turned = text.replace('<axis xyz="0.0 1.0 0.0"/>', '<axis xyz="1.0 0.0 0.0"/>').replace(
        '<axis xyz="0.0 0.0 1.0"/>', '<axis xyz="0.0 1.0 0.0"/>')
    assert turned != text
    (tmp_path / "turned.urdf").write_text(turned)
    (tmp_path / "original.urdf").write_text(text)
    other, r = load_robot(str(tmp_path / "turned.urdf")), load_robot(str(tmp_path / "original.urdf"))
    first, _ = floor.robot_floor(other, Dynamics(other, threads=1))
    bound, tight = floor.robot_floor(r, Dynamics(r, threads=1))
    assert bound is not None and first is not None and tight and bound != first
    assert 0 < bound <= crba_smallest(r, seeded_and_corners(r, 2000, 5)).min()


def test_a_form_bound_is_the_exact_bound_less_its_largest_mass_matrix_row_rounded_down():
    rows = np.array([0.25, 0.5, 0.125])
    value = definite.form_floor(1.0, rows)
    assert value < 0.5 and value > 0.5 - 1e-14
    assert definite.form_floor(None, rows) is None and definite.form_floor(1.0, None) is None


@pytest.mark.parametrize("name", ["rod3", "random"])
@pytest.mark.parametrize("certificate", ["first_order", "second_order_cells"])
def test_each_cell_certificate_is_below_crba_at_states_inside_its_cell(name, certificate, tmp_path):
    r = random_robot(tmp_path) if name == "random" else robot(name)
    model, chosen = definite.search_model(r, Dynamics(r, threads=1))
    rng = np.random.default_rng(9)
    q = seeded_and_corners(r, 300, 10)
    inside = np.array([[sum(row[j] for j in b.joints) for b in chosen] for row in q])  # each state's axis values
    for width in (0.02, 0.1, 0.3):
        halves = np.full_like(inside, width)
        centres = inside + rng.uniform(-1, 1, inside.shape) * halves  # a cell holding the state, off its centre
        bound, _, _ = getattr(model, certificate)(centres, halves)
        assert np.all(bound <= crba_smallest(r, q)), (width, float(np.max(bound - crba_smallest(r, q))))
    assert np.any(bound > 0)


@pytest.mark.parametrize("name", ["rod3", "double_pendulum"])
def test_a_grid_bound_in_nearest_and_linear_is_its_least_node_and_below_every_sampled_eigenvalue(name):
    t = table(name)
    q = seeded_and_corners(robot(name), 400, 12)
    assert t.node_floor is not None and t.node_floor > 0
    for mode in ("nearest", "linear"):
        bound = t.mass_matrix_eigenvalue_bound(mode)
        assert bound >= t.node_floor > 0
        assert bound <= np.linalg.eigvalsh(t.mass_matrix(q, mode, native=False)).min()
        assert bound <= locally_minimised_form(t, mode, q)
    assert t.mass_matrix_eigenvalue_bound("cubic") < t.node_floor  # no convex mix: the exact M's, by Weyl


def locally_minimised_form(form, mode: str, q: np.ndarray) -> float:
    """The smallest eigenvalue of the form's own M that a local minimiser reaches from the lowest of q."""
    smallest = lambda x: float(np.linalg.eigvalsh(form.mass_matrix(x[None, :], mode, native=False)).min())
    start = q[np.argmin([smallest(x) for x in q])]
    found = minimize(smallest, start, method="Nelder-Mead", options={"maxfev": 300})
    return min(float(found.fun), smallest(start))


def inside(r, q: np.ndarray, bases) -> np.ndarray:
    """(N, d) each state's value on each axis of `bases`."""
    return np.array([[sum(row[j] for j in b.joints) for b in bases] for row in q])


def crba_matrices(r, q: np.ndarray) -> np.ndarray:
    """(N, n, n) Pinocchio's crba at joint values q (N, n), symmetric."""
    model, data = r.model, r.model.createData()
    out = []
    for row in q:
        x = pin.neutral(model)
        for jid in range(1, model.njoints):
            joint, value = model.joints[jid], row[jid - 1]
            x[joint.idx_q : joint.idx_q + joint.nq] = [np.cos(value), np.sin(value)] if joint.nq == 2 else [value]
        m = pin.crba(model, data, x)
        out.append(np.triu(m) + np.triu(m, 1).T)
    return np.array(out)


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_a_pivot_cell_whose_certificate_is_positive_holds_at_crba_states_inside_it(name):
    r = robot(name)
    model, _ = definite.search_model(r, Dynamics(r, threads=1), chains=False)
    rng = np.random.default_rng(13)
    q = seeded_and_corners(r, 100, 14)
    matrices = crba_matrices(r, q)
    blocks = [np.linalg.eigvalsh(matrices[:, k:, k:])[:, 0] for k in range(r.dof)] + [np.full(len(q), np.inf)]
    held = 0
    for k in range(r.dof):
        sub, _, _ = pivots._level(r, model, k)
        smallest = blocks[k]
        mu = 0.8 * smallest.min()
        for width in (0.05, 0.3):
            halves = np.full((len(q), len(sub.bases)), width)
            centres = inside(r, q, sub.bases) + rng.uniform(-1, 1, halves.shape) * halves  # a cell holding the state
            # the level before's gap: what the block beyond k is at least, less mu (proven there; here Pinocchio's)
            gap = (blocks[k + 1].min() - mu) * 0.9
            bound, _ = pivots._cells(sub, centres, halves, mu, gap)
            assert np.all(smallest[bound > 0] > mu), (k, width)
            held += int(np.sum(bound > 0))
    assert held > 0


def random_chain(directory, seed: int = 9, free: int = 5):
    """tests/random_robots.py's chain of `seed` with the joints beyond the first `free` locked."""
    path = random_urdf_file(seed, directory)
    names = load_robot(path).joint_names
    return load_robot(path, lock=tuple(f"{n}=0.3" for n in names[free:]))


@pytest.mark.parametrize("name", ["double_pendulum", "rod3", "random"])
def test_the_pivot_bound_is_below_crba_at_10_4_states_and_the_corners_and_within_a_factor_1_3_of_their_least(
        name, tmp_path):
    r = random_chain(tmp_path) if name == "random" else robot(name)
    found = pivots.pivot_search(r, Dynamics(r, threads=1), max_seconds=60)
    q = seeded_and_corners(r, 10_000, 15)
    least = crba_smallest(r, q).min()
    assert found.bound is not None and found.share == pivots.SHARES[0] == 0.8
    assert 0 < found.bound <= least <= 1.3 * found.bound
    assert found.bound <= locally_minimised(r, q)
    assert len(found.cells) == r.dof  # every level proven, tip first


def test_a_build_takes_the_pivot_bound_where_the_search_is_left_out_and_it_is_tight(monkeypatch, tmp_path):
    r = random_chain(tmp_path, free=4)
    dyn = Dynamics(r, threads=1)
    monkeypatch.setattr(floor, "_FOUND", {})
    monkeypatch.setattr(floor, "SEARCHED_JOINTS", 1)
    monkeypatch.setattr(floor, "PIVOT_SECONDS", 60.0)
    monkeypatch.setattr(floor, "exact_floor", lambda *a, **k: pytest.fail("searched"))
    bound, tight = floor.robot_floor(r, dyn)
    assert bound == pivots.pivot_search(r, dyn, 60).bound > 1e3 * definite.chain_floor(r) and tight


def test_a_pivot_search_out_of_time_proves_nothing_and_leaves_the_chain_bound(monkeypatch):
    r = robot("ur5")
    found = pivots.pivot_search(r, Dynamics(r, threads=1), max_seconds=0.2)
    assert found.bound is None and found.share is None and found.seen > 0
    monkeypatch.setattr(floor, "_FOUND", {})
    monkeypatch.setattr(floor, "PIVOT_SECONDS", 0.2)
    monkeypatch.setattr(floor, "articulated_floor", lambda robot: None)  # the recursion's: tests/test_articulated.py
    assert floor.robot_floor(r, Dynamics(r, threads=1)) == (definite.chain_floor(r), False)


def test_the_printed_eigenvalue_bounds_are_inspect_json_mass_matrix_eigenvalue_bound_rounded_down():
    from cstab.files.summary import summary_text

    plan = plan_compile.compile_plan(robot("rod3"), Target.parse("1%"), samples=100)
    s = summary(plan)
    line = next(x for x in summary_text(plan).splitlines() if "Weyl" in x and "(" in x.split(":")[-1])
    printed = re.findall(r"(-?[\d.]+(?:e[-+]?\d+)?) \((\w+)", line.split("larger):")[1])
    assert printed and {m: v for v, m in printed} == {m: downward(b) for m, b in s["mass_matrix_eigenvalue_bound"].items()}
    assert s["mass_matrix_floor"] == plan.eigenvalue_floor > 0


def test_a_mode_not_proven_positive_definite_says_its_row_bound_and_the_exact_bound():
    from cstab.files.summary import _unproven

    s = {"certified_error_parts": {"mass_matrix": {"float": [1e-5, 7.1e-5]}}, "mass_matrix_floor": 5.29e-8}
    assert _unproven(s, "float") == ": its mass-matrix row bound 7.1e-05 is not below the exact M's 5.29e-08"

"""Value pruning (forms/computed/pruning/values.py): the error budget buys operations, each bound derived and holding."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from conftest import adversarial_states, robot, run_cli
from random_robots import cycled_urdf_file, random_urdf_file
from test_compute import chain, computed

from cstab.files import hdf5
from cstab.forms.computed.compile import compile_computation, program_with_vectors
from cstab.forms.computed.frames import frames
from cstab.forms.computed.program import ADD, MUL, NEG, SUB
from cstab.forms.computed.pruning.values import input_intervals, intervals, substitute, trig_interval
from cstab.forms.computed.regroup import regroup
from cstab.forms.computed.symbolic import inputs
from cstab.model.dynamics import Dynamics
from cstab.model.robots import load_robot
from cstab.reduce.target import Target

# One worker runs this module (pytest-xdist --dist loadgroup): its programs are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("value_pruning")


@functools.cache
def subject(name: str):
    """A named arm, or "chain": a seeded chain no other module names (revolute, continuous and
    prismatic joints on unaligned axes, full inertia tensors); "cycled": axes cycling z, y, x on
    unturned placements, where a body's transmitted force is its child's (random_robots.py);
    "tree": a seeded random tree."""
    if name == "cycled":
        return load_robot(cycled_urdf_file(2))
    if name == "tree":
        return load_robot(random_urdf_file(1005))
    return chain(11) if name == "chain" else robot(name)


@functools.cache
def form(name: str, target: str):
    if name in ("tree", "cycled"):
        return compile_computation(subject(name), Target.parse(target))
    return computed("chain11" if name == "chain" else name, target)  # shared with the other modules


def unchanged(name: str, target: str):
    """The same form's torque program before any value was replaced, and its Vectors."""
    f, r = form(name, target), subject(name)
    chosen = frames(r, f.frames)
    held = {d.joint: float(f.reference[d.joint]) for d in f.dropped}
    return program_with_vectors(r, chosen, regroup(chosen.links, f.inertial, r.gravity), held)


def forced(program, x: np.ndarray, replace: dict[int, float]) -> np.ndarray:
    """The program's outputs with the values in `replace` forced to those constants, unfolded."""
    values = [x[:, k] for k in range(program.n_inputs)]
    constants = program.constants
    for t, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        fa = values[a] if a >= 0 else constants[-1 - a]
        fb = (values[b] if b >= 0 else constants[-1 - b]) if op != NEG else None
        z = program.n_inputs + t
        result = fa + fb if op == ADD else fa - fb if op == SUB else fa * fb if op == MUL else -fa
        values.append(np.full(len(x), replace[z]) if z in replace else result)
    return np.stack([values[k] if k >= 0 else np.zeros(len(x)) for k in program.outputs.tolist()], axis=1)


def states(name: str, count: int = 300, seed: int = 11):
    r = subject(name)
    q, qd, qdd = adversarial_states(r, count, seed)
    return r, q, qd, qdd, inputs(r, form(name, "5%").offsets, q, qd, qdd)


def test_trig_interval_contains_every_angle_and_is_tight():
    for lower, upper in ((-0.3, 0.4), (1.0, 2.0), (-3.0, 3.0), (2.0, 8.0), (-0.1, -0.05)):
        (cl, ch), (sl, sh) = trig_interval(lower, upper)
        angles = np.linspace(lower, upper, 20001)
        assert cl <= np.cos(angles).min() <= np.cos(angles).min() + 1e-6 and np.cos(angles).max() <= ch
        assert sl <= np.sin(angles).min() and np.sin(angles).max() <= sh
        assert ch - cl <= np.ptp(np.cos(angles)) + 1e-6 and sh - sl <= np.ptp(np.sin(angles)) + 1e-6


def test_substitute_equals_the_program_with_those_values_forced():
    program, _ = unchanged("ur5", "5%")
    r, *_, x = states("ur5", 50)
    low, high = intervals(program, *input_intervals(r, form("ur5", "5%").offsets))
    rng = np.random.default_rng(3)
    picks = rng.choice(np.arange(program.n_inputs, program.n_inputs + program.size), 12, replace=False)
    replace = {int(z): (0.0 if k % 2 else 0.5 * (low[z] + high[z])) for k, z in enumerate(picks)}
    shorter = substitute(program, replace)
    assert shorter.size < program.size
    assert np.allclose(shorter.evaluate(x), forced(program, x, replace), rtol=1e-12, atol=1e-9)
    assert np.array_equal(substitute(program, {}).evaluate(x), program.evaluate(x))  # nothing replaced: same numbers


@pytest.mark.parametrize("name", ["panda", "chain"])
def test_intervals_contain_every_value_at_random_and_corner_states(name):
    program, vectors = unchanged(name, "5%")
    r, *_, x = states(name)
    lo, hi = input_intervals(r, form(name, "5%").offsets)
    low, high = intervals(program, lo, hi, vectors.norm)
    values = forced(program, x, {})  # outputs only; check every value below
    everything = [x[:, k] for k in range(program.n_inputs)]
    for op, a, b in zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist()):
        fa = everything[a] if a >= 0 else program.constants[-1 - a]
        fb = (everything[b] if b >= 0 else program.constants[-1 - b]) if op != NEG else None
        everything.append(fa + fb if op == ADD else fa - fb if op == SUB else fa * fb if op == MUL else -fa)
    stacked = np.stack(everything, axis=1)
    slack = 1e-9 * (1 + np.maximum(np.abs(low), np.abs(high)))
    assert np.all(stacked >= low - slack) and np.all(stacked <= high + slack)
    assert np.all(np.isfinite(values))


@pytest.mark.parametrize("name", ["panda", "kinova", "chain", "cycled", "tree"])
def test_gradient_bounds_of_transmitted_forces_hold(name):
    """d tau / d value for each transmitted force's component: tau is linear in it, so forcing it
    up by 1 moves tau_i by exactly |d tau_i / d value| at that state."""
    program, vectors = unchanged(name, "5%")
    *_, x = states(name, 40)
    base = program.evaluate(x)
    checked = 0
    for z in np.flatnonzero(np.isfinite(vectors.gradient).any(axis=1)):
        if z < program.n_inputs:
            continue
        shifted = _shifted(program, x, int(z), 1.0)
        assert np.all(np.abs(shifted - base).max(axis=0) <= vectors.gradient[z] * (1 + 1e-9) + 1e-9), z
        checked += 1
    assert checked >= 6 * subject(name).dof // 2


def _shifted(program, x, z: int, delta: float) -> np.ndarray:
    values = [x[:, k] for k in range(program.n_inputs)]
    for t, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        fa = values[a] if a >= 0 else program.constants[-1 - a]
        fb = (values[b] if b >= 0 else program.constants[-1 - b]) if op != NEG else None
        result = fa + fb if op == ADD else fa - fb if op == SUB else fa * fb if op == MUL else -fa
        values.append(result + delta if program.n_inputs + t == z else result)
    return np.stack([values[k] for k in program.outputs.tolist()], axis=1)


@pytest.mark.parametrize("name", ["kinova", "ur5", "chain", "cycled"])
def test_value_bound_holds_at_random_and_corner_states(name):
    f = form(name, "5%")
    assert f.values_replaced > 0 and np.all(f.value_cost >= 0)
    program, _ = unchanged(name, "5%")
    *_, x = states(name)
    moved = np.abs(f.program.evaluate(x) - program.evaluate(x)).max(axis=0)
    assert np.all(moved <= f.value_cost + 1e-9)
    assert np.any(moved > 0)  # something was replaced, and it shows


@pytest.mark.parametrize("name", ["kinova", "ur5", "chain", "cycled", "tree"])
def test_certified_error_holds_against_rnea_and_fits_the_target(name):
    f, (r, q, qd, qdd, _) = form(name, "5%"), states(name)
    assert np.all(f.certified_error("float") <= f.tolerance * (1 + 1e-12))
    truth = Dynamics(r).torque(q, qd, qdd)  # pinocchio's rnea
    for mode in ("double", "float"):
        assert np.all(np.abs(f.torque(q, qd, qdd, mode) - truth).max(axis=0) <= f.certified_error(mode))


def test_mass_matrix_of_the_torque_program_is_untouched_and_positive_definite():
    f = form("kinova", "5%")
    program, _ = unchanged("kinova", "5%")
    r, q, *_ = states("kinova", 60)
    n = r.dof
    zero = np.zeros_like(q)
    for real in (np.float64,):
        columns, reference = [], []
        for j in range(n):
            qdd = np.zeros_like(q)
            qdd[:, j] = 1.0
            x1, x0 = inputs(r, f.offsets, q, zero, qdd), inputs(r, f.offsets, q, zero, zero)
            columns.append(f.program.evaluate(x1, real) - f.program.evaluate(x0, real))
            reference.append(program.evaluate(x1, real) - program.evaluate(x0, real))
        mass, exact = np.stack(columns, axis=2), np.stack(reference, axis=2)
        assert np.allclose(mass, exact, atol=1e-9)
        assert np.linalg.eigvalsh(0.5 * (mass + mass.transpose(0, 2, 1))).min() > 0


def test_operations_fall_as_the_target_grows():
    sizes = [form("kinova", t).program.size for t in ("0", "1%", "5%")]
    assert sizes[2] <= sizes[1] < sizes[0]
    assert form("kinova", "0").values_replaced == 0 and np.all(form("kinova", "0").value_cost == 0)
    assert form("kinova", "5%").values_replaced > form("kinova", "1%").values_replaced > 0


def test_hdf5_keeps_the_value_bound(tmp_path):
    f = form("kinova", "5%")
    path = tmp_path / "k.h5"
    hdf5.write(f, path)
    back = hdf5.read(path)
    assert back.values_replaced == f.values_replaced
    assert np.array_equal(back.value_cost, f.value_cost)
    assert np.array_equal(back.certified_error("float"), f.certified_error("float"))


def test_a_refuted_value_bound_falls_back_to_a_sound_program_and_says_so(monkeypatch, tmp_path):
    """Should the build's check against rnea refute a value bound, the form is built again with no
    value replaced (sound: every other bound holds) and `notes` says so; the CLI prints it."""
    import cstab.forms.computed.compile as compile_module
    from cstab.forms.computed.pruning.values import substitute

    def wrong(program, lo, hi, budget, dof, vectors=None, keep=None):  # claims a free replacement that is not
        first = int(program.outputs[0])
        return substitute(program, {first: 0.0}), np.zeros(len(program.outputs)), 1

    monkeypatch.setattr(compile_module, "prune_values", wrong)
    f = compile_computation(subject("ur5"), Target.parse("1%"))
    assert f.values_replaced == 0 and not np.any(f.value_cost)
    assert len(f.notes) == 1 and "refuted" in f.notes[0] and "no value of the program replaced" in f.notes[0]
    q, qd, qdd = adversarial_states(subject("ur5"), 100, 3)
    truth = Dynamics(subject("ur5")).torque(q, qd, qdd)
    assert np.all(np.abs(f.torque(q, qd, qdd, "double") - truth).max(axis=0) <= f.certified_error("double") + 1e-9)
    result = run_cli("build", "ur5", "--max-error", "1%", "--method", "compute", "-o", tmp_path / "ur5.h5")
    assert result.exit_code == 0 and "warning: the build's check against rnea refuted" in result.stderr


def test_program_shapes_name_the_same_operations_alike_and_feeding_is_an_outputs_cone():
    from cstab.forms.computed.program import Program, feeding, shapes

    def program(ops, first, second, outputs):
        return Program(2, np.array(ops, dtype=np.uint8), np.array(first, dtype=np.int32),
                       np.array(second, dtype=np.int32), np.array([3.0]), np.array(outputs, dtype=np.int32))

    table: dict = {}
    base = shapes(program([ADD, MUL, SUB], [0, 2, 0], [1, -1, 1], [3, 4]), table)
    swapped = shapes(program([ADD, MUL, SUB], [1, -1, 0], [0, 2, 1], [3, 4]), table)  # + and * commute
    turned = shapes(program([ADD, MUL, SUB], [0, 2, 1], [1, -1, 0], [3, 4]), table)  # a - b is not b - a
    assert base == swapped and base[0] == turned[0] and base[1] != turned[1]
    cone = feeding(program([ADD, MUL, SUB], [0, 2, 0], [1, -1, 1], [3, 4]), np.array([True, False]))
    assert cone.tolist() == [True, True, True, True, False]


def test_outputs_kept_from_value_pruning_are_the_unchanged_programs_operations_and_keep_its_bound():
    from cstab.forms.computed.compile import program_for, prune_program, rounding_errors
    from cstab.forms.computed.program import shapes
    from cstab.forms.computed.sincos import header_sincos
    from cstab.reduce.step import reduce_robot

    r = load_robot(random_urdf_file(2))  # 8 joints, a tree (random_robots.is_tree)
    chosen = frames(r, "pinocchio")
    regrouped = regroup(chosen.links, chosen.parameters, r.gravity)
    exact = rounding_errors(r, chosen, regrouped, {})
    target = reduce_robot(r, Target.parse("5%"), drop_share=None).target.copy()
    kept = ~np.isin(np.arange(r.dof), [link.parent for link in chosen.links])  # the leaves: no force of
    target[kept] = 0.0  # another body reaches them; no budget, so they are kept out of value pruning
    reserve = np.maximum(0.1 * target, exact["float"])
    program, _, replaced, rounding = prune_program(r, chosen, regrouped, {}, target, reserve, np.zeros(r.dof))
    whole = program_for(r, chosen, regrouped, {})
    table: dict = {}
    same = np.array(shapes(whole, table)) == np.array(shapes(program, table))
    assert replaced > 0 and same[kept].all() and not same.all()
    q, qd, qdd = adversarial_states(r, 200, 5)
    for real, dtype in (("float", np.float32), ("double", np.float64)):
        assert np.all(rounding[real][kept] <= exact[real][kept])
        x = inputs(r, chosen.offsets, q, qd, qdd, dtype=dtype, sincos=header_sincos)
        assert np.array_equal(program.evaluate(x, dtype)[:, kept], whole.evaluate(x, dtype)[:, kept])
    reference = whole.evaluate(inputs(r, chosen.offsets, q, qd, qdd).astype(np.longdouble), np.longdouble)
    x = inputs(r, chosen.offsets, q, qd, qdd, dtype=np.float32, sincos=header_sincos)
    assert np.all(np.abs(program.evaluate(x, np.float32)[:, kept] - reference[:, kept]) <= rounding["float"][kept])

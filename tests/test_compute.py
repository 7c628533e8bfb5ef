"""The computed form (`cstab build --method compute`): exact against rnea, bounds that hold (keyed
by its modes), C, HDF5, CLI (inspect says periodic)."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from cbuild import PARTS, compile_harness, run_harness, run_parts_harness
from conftest import adversarial_states, eval_values, exact, robot, run, run_cli
from random_robots import scratch
from test_plan import PRISMATIC

from cstab import load
from cstab.cgen import generate, operation_count
from cstab.files import hdf5
from cstab.forms.choose import choose
from cstab.forms.computed.compile import compile_computation, program_for
from cstab.forms.computed.frames import CONVENTIONS, frames
from cstab.forms.computed.pruning.parameters import parameter_weights
from cstab.forms.computed.regroup import regroup
from cstab.forms.computed.symbolic import inputs
from cstab.model.dynamics import Dynamics
from cstab.model.robots import load_robot
from cstab.model.sampling import sample_states
from cstab.reduce.target import Target
from cstab.resources import data_dir

# One worker runs this module (pytest-xdist --dist loadgroup): its computed forms are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("compute")

GOLDEN = Path(__file__).parent / "golden"
ROBOTS = ["rod3", "ur5", "panda", "kinova", "so100"]


def chain_urdf(seed: int) -> str:
    """A seeded 5-joint chain no other test names: revolute, continuous and prismatic joints on
    unaligned axes, random placements and full inertia tensors."""
    rng = np.random.default_rng(seed)
    kinds = ["revolute", "continuous", "prismatic", "revolute", "revolute"]
    parts = ['<?xml version="1.0"?><robot name="chain"><link name="l0"/>']
    for i, kind in enumerate(kinds, start=1):
        axis = (rng.normal(size=3) if i % 2 else np.eye(3)[rng.integers(3)]).tolist()
        xyz, rpy = rng.uniform(-0.3, 0.3, 3).tolist(), rng.uniform(-np.pi, np.pi, 3).tolist()
        mass, com = float(rng.uniform(0.2, 3.0)), rng.uniform(-0.2, 0.2, 3).tolist()
        box = rng.uniform(0.05, 0.5, 3)  # a solid box, turned at random: a physical inertia
        moments = mass / 12 * np.array([box[1]**2 + box[2]**2, box[0]**2 + box[2]**2, box[0]**2 + box[1]**2])
        turn, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        inertia = (turn @ np.diag(moments) @ turn.T).tolist()
        limit = {"revolute": '<limit lower="-2" upper="2.5" effort="60" velocity="2"/>',
                 "continuous": '<limit effort="40" velocity="3"/>',
                 "prismatic": '<limit lower="-0.2" upper="0.3" effort="200" velocity="0.5"/>'}[kind]
        parts.append(
            f'<joint name="j{i}" type="{kind}"><parent link="l{i - 1}"/><child link="l{i}"/>'
            f'<origin xyz="{xyz[0]!r} {xyz[1]!r} {xyz[2]!r}" rpy="{rpy[0]!r} {rpy[1]!r} {rpy[2]!r}"/>'
            f'<axis xyz="{axis[0]!r} {axis[1]!r} {axis[2]!r}"/>{limit}</joint><link name="l{i}"><inertial>'
            f'<origin xyz="{com[0]!r} {com[1]!r} {com[2]!r}"/><mass value="{mass!r}"/><inertia ixx="{inertia[0][0]!r}" '
            f'ixy="{inertia[0][1]!r}" ixz="{inertia[0][2]!r}" iyy="{inertia[1][1]!r}" iyz="{inertia[1][2]!r}" '
            f'izz="{inertia[2][2]!r}"/></inertial></link>')
    return "".join(parts) + "</robot>"


@functools.cache
def chain(seed: int):
    path = scratch() / f"chain-{seed}.urdf"
    path.write_text(chain_urdf(seed))
    return load_robot(str(path))


@functools.cache
def telescope():
    path = scratch() / "telescope.urdf"
    path.write_text(PRISMATIC)
    return load_robot(str(path))


def subject(name: str):
    return {"chain": lambda: chain(7), "chain11": lambda: chain(11), "telescope": telescope}.get(
        name, lambda: robot(name))()


@functools.cache
def computed(name: str, max_error: str = "0"):
    """The computed form of a subject at a target, compiled once a test process (every module
    asking for the same one shares it: do not change it, change a copy)."""
    return compile_computation(subject(name), Target.parse(max_error))


@pytest.mark.parametrize("name", ROBOTS + ["chain", "telescope"])
def test_exact_program_matches_rnea(name):
    """With no target the computed form is RNEA itself: within 1e-12 of each joint's peak torque."""
    form, r = computed(name), subject(name)
    q, qd, qdd = adversarial_states(r, 300, seed=11)
    truth = Dynamics(r).torque(q, qd, qdd)
    assert np.all(np.abs(form.torque(q, qd, qdd) - truth).max(axis=0) <= 1e-12 * np.abs(truth).max(axis=0) + 1e-12)


@pytest.mark.parametrize("name", ["ur5", "panda", "chain", "telescope"])
@pytest.mark.parametrize("convention", CONVENTIONS)
def test_regrouped_parameters_and_both_frames_give_the_same_torques(name, convention):
    """Regrouping moves inertia into parents exactly, and DH frames change no torque."""
    r = subject(name)
    chosen = frames(r, convention)
    regrouped = regroup(chosen.links, chosen.parameters, r.gravity)
    assert np.count_nonzero(regrouped) < np.count_nonzero(chosen.parameters)
    q, qd, qdd = sample_states(r, 200, seed=5)
    truth = Dynamics(r).torque(q, qd, qdd)
    for params in (chosen.parameters, regrouped):
        program = program_for(r, chosen, params, {})
        got = program.evaluate(inputs(r, chosen.offsets, q, qd, qdd))
        assert np.abs(got - truth).max() <= 1e-11 * np.abs(truth).max()


@pytest.mark.parametrize("name", ["ur5", "kinova", "so100", "chain"])
def test_pruned_form_stays_within_its_certified_bound(name):
    """At 1% of effort limits: adversarial states never beat the derived bound, which stays within target."""
    form, r = computed(name, "1%"), subject(name)
    q, qd, qdd = adversarial_states(r, 1500, seed=2024)
    err = np.abs(form.torque(q, qd, qdd) - Dynamics(r).torque(q, qd, qdd)).max(axis=0)
    bound = form.certified_error("double")
    assert np.all(err <= bound + 1e-12) and np.all(bound <= form.tolerance)
    assert form.pruned.any()  # these arms do have negligible parameters


def test_parameter_sensitivity_bounds_hold_at_the_worst_states():
    """|d tau_i / d pi| never exceeds its bound, for every parameter of every body of the chain."""
    r = chain(7)
    chosen = frames(r, "pinocchio")
    weights = parameter_weights(r, chosen.links)
    q, qd, qdd = adversarial_states(r, 400, seed=3)
    x = inputs(r, chosen.offsets, q, qd, qdd)
    base = program_for(r, chosen, chosen.parameters, {}).evaluate(x)
    for body in range(r.dof):
        for k in range(10):
            bumped = chosen.parameters.copy()
            bumped[body, k] += 1.0
            change = np.abs(program_for(r, chosen, bumped, {}).evaluate(x) - base).max(axis=0)
            assert np.all(change <= weights[body, k] * (1 + 1e-9) + 1e-9), (body, k)


def test_pruning_keeps_the_mass_matrix_positive_definite():
    """Each body's spatial inertia stays positive definite, so M(q) does: checked at seeded q."""
    form, r = computed("so100", "1%"), subject("so100")
    q, _, _ = sample_states(r, 50, seed=9)
    zero = np.zeros_like(q)
    gravity = form.torque(q, zero, zero)
    for state in range(len(q)):
        columns = [form.torque(q[state:state + 1], zero[:1], np.eye(r.dof)[j:j + 1])[0] - gravity[state]
                   for j in range(r.dof)]
        assert np.linalg.eigvalsh(np.array(columns)).min() > 0


@pytest.mark.parametrize("name", ["ur5", "chain"])
def test_float_rounding_bound_holds_for_float_evaluation(name):
    """Evaluated in float32 throughout (as a float header does), the error stays within the float bound."""
    form, r = computed(name, "1%"), subject(name)
    q, qd, qdd = adversarial_states(r, 500, seed=77)
    q32, qd32, qdd32 = (x.astype(np.float32).astype(np.float64) for x in (q, qd, qdd))
    x = inputs(form, form.offsets, q32, qd32, qdd32).astype(np.float32)
    got = form.program.evaluate(x, dtype=np.float32).astype(np.float64)
    err = np.abs(got - form.torque(q32, qd32, qdd32)).max(axis=0)
    assert np.all(err <= form.rounding["float"])


@pytest.mark.parametrize("real", ["double", "float"])
@pytest.mark.parametrize("lang", ["c", "c++"])
def test_header_compiles_strictly_and_agrees_with_rnea(tmp_path, real, lang):
    """C99 -Wall -Wextra -Werror -pedantic (and C++17), run: rnea to 1e-9 in double, the float bound in float."""
    form, r = computed("chain", "1%"), subject("chain")
    exe = compile_harness(tmp_path, generate(form, name="chain", real=real), "cstab_chain", r.dof, lang)
    q, qd, qdd = adversarial_states(r, 200, seed=31)
    if real == "float":
        q, qd, qdd = (x.astype(np.float32).astype(np.float64) for x in (q, qd, qdd))
    tau, in_range = run_harness(exe, q, qd, qdd)
    truth = Dynamics(r).torque(q, qd, qdd)
    bound = form.certified_error(real) + (1e-9 * np.abs(truth).max(axis=0) if real == "double" else 0.0)
    assert np.all(np.abs(tau - truth).max(axis=0) <= bound)
    limit = np.float32 if real == "float" else np.float64  # the header's limits are in its real type
    lower = np.array([j.lower for j in r.joints]).astype(limit).astype(np.float64)
    upper = np.array([j.upper for j in r.joints]).astype(limit).astype(np.float64)
    bounded = ~np.array([j.periodic for j in r.joints])
    inside = np.all((q[:, bounded] >= lower[bounded]) & (q[:, bounded] <= upper[bounded]), axis=1)
    assert np.array_equal(in_range.astype(bool), inside)


@pytest.mark.parametrize("flags", [["-Os"], ["-O2", "-DCSTAB_CHAIN_COMPACT=1"]])
def test_compact_evaluation_gives_the_same_bits(tmp_path, flags):
    """The table-driven evaluation (default under -Os) performs the same operations in the same
    order as the straight-line code: bit-identical torques and parts, strict C99 and C++17."""
    form, r = computed("chain", "1%"), subject("chain")
    header = generate(form, name="chain", real="double")
    straight = compile_harness(tmp_path / "straight", header, "cstab_chain", r.dof, parts=PARTS)
    q, qd, qdd = adversarial_states(r, 100, seed=8)
    want = run_parts_harness(straight, q, qd, qdd)
    for lang in ("c", "c++"):
        exe = compile_harness(tmp_path / f"compact_{lang}", header, "cstab_chain", r.dof, lang, PARTS, tuple(flags))
        got = run_parts_harness(exe, q, qd, qdd)
        assert all(np.array_equal(got[part], want[part]) for part in PARTS)  # every part, compact too


def test_golden_exact_computed_header_runs_like_rnea(tmp_path):
    """tests/golden/rod3_compute_double.h (reviewed in test_golden.py) is RNEA itself, to 1e-10."""
    r = robot("rod3")
    exe = compile_harness(tmp_path, (GOLDEN / "rod3_compute_double.h").read_text(), "cstab_rod3", r.dof)
    q, qd, qdd = sample_states(r, 50, seed=4)
    tau, _ = run_harness(exe, q, qd, qdd)
    assert np.abs(tau - exact("rod3", q, qd, qdd)).max() <= 1e-10


def _template_operations(real: str) -> tuple[int, int]:
    """(multiplications, additions) written in templates/sincos_<real>.c.in's function, the
    -ffast-math fallback and the quadrant table left out: binary * and + - between spaces."""
    import re

    from cstab.resources import render

    text = render(f"sincos_{real}.c.in", p="p").split("{\n", 1)[1]
    text = re.sub(r"#if defined\(__FAST_MATH__\).*?#else", "", text, flags=re.DOTALL)
    code = " ".join(line.split("/*")[0].strip() for line in text.splitlines() if not line.lstrip().startswith("#"))
    return code.count(" * "), code.count(" + ") + code.count(" - ")


@pytest.mark.parametrize("real", ["double", "float"])
def test_sincos_operations_are_the_templates(real):
    from cstab.cgen.header import SINCOS_OPERATIONS

    counted = SINCOS_OPERATIONS[real]
    assert (counted["multiplications"], counted["additions"]) == _template_operations(real)


@pytest.mark.parametrize("part", ["torque", "gravity", "mass_matrix", "coriolis", "coriolis_matrix"])
def test_operation_count_is_what_the_header_emits(part):
    """One C line per program instruction and one sincos call per angle the count charges for,
    for each part's function."""
    form = computed("ur5", "1%")
    body = generate(form, name="ur5", real="double").split(f"void cstab_ur5_{part}(")[-1].split("\n}\n")[0]
    program = form.program if part == "torque" else form.parts[part]
    assert body.count("const cstab_ur5_real t") == program.size
    ops = operation_count(form, part, interp="exact", real="double")
    calls = body.count("cstab_ur5_sincos(q[")
    assert ops["multiplications"] == program.counts()["multiplications"] + _template_operations("double")[0] * calls
    if part == "torque":
        assert sum(ops.values()) < 150 * 6 - 48 + 131 * 6 - 48  # fewer than Luh-Walker-Paul's RNEA count


def test_hdf5_round_trip_schema_and_reproducible_bytes(tmp_path):
    form = computed("telescope", "1%")
    for name in ("a.h5", "b.h5"):
        hdf5.write(form, tmp_path / name)
    assert (tmp_path / "a.h5").read_bytes() == (tmp_path / "b.h5").read_bytes()
    schema = json.loads((data_dir("schemas") / "compute.schema.json").read_text())
    jsonschema.validate(hdf5.describe(tmp_path / "a.h5"), schema)
    back = load(tmp_path / "a.h5")
    q, qd, qdd = sample_states(telescope(), 100, seed=1)
    assert np.array_equal(back.torque(q, qd, qdd), form.torque(q, qd, qdd))
    assert np.array_equal(back.certified_error("float"), form.certified_error("float"))


def test_auto_picks_the_candidate_with_fewest_operations():
    """ur5 at 1%: both plan and computed form meet the target; the one chosen has the fewest operations."""
    form, candidates = choose(robot("ur5"), Target.parse("1%"), None, "auto", "double")
    fit = [c for c in candidates if c.reason is None]
    assert {c.method for c in fit} == {"plan", "compute"}
    assert form is fit[0].form and fit[0].total == min(c.total for c in fit)
    assert [c.method for c in candidates if c.reason] == ["grid"]


def test_cli_build_inspect_eval_computed(fresh_dir):
    res = run_cli("build", "rod3", "--max-error", "1%", "-o", "auto.h5")
    assert res.exit_code == 0 and "chosen:" in res.output and "runner-up:" in res.output, res.output
    res = run_cli("build", "rod3", "--max-error", "1%", "--method", "compute", "-o", "r.h5")
    assert res.exit_code == 0 and "certified bound" in res.output, res.output
    info = json.loads(run_cli("inspect", "r.h5", "--format", "json").output)
    jsonschema.validate(info, json.loads((data_dir("schemas") / "inspect.schema.json").read_text()))
    assert info["kind"] == "compute" and len(info["certified_error"]["exact"]) == 3
    out = run_cli("eval", "r.h5", "--q", "0.3,0.8,-0.4", "--qd", "0.5,-1,2", "--qdd", "1,0,-3").output
    tau = eval_values(out)[0]
    ref = exact("rod3", [[0.3, 0.8, -0.4]], [[0.5, -1, 2]], [[1, 0, -3]])[0]
    assert np.all(np.abs(tau - ref) <= np.array(info["certified_error"]["exact"]) + 1e-12)
    assert run_cli("build", "rod3", "--method", "grid", "--max-error", "0").exit_code == 1  # a grid is never exact
    assert run_cli("build", "rod3", "--method", "plan").exit_code == 1
    res = run_cli("build", "rod3", "--method", "compute", "-o", "exact.h")
    assert res.exit_code == 0 and "exact (no --max-error)" in Path("exact.h").read_text()


@pytest.mark.parametrize("real", ["float", "double"])
def test_python_modes_are_the_headers_arithmetic_bit_for_bit(tmp_path, real):
    """form.torque and every part in mode float (double) perform the float (double) header's
    operations in its order, its own sine and cosine included (sincos.py): the same bits."""
    form, r = computed("chain", "1%"), subject("chain")
    exe = compile_harness(tmp_path, generate(form, name="chain", real=real), "cstab_chain", r.dof, parts=PARTS)
    q, qd, qdd = adversarial_states(r, 200, seed=41)
    t = np.float32 if real == "float" else np.float64
    q, qd, qdd = (x.astype(t).astype(np.float64) for x in (q, qd, qdd))  # what the harness reads
    c = run_parts_harness(exe, q, qd, qdd)
    assert np.array_equal(c["torque"], form.torque(q, qd, qdd, real).astype(np.float64))
    for part in PARTS[1:]:
        assert np.array_equal(c[part], form.part(part, q, qd, real).astype(np.float64)), part


def test_header_sincos_literals_round_as_the_c_compiler_rounds_them(tmp_path):
    """sincos.py's constants, decimal strings parsed through float64, are the float32 values C's
    `f` literals are (no double rounding): checked against the compiler."""
    import subprocess

    from cstab.forms.computed.sincos import FLOAT

    values = [FLOAT["two_over_pi"], *FLOAT["pi2"], *FLOAT["sin"], *FLOAT["cos"]]
    source = tmp_path / "lit.c"
    source.write_text("#include <stdio.h>\nint main(void) {\n" + "".join(
        f'    printf("%.9g\\n", (double){v}f);\n' for v in values) + "    return 0;\n}\n")
    exe = tmp_path / "lit"
    subprocess.run(["cc", "-std=c99", str(source), "-o", str(exe)], check=True, capture_output=True)
    printed = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()
    assert [np.float32(float(p)) for p in printed] == [np.float32(float(v)) for v in values]


def test_inspect_says_periodic_instead_of_a_turn_of_limits(fresh_dir):
    assert run("build", "ur5", "--max-error", "1%", "--method", "compute", "-o", "u.h5", "-q").exit_code == 0
    text = run("inspect", "u.h5").output
    assert "shoulder_pan_joint periodic" in text and "3.142" not in text
    info = __import__("json").loads(run("inspect", "u.h5", "--format", "json").output)
    assert all(j["periodic"] for j in info["joints"])


def test_a_computed_forms_certified_error_is_keyed_by_its_modes(fresh_dir):
    run_cli("build", "rod3", "--max-error", "1%", "--method", "compute", "-o", "c.h5", ok=True)
    s = json.loads(run_cli("inspect", "c.h5", "--format", "json", ok=True).output)
    assert set(s["certified_error"]) == {"double", "float", "fixed32", "exact"}
    assert s["certified_error"]["exact"] == s["certified_error"]["double"]
    assert all(f > d for f, d in zip(s["certified_error"]["float"], s["certified_error"]["double"]) if d > 0)


@pytest.mark.parametrize("part", ["gravity", "coriolis"])
def test_a_part_that_is_rnea_takes_the_vector_norm_rounding_bound_and_it_holds_in_float(part):
    """Gravity and the Coriolis vector are RNEA programs: their rounding bound is the smaller of the
    running error bound and the vector-norm one (rounding.py, with the part's flags), per row, and
    float32 evaluation of the part's program stays within it."""
    from cstab.forms.computed.compile import input_errors
    from cstab.forms.computed.program import rounding_bound
    from cstab.forms.computed.rounding import part_flags
    from cstab.forms.computed.rounding import rounding_bound as vector_bound
    from cstab.forms.computed.sincos import header_sincos
    from cstab.forms.computed.symbolic import input_box

    form, r = computed("chain", "1%"), subject("chain")
    chosen = frames(r, form.frames)
    regrouped = regroup(chosen.links, form.inertial, r.gravity)
    held = {d.joint: float(form.reference[d.joint]) for d in form.dropped}
    bounds, angle = input_box(r, chosen.offsets)
    errors = input_errors(r, chosen.offsets, "float", len(angle))
    flat = rounding_bound(form.parts[part], bounds, errors, 2.0**-24, constants_rounded=True)
    norms = vector_bound(r, chosen, regrouped, held, 2.0**-24, True, errors[0 : 2 * r.dof : 2],
                         **part_flags(r, part)[0])
    bound = form.part_rounding[part]["float"]
    assert np.all(bound <= np.maximum(flat, norms)) and np.all(bound <= norms) and np.any(norms < flat)
    q, qd, _ = adversarial_states(r, 300, seed=78)
    q, qd = (x.astype(np.float32).astype(np.float64) for x in (q, qd))
    q = np.where(form._held, form.reference, q)
    zero = np.zeros_like(q)
    got = form.parts[part].evaluate(inputs(form, form.offsets, q, qd, zero, dtype=np.float32, sincos=header_sincos),
                                    np.float32).astype(np.float64)
    x = inputs(form, form.offsets, q, qd, zero).astype(np.longdouble)
    assert np.all(np.abs(got - form.parts[part].evaluate(x, np.longdouble).astype(np.float64)) <= bound)

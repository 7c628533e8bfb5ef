"""A payload known at run time (build --payload LINK): every loaded part of the computed form, in
Python and in C, against Pinocchio with the load attached to LINK (rnea, computeGeneralizedGravity,
crba, nonLinearEffects, computeCoriolisMatrix), within its certified bound over the whole box."""

from __future__ import annotations

import functools
import json
from dataclasses import replace

import jsonschema
import numpy as np
import pinocchio as pin
import pytest
from cbuild import PARTS, compile_harness, run_parts_harness
from conftest import adversarial_states, eval_values, robot, run_cli
from test_compute import computed, subject

import cstab
from cstab.cgen import generate, operation_count
from cstab.errors import UnsupportedReal
from cstab.files import hdf5
from cstab.forms.computed.compile import compile_computation
from cstab.model.dynamics import Dynamics
from cstab.model.payload import (
    Payload,
    attached,
    inertia_entries,
    payload_spec,
    sample_payloads,
)
from cstab.reduce.target import Target
from cstab.resources import data_dir

# One worker runs this module (pytest-xdist --dist loadgroup): its loaded forms (loaded_form, stored_form) are built
# once, not once per worker that runs a test of them.
pytestmark = pytest.mark.xdist_group("payload")

SLACK = 1e-11  # relative to the part's peak: Pinocchio's own rounding and cstab's float64 evaluation
LINKS = {"ur5": "tool0", "panda": "panda_hand_tcp", "chain": "l5", "telescope": None}


def spec_of(name: str, max_mass: float = 5.0, radius: float = 0.1):
    r = subject(name)
    link = LINKS[name] or [f.name for f in r.model.frames if f.parentJoint == r.model.njoints - 1][-1]
    return payload_spec(r, link, max_mass, radius)


@functools.cache
def loaded_form(name: str, max_error: str = "1%", max_mass: float = 5.0):
    r = subject(name)
    return compile_computation(replace(r, payload=spec_of(name, max_mass)), Target.parse(max_error))


def truth(r, spec, load: Payload, q, qd, qdd):
    """Part -> Pinocchio's value with `load` attached, per state; the Christoffel matrix from the
    loaded robot's exact coefficients (Gamma_ijk = C_ijk / 2, Gamma_ijj = C_ijj)."""
    model = attached(r, spec, load)
    data = model.createData()
    out = {p: [] for p in ("torque", "gravity", "mass_matrix", "coriolis", "mdot")}
    for x, v, a in zip(r.configuration(q).T, qd, qdd):
        out["torque"].append(pin.rnea(model, data, x, v, a).copy())
        g = pin.computeGeneralizedGravity(model, data, x).copy()
        m = pin.crba(model, data, x).copy()
        out["gravity"].append(g)
        out["mass_matrix"].append(np.triu(m) + np.triu(m, 1).T)
        out["coriolis"].append(pin.nonLinearEffects(model, data, x, v) - g)
        c = pin.computeCoriolisMatrix(model, data, x, v).copy()
        out["mdot"].append(c + c.T)
    out = {k: np.array(v) for k, v in out.items()}
    dyn = Dynamics(replace(r, model=model))
    out["coriolis_matrix"] = dyn.coefficients.coriolis_matrix(dyn.evaluate(q), dyn.coefficients.ids, qd)
    return out


def row_error(part: str, got, want):
    err = np.abs(got - want)
    return err.sum(axis=2) if part.endswith("matrix") else err


@pytest.mark.parametrize("name,mode", [("ur5", "double"), ("ur5", "float"), ("chain", "double"), ("chain", "float"),
                                       ("telescope", "double"), ("panda", "float")])
def test_every_loaded_part_is_within_its_certified_bound_of_pinocchio_with_the_load_attached(name, mode):
    f, r = loaded_form(name), subject(name)
    bound = f.certified_loaded(mode)
    assert set(bound) == set(PARTS) | {"mass_matrix_inverse", "forward_dynamics"}  # derived: test_forward_dynamics
    for k, load in enumerate(sample_payloads(f.payload, 5, 21)):  # corners of the box first, then random loads
        assert f.payload_in_range(load)
        q, qd, qdd = adversarial_states(r, 8, 30 + k)
        want = truth(r, f.payload, load, q, qd, qdd)
        got = {"torque": f.torque(q, qd, qdd, mode, payload=load)}
        for part in PARTS[1:]:
            got[part] = f.part(part, q, qd if part.startswith("coriolis") else None, mode, payload=load)
        for part in PARTS:
            err = row_error(part, got[part], want[part]).max(axis=0)
            assert np.all(err <= bound[part] + SLACK * (1 + np.abs(want[part]).max())), (part, err, bound[part])


@pytest.mark.parametrize("name", ["ur5", "chain"])
def test_the_loaded_torque_stays_within_the_target_and_its_bound_grows_with_the_box(name):
    f, small = loaded_form(name), loaded_form(name, "1%", 1.0)
    for real in ("double", "float"):
        assert np.all(f.certified_loaded(real)["torque"] <= f.tolerance)
    assert np.all(np.array(f.measured["loaded_float"]) <= f.certified_loaded("float")["torque"])
    # the loaded torque program keeps every value (pruning/values.py prunes the plain one only)
    grown = f.certified_loaded("double")["torque"] - (f.certified_error("double") - f.value_cost)
    assert np.all(grown >= 0) and np.any(f.certified_loaded("double")["torque"]
                                         > small.certified_loaded("double")["torque"])


def test_a_load_of_zero_mass_gives_the_plain_torque_and_every_plain_part_is_unchanged():
    f, r = loaded_form("ur5"), subject("ur5")
    q, qd, qdd = adversarial_states(r, 20, 40)
    bound = f.certified_loaded("double")["torque"] + f.certified_error("double")
    assert np.all(np.abs(f.torque(q, qd, qdd, payload=Payload(0.0)) - f.torque(q, qd, qdd)).max(axis=0) <= bound)
    plain = Dynamics(r).torque(q, qd, qdd)
    assert np.all(np.abs(f.torque(q, qd, qdd) - plain).max(axis=0) <= f.certified_error("double") + 1e-11)


SPINDLE = """<?xml version="1.0"?><robot name="spindle"><link name="base"/>
<joint name="lift" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
<limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
<link name="arm"><inertial><origin xyz="0.3 0 0"/><mass value="2"/>
<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial></link>
<joint name="spin" type="revolute"><parent link="arm"/><child link="disc"/><origin xyz="0.6 0 0"/><axis xyz="1 0 0"/>
<limit lower="-3" upper="3" effort="5" velocity="4"/></joint>
<link name="disc"><inertial><origin xyz="0.05 0 0"/><mass value="0.5"/>
<inertia ixx="0.002" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
<joint name="flange" type="fixed"><parent link="disc"/><child link="tool"/><origin xyz="0.1 0 0"/></joint>
<link name="tool"/></robot>"""


def test_the_last_joint_is_not_dropped_when_a_load_rides_on_it(tmp_path):
    """A last link symmetric about its axis makes its joint irrelevant, until a load rides on it."""
    from cstab.model.robots import load_robot

    (tmp_path / "spindle.urdf").write_text(SPINDLE)
    r = load_robot(str(tmp_path / "spindle.urdf"))
    assert [d.name for d in compile_computation(r, Target.parse("1%")).dropped] == ["spin"]
    f = compile_computation(replace(r, payload=payload_spec(r, "tool", 1.0, 0.05)), Target.parse("1%"))
    assert f.dropped == ()
    load = Payload(1.0, (0.0, 0.05, 0.0))
    q, qd, qdd = adversarial_states(r, 10, 46)
    want = truth(r, f.payload, load, q, qd, qdd)["torque"]
    assert np.all(np.abs(f.torque(q, qd, qdd, payload=load) - want).max(axis=0)
                  <= f.certified_loaded("double")["torque"] + 1e-11)
    assert np.abs(want[:, 1]).max() > 0.1  # the off-axis load needs the spindle's torque


@pytest.mark.parametrize("lang", ["c", "c++"])
@pytest.mark.parametrize("real", ["float", "double"])
def test_each_loaded_function_of_the_header_computes_what_python_computes(tmp_path, real, lang):
    f, r = loaded_form("chain"), subject("chain")
    header = generate(f, name="chain", real=real)
    for part in PARTS:
        assert f"void cstab_chain_{part}_loaded(" in header and f"CSTAB_CHAIN_HAS_{part.upper()}_LOADED 1" in header
    assert "typedef struct {" in header and "} cstab_chain_payload;" in header
    exe = compile_harness(tmp_path, header, "cstab_chain", r.dof, lang, PARTS, loaded=True)
    q, qd, qdd = adversarial_states(r, 10, 41)
    loads = np.array([p.vector for p in sample_payloads(f.payload, len(q), 42)])
    kind = np.float32 if real == "float" else np.float64
    q, qd, qdd, loads = (x.astype(kind).astype(np.float64) for x in (q, qd, qdd, loads))
    out = run_parts_harness(exe, q, qd, qdd, PARTS, loads)
    for part in PARTS:
        want = np.array([f.torque(q[i], qd[i], qdd[i], real, payload=loads[i]) if part == "torque" else
                         f.part(part, q[i], qd[i], real, payload=loads[i]) for i in range(len(q))])
        allowed = 2 * f.certified_loaded(real)[part] if real == "float" else 1e-12 * (1 + np.abs(want).max())
        assert np.all(row_error(part, out[part], want).max(axis=0) <= allowed), part


def test_payload_in_range_in_c_agrees_with_python_inside_and_outside_the_box(tmp_path):
    f, r = loaded_form("chain"), subject("chain")
    spec = f.payload
    inside = sample_payloads(spec, 8, 43)[6:] + [Payload(1.0, (0.05, 0, 0), (0.001, 0, 0.001, 0, 0, 0.001))]
    outside = [Payload(6.0), Payload(1.0, (0.2, 0, 0)), Payload(1.0, (0, 0, 0), (0.03, 0, 0, 0, 0, 0)),
               Payload(1.0, (0, 0, 0), (0.001, 0.002, 0.001, 0, 0, 0.001))]  # mass, com, trace, not semi-definite
    loads = inside + outside
    assert [f.payload_in_range(p) for p in loads] == [True] * len(inside) + [False] * len(outside)
    exe = compile_harness(tmp_path, generate(f, name="chain", real="double"), "cstab_chain", r.dof, "c", ("torque",),
                          loaded=True)
    q = np.zeros((len(loads), r.dof))
    out = run_parts_harness(exe, q, q, q, ("torque",), np.array([p.vector for p in loads]))
    assert out["payload_in_range"].tolist() == [1] * len(inside) + [0] * len(outside)


def test_the_header_says_the_box_and_each_loaded_bound_and_costs_little_more_than_the_plain_torque():
    f = loaded_form("ur5")
    text = generate(f, name="ur5", real="float")
    assert "payload:      on tool0" in text and "mass <= 5 kg, |com| <= 0.1 m" in text
    for part in PARTS:
        assert f"  {part}_loaded: " in text
    plain = sum(operation_count(f, interp="exact", real="double").values())
    loaded = sum(operation_count(f, "torque_loaded", interp="exact", real="double").values())
    assert plain < loaded <= 1.4 * plain  # operations; the time (make bench) is what the 1.3x target is of


def test_hdf5_round_trip_keeps_the_payload_and_matches_the_schema(tmp_path):
    f = loaded_form("chain")
    hdf5.write(f, tmp_path / "a.h5")
    hdf5.write(f, tmp_path / "b.h5")
    assert (tmp_path / "a.h5").read_bytes() == (tmp_path / "b.h5").read_bytes()
    jsonschema.validate(hdf5.describe(tmp_path / "a.h5"),
                        json.loads((data_dir("schemas") / "compute.schema.json").read_text()))
    back = cstab.load(tmp_path / "a.h5")
    load = sample_payloads(f.payload, 7, 44)[-1]
    q, qd, qdd = adversarial_states(subject("chain"), 5, 45)
    assert back.payload.frame == "l5" and back.payload.max_mass == 5.0
    assert np.array_equal(back.torque(q, qd, qdd, payload=load), f.torque(q, qd, qdd, payload=load))
    assert np.array_equal(back.certified_loaded("float")["mass_matrix"], f.certified_loaded("float")["mass_matrix"])


def test_python_refuses_a_load_for_a_form_built_without_one_and_a_negative_mass():
    plain = computed("chain", "1%")
    with pytest.raises(cstab.InputError, match="takes no payload"):
        plain.torque(np.zeros(5), payload=cstab.Payload(1.0))
    with pytest.raises(cstab.InputError, match="zero or positive"):
        cstab.Payload(-1.0)
    with pytest.raises(UnsupportedReal, match="fixed32"):
        loaded_form("chain").torque(np.zeros(5), mode="fixed32", payload=cstab.Payload(1.0))


def test_build_and_eval_with_a_payload_on_the_command_line(fresh_dir):
    done = run_cli("build", "ur5", "--max-error", "1%", "--method", "compute", "--payload", "tool0", "--payload-mass",
                   "5", "-o", "u.h5", ok=True)
    assert "payload  on tool0" in done.output and "torque_loaded" in done.output
    f = cstab.load(fresh_dir / "u.h5")
    q = np.array([0.1, -1.0, 1.0, 0.2, 1.0, 0.3])
    out = run_cli("eval", "u.h5", "--q", ",".join(map(str, q)), "--load", "2,0,0,0.05", ok=True).output
    assert np.array_equal(eval_values(out)[0], f.torque(q, payload=Payload(2.0, (0, 0, 0.05))))
    assert not np.array_equal(eval_values(out)[0], f.torque(q))
    far = run_cli("eval", "u.h5", "--q", ",".join(map(str, q)), "--load", "6,0,0,0", ok=True)
    assert "warning: payload 6 kg" in far.output and "outside the certified box" in far.output
    s = json.loads(run_cli("inspect", "u.h5", "--format", "json", ok=True).output)
    jsonschema.validate(s, json.loads((data_dir("schemas") / "inspect.schema.json").read_text()))
    assert s["payload"]["frame"] == "tool0" and set(s["payload"]["certified_error"]) == set(PARTS)
    header = run_cli("build", "ur5", "--max-error", "1%", "--method", "compute", "--payload", "tool0", "-o", "u.h",
                     ok=True)
    assert "void cstab_ur5_gravity_loaded(" in (fresh_dir / "u.h").read_text() and header.exit_code == 0


@pytest.mark.parametrize("args,message", [
    (("--payload", "tool"), "did you mean tool0 or"),
    (("--payload", "forearm_link"), "not on the chain's last moving body"),
    (("--payload", "tool0", "--payload-mass", "0"), "--payload-mass 0: must be positive"),
    (("--payload", "tool0", "--payload-offset", "-1"), "--payload-offset -1: must be positive"),
    (("--payload-mass", "2"), "give --payload too"),
    (("--payload", "tool0", "--method", "grid", "--max-error", "1%"), "far larger still"),
    (("--payload", "tool0", "--real", "fixed32"), "float or double"),
])
def test_bad_payload_options_get_one_line_and_a_nonzero_exit(fresh_dir, args, message):
    extra = () if "--method" in args else ("--max-error", "1%")
    done = run_cli("build", "ur5", *extra, *args, "-o", "x.h")
    assert done.exit_code != 0 and message in done.output and "Traceback" not in done.output
    assert len(done.output.strip().splitlines()) == 1 and not (fresh_dir / "x.h").exists()


def test_eval_refuses_a_load_for_a_form_without_one(fresh_dir):
    run_cli("build", "ur5", "--max-error", "1%", "-o", "p.h5", ok=True)
    done = run_cli("eval", "p.h5", "--q", "0,0,0,0,0,0", "--load", "1,0,0,0")
    assert done.exit_code != 0 and "--load: p.h5 was built without --payload LINK" in done.output
    bad = run_cli("eval", "p.h5", "--q", "0,0,0,0,0,0", "--load", "1,0")
    assert bad.exit_code == 2 and "MASS,CX,CY,CZ" in bad.output and "'--load'" in bad.output


def test_the_target_of_a_percentage_counts_the_box_largest_load():
    f, plain = loaded_form("ur5"), computed("ur5", "1%")
    assert np.all(f.tolerance >= plain.tolerance - 1e-12) and f.tolerance[-1] > plain.tolerance[-1]


def test_fit_recovers_a_2_kg_payload_from_a_simulated_12_s_log_with_1_percent_noise(fresh_dir):
    """excite writes the log of ur5 carrying 2 kg on tool0 (1% torque noise, 12 s); fit --payload
    finds its mass within 2% and its com within 5 mm, the rest of the arm held; OUT is a robot."""
    com = np.array([0.01, -0.02, 0.05])
    run_cli("excite", "ur5", "--simulate", "--noise", "0.01", "--seconds", "12", "--load",
            "2," + ",".join(map(str, com)), "--payload", "tool0", "-o", "log.csv", ok=True)
    done = run_cli("fit", "ur5", "--data", "log.csv", "--payload", "tool0", "--max-error", "1%", "-o", "loaded.h5",
                   ok=True)
    assert "payload  fitted on tool0" in done.output and " ± " in done.output
    s = json.loads(run_cli("inspect", "loaded.h5", "--format", "json", ok=True).output)
    jsonschema.validate(s, json.loads((data_dir("schemas") / "inspect.schema.json").read_text()))
    p = s["payload"]
    assert p["frame"] == "tool0" and abs(p["mass"] - 2.0) <= 0.02 * 2.0
    assert np.linalg.norm(np.array(p["com"]) - com) <= 0.005
    assert 0 < p["uncertainty"]["mass"] < 0.02 and len(p["uncertainty"]["inertia"]) == 6
    assert abs(p["mass"] - 2.0) <= 5 * p["uncertainty"]["mass"] + 1e-3  # the sigma is of the right size
    # OUT is ur5 carrying it: its gravity torques are the loaded arm's, and it is a ROBOT for build
    r = robot("ur5")
    spec = payload_spec(r, "tool0")
    q = np.array([[0.3, -1.2, 1.0, -0.5, 1.1, 0.4]])
    want = Dynamics(replace(r, model=attached(r, spec, Payload(2.0, tuple(com))))).torque(q, 0 * q, 0 * q)
    form = cstab.load(fresh_dir / "loaded.h5")
    assert np.all(np.abs(form.torque(q[0]) - want[0]) <= 0.01 * np.abs(want[0]) + form.tolerance)
    again = run_cli("build", "loaded.h5", "--max-error", "1%", "-o", "again.h5", ok=True)
    assert "payload  fitted on tool0" in again.output


def test_fit_payload_refuses_a_log_that_does_not_move_the_load(fresh_dir):
    t = np.arange(0, 2, 0.01)
    rows = np.hstack([t[:, None], np.zeros((len(t), 12)), np.tile([0, -20.0, -5.0, 0, 0, 0], (len(t), 1))])
    np.savetxt(fresh_dir / "still.csv", rows, delimiter=",")
    done = run_cli("fit", "ur5", "--data", "still.csv", "--payload", "tool0", "-o", "x.h5")
    assert done.exit_code != 0 and "excites the payload too little" in done.output and "Traceback" not in done.output
    assert not (fresh_dir / "x.h5").exists()


def test_simulate_with_a_known_load_tracks_better_and_prints_both_cases(fresh_dir):
    done = run_cli("simulate", "rod3", "--load", "2", "--load-known", "--controllers", "inverse,exact",
                   "--dt", "0.004", "--format", "json", ok=True)
    out = json.loads(done.output[done.output.index("{"):])
    assert set(out) >= {"inverse", "exact", "inverse+load", "exact+load", "setup"}
    assert max(out["inverse+load"]["rms"]) < 0.2 * max(out["inverse"]["rms"])
    assert np.allclose(out["inverse+load"]["rms"], out["exact+load"]["rms"], rtol=0.05, atol=1e-6)
    bad = run_cli("simulate", "rod3", "--load-known")
    assert bad.exit_code != 0 and "give --load MASS" in bad.output


# --- grids and plans: the payload as ten point-mass forms (forms/payload.py) ----------------------
@functools.cache
def stored_form(kind: str):
    """rod3 carrying up to 2 kg within 5 cm of link3: a grid at M = 8, a plan at 1%."""
    from cstab.forms.grid.build import build
    from cstab.forms.plan.compile import compile_plan

    r = robot("rod3")
    loaded = replace(r, payload=payload_spec(r, "link3", 2.0, 0.05))
    return build(loaded, resolution=("8",), tolerance=Target.parse("0.1%"))[0] if kind == "grid" else compile_plan(loaded, Target.parse("1%"))


@pytest.mark.parametrize("kind,mode", [("grid", "nearest"), ("grid", "linear"), ("grid", "cubic"), ("plan", "exact")])
def test_every_loaded_part_of_a_grid_or_plan_is_within_its_certified_bound_of_pinocchio(kind, mode):
    f, r = stored_form(kind), robot("rod3")
    bound = f.certified_loaded(mode)
    assert set(bound) == set(PARTS) | {"mass_matrix_inverse", "forward_dynamics"} and len(f.payload_basis.forms) == 10
    for k, load in enumerate(sample_payloads(f.payload, 5, 50)):
        q, qd, qdd = adversarial_states(r, 8, 51 + k)
        want = truth(r, f.payload, load, q, qd, qdd)
        for part in PARTS:
            got = (f.torque(q, qd, qdd, mode, payload=load) if part == "torque" else
                   f.part(part, q, qd if part.startswith("coriolis") else None, mode, payload=load))
            err = row_error(part, got, want[part]).max(axis=0)
            assert np.all(err <= bound[part] + SLACK * (1 + np.abs(want[part]).max())), (part, err, bound[part])


def test_the_point_forms_weights_reproduce_any_load_and_are_bounded_over_the_box():
    from cstab.forms.payload import link_parameters, point_parameters

    basis = stored_form("plan").payload_basis
    for load in sample_payloads(basis.spec, 20, 52):
        w = basis.weights(load)
        rebuilt = sum(wj * point_parameters(p) for wj, p in zip(w, basis.points))
        assert np.allclose(rebuilt, link_parameters(load), rtol=1e-12, atol=1e-14)
        assert np.all(np.abs(w) <= basis.weight_bounds * (1 + 1e-12)) and abs(w.sum() - load.mass) < 1e-12


@pytest.mark.parametrize("lang", ["c", "c++"])
@pytest.mark.parametrize("kind,real", [("grid", "float"), ("grid", "double"), ("plan", "float"), ("plan", "double")])
def test_a_grid_or_plan_header_loaded_functions_compute_what_python_computes(tmp_path, kind, real, lang):
    from cstab.cgen import header_loaded

    f, r = stored_form(kind), robot("rod3")
    interp = "linear" if kind == "grid" else "exact"
    header = generate(f, name="rod3", real=real, interp=interp)
    assert "void cstab_rod3_p9_torque(" in header and "void cstab_rod3_mass_matrix_loaded(" in header
    exe = compile_harness(tmp_path, header, "cstab_rod3", r.dof, lang, PARTS, loaded=True)
    q, qd, qdd = adversarial_states(r, 10, 53)
    loads = np.array([p.vector for p in sample_payloads(f.payload, len(q), 54)])
    kind32 = np.float32 if real == "float" else np.float64
    q, qd, qdd, loads = (x.astype(kind32).astype(np.float64) for x in (q, qd, qdd, loads))
    out = run_parts_harness(exe, q, qd, qdd, PARTS, loads)
    bound = header_loaded(f, interp=interp, real=real)
    mode = interp if kind == "grid" else None
    for part in PARTS:
        want = np.array([f.torque(q[i], qd[i], qdd[i], mode, payload=loads[i]) if part == "torque" else
                         f.part(part, q[i], qd[i], mode, payload=loads[i]) for i in range(len(q))])
        # |header - python| <= |header - exact| + |python - exact|: the header's bound and the form's own
        allowed = bound[part] + f.certified_loaded(mode)[part] + 1e-9 * (1 + np.abs(want).max())
        assert np.all(row_error(part, out[part], want).max(axis=0) <= allowed), part
    inside = [f.payload_in_range(p) for p in loads[6:]]  # past the box's corners, which rounding may push out
    assert all(inside) and out["payload_in_range"][6:].tolist() == [1] * len(inside)


def test_a_grid_or_plan_with_a_payload_round_trips_through_hdf5_and_matches_its_schema(tmp_path):
    for kind, schema_name in (("grid", "table.schema.json"), ("plan", "plan.schema.json")):
        f = stored_form(kind)
        hdf5.write(f, tmp_path / f"{kind}.h5")
        jsonschema.validate(hdf5.describe(tmp_path / f"{kind}.h5"),
                            json.loads((data_dir("schemas") / schema_name).read_text()))
        back = cstab.load(tmp_path / f"{kind}.h5")
        load = sample_payloads(f.payload, 7, 55)[-1]
        q, qd, qdd = adversarial_states(robot("rod3"), 4, 56)
        assert np.array_equal(back.torque(q, qd, qdd, payload=load), f.torque(q, qd, qdd, payload=load))
        assert back.payload.frame == "link3" and len(back.payload_basis.forms) == 10


def test_build_with_a_payload_reports_the_point_forms_storage_and_auto_weighs_torque_loaded(fresh_dir):
    done = run_cli("build", "rod3", "--max-error", "1%", "--payload", "link3", "--payload-mass", "2",
                   "--payload-offset", "0.05", "--method", "plan", "-o", "p.h5", ok=True)
    assert "10 point-mass plans store" in done.output and "of torque_loaded" in done.output
    s = json.loads(run_cli("inspect", "p.h5", "--format", "json", ok=True).output)
    jsonschema.validate(s, json.loads((data_dir("schemas") / "inspect.schema.json").read_text()))
    assert s["payload"]["point_forms"] == 10 and s["payload"]["point_bytes"] > 0
    auto = run_cli("build", "rod3", "--max-error", "1%", "--payload", "link3", "-o", "a.h", ok=True)
    assert "chosen: compute" in auto.output and "runner-up: plan" in auto.output


def test_a_fitted_robot_with_friction_carries_it_into_the_loaded_torque_in_python_and_c(tmp_path):
    from cstab.fit.excitation import with_friction

    r = with_friction(subject("chain"), 0.3, 0.2)
    f = compile_computation(replace(r, payload=spec_of("chain", 2.0)), Target.parse("1%"))
    header = generate(f, name="chain", real="double")
    exe = compile_harness(tmp_path, header, "cstab_chain", r.dof, "c", ("torque",), loaded=True)
    q, qd, qdd = adversarial_states(r, 6, 57)
    loads = np.array([p.vector for p in sample_payloads(f.payload, len(q), 58)])
    out = run_parts_harness(exe, q, qd, qdd, ("torque",), loads)["torque"]
    want = np.array([f.torque(q[i], qd[i], qdd[i], "double", payload=loads[i]) for i in range(len(q))])
    assert np.abs(out - want).max() <= 1e-9 * (1 + np.abs(want).max())
    truth_ = np.array([Dynamics(replace(r, model=attached(r, f.payload, Payload(*_split(loads[i]))))).torque(
        q[i:i + 1], qd[i:i + 1], qdd[i:i + 1])[0] for i in range(len(q))])
    assert np.all(np.abs(want - truth_).max(axis=0) <= f.certified_loaded("double")["torque"] + 1e-9)


def _split(vector):
    return vector[0], tuple(vector[1:4]), tuple(vector[4:])


@pytest.mark.parametrize("real", ["float", "double"])
def test_payload_in_range_agrees_with_python_at_the_box_exact_edge(tmp_path, real):
    """At the box's very edge (|com| = R, a rank-one inertia of trace 2 m R², mass at its limit)
    Python's check and the header's payload_in_range() are one definition (model.payload's
    BOX_CONDITIONS, in double): they accept the same loads, in double every one of these."""
    f, r = loaded_form("chain"), subject("chain")
    spec, rng = f.payload, np.random.default_rng(5)
    t = np.float32 if real == "float" else np.float64  # what a header of that type is given
    loads = []
    for _ in range(200):
        axis, com = rng.normal(size=3), rng.normal(size=3)
        axis, com = axis / np.linalg.norm(axis), com / np.linalg.norm(com) * spec.radius
        mass = float(rng.choice([spec.max_mass, rng.uniform(0, spec.max_mass)]))
        inertia = 2 * mass * spec.radius**2 * np.outer(axis, axis)
        load = Payload(mass, tuple(com), inertia_entries(inertia))
        loads.append(Payload(*_split(load.vector.astype(t).astype(np.float64))))
    python = [f.payload_in_range(p) for p in loads]
    if real == "double":  # the stated box grown by EDGE holds its own edge, the check's rounding included
        assert all(python)  # (a float load at the edge may round out of it: then both say so)
    exe = compile_harness(tmp_path, generate(f, name="chain", real=real), "cstab_chain", r.dof, "c", ("torque",),
                          loaded=True)
    q = np.zeros((len(loads), r.dof))
    out = run_parts_harness(exe, q, q, q, ("torque",), np.array([p.vector for p in loads]))
    assert out["payload_in_range"].tolist() == [int(x) for x in python]

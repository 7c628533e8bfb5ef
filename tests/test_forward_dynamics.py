"""The parts mass_matrix_inverse and forward_dynamics (forms/inverse.py) of every form, in Python and in
C (compiled as C99 and C++ with the strict flags, and run), against Pinocchio's computeMinverse and
aba at seeded and corner states and torques within the effort limits, within their printed
bounds; `eval --quantity` with --tau and its refusals; inspect's JSON; fixed32's refusal; an
unproven bound printed as not bounded; the build failing on a bound its check refutes."""

from __future__ import annotations

import copy
import functools
import json
import subprocess
from dataclasses import replace

import jsonschema
import numpy as np
import pytest
from cbuild import compile_program
from conftest import adversarial_states, robot, run_cli
from test_compute import computed, subject
from test_parts import form as cached_form

from cstab.cgen import generate, header_parts, operation_count
from cstab.errors import PartError, RefutedBound
from cstab.forms import inverse
from cstab.forms import parts as registry
from cstab.forms.verify import check_parts, sample_torques
from cstab.model.dynamics import Dynamics
from cstab.resources import data_dir

pytestmark = pytest.mark.xdist_group("compute")  # the computed forms test_parts.py and test_compute.py share

SLACK = 1e-10  # relative to the part's peak: Pinocchio's own rounding (aba, computeMinverse) and float64's


def subject_form(kind: str):
    """rod3 as a grid (M = 8), a plan and a computed form at 1%, and UR5's computed form at 1% (cached)."""
    if kind == "compute:rod3":
        return computed("rod3", "1%")
    if kind == "compute:ur5":
        return computed("ur5", "1%")
    return cached_form(kind)


def arm(kind: str):
    return subject("ur5") if kind == "compute:ur5" else robot("rod3")


def states(r, count: int, seed: int, real: str = "double"):
    """Seeded and corner states (range corners, velocity bounds) and torques (effort corners first),
    as numbers of `real` (a float header's inputs, exactly)."""
    q, qd, _ = adversarial_states(r, count, seed)
    tau = sample_torques(r, len(q), seed)
    cast = np.float32 if real == "float" else np.float64
    return tuple(x.astype(cast).astype(np.float64) for x in (q, qd, tau))


def row_error(name: str, got, want) -> np.ndarray:
    """(N, rows) the part's per-row measure of |got - want|."""
    return registry.part(name).measure(got - want)


def within(err: np.ndarray, bound: np.ndarray, peak: float) -> bool:
    return bool(np.all(err <= bound + SLACK * (1 + peak)))


UNPROVEN = {("grid", "cubic")}  # rod3's grid at M = 8: its cubic M's eigenvalue bound is not positive
MODES = [("grid", "linear"), ("grid", "cubic"), ("plan", "exact"), ("compute:rod3", "double"),
         ("compute:rod3", "float"), ("compute:ur5", "double")]


@pytest.mark.parametrize("kind,mode", MODES)
def test_python_is_within_its_certified_bound_of_computeminverse_and_aba(kind, mode):
    f, r = subject_form(kind), arm(kind)
    q, qd, tau = states(r, 30, 41)
    bounds = f.certified_parts(mode)
    inv, fd = bounds["mass_matrix_inverse"], bounds["forward_dynamics"]
    assert inv.shape == fd.shape == (r.dof,)
    floor = f.mass_matrix_eigenvalue_bound(mode)
    if (kind, mode) in UNPROVEN:  # a cubic grid's M is not proven positive definite: nothing is claimed
        assert floor <= 0 and np.all(np.isinf(inv)) and np.all(np.isinf(fd))
    else:
        assert floor > 0 and np.all(np.isfinite(inv)) and np.all(np.isfinite(fd))
    want_inv, want_fd = inverse.inverse_reference(r, q), inverse.forward_reference(r, q, qd, tau)
    got_inv, got_fd = f.mass_matrix_inverse(q, mode), f.forward_dynamics(q, qd, tau, mode)
    assert got_inv.shape == (len(q), r.dof, r.dof) and got_fd.shape == (len(q), r.dof)
    assert np.array_equal(got_inv, np.swapaxes(got_inv, 1, 2))  # exactly symmetric
    assert within(row_error("mass_matrix_inverse", got_inv, want_inv).max(axis=0), inv, np.abs(want_inv).max())
    assert within(row_error("forward_dynamics", got_fd, want_fd).max(axis=0), fd, np.abs(want_fd).max())
    assert np.array_equal(got_fd, f.part("forward_dynamics", q, qd, mode, tau=tau))
    # the same algorithm as a solve of the form's own M, c and g, to the mode's rounding
    m = f.mass_matrix(q, mode)
    rhs = tau - f.coriolis(q, qd, mode) - f.gravity(q, mode)
    tight = 1e-3 if mode == "float" else 1e-9
    assert np.allclose(got_fd, np.linalg.solve(m, rhs[..., None])[..., 0], rtol=tight, atol=tight * np.abs(got_fd).max())
    assert np.allclose(got_inv, np.linalg.inv(m), rtol=tight, atol=tight * np.abs(got_inv).max())


def test_one_state_gives_one_value_and_tau_is_asked_for():
    f = subject_form("plan")
    q, qd, tau = (x[0] for x in states(robot("rod3"), 2, 43))
    assert f.mass_matrix_inverse(q).shape == (3, 3) and f.forward_dynamics(q, qd, tau).shape == (3,)
    from cstab.errors import InputError

    with pytest.raises(InputError, match="--tau is missing"):
        f.part("forward_dynamics", q, qd)
    with pytest.raises(InputError, match="--tau has 2 states but q has 1"):
        f.part("forward_dynamics", q, qd, tau=np.vstack([tau, tau]))


MAIN = """#include "table.h"
#include <stdio.h>

int main(void)
{
    double x[3 * DOF];
    PREFIX_real q[DOF], qd[DOF], tau[DOF], qdd[DOF], Minv[DOF * DOF];
    int i;
    for (;;) {
        for (i = 0; i < 3 * DOF; ++i)
            if (scanf("%lf", &x[i]) != 1)
                return 0;
        for (i = 0; i < DOF; ++i) {
            q[i] = (PREFIX_real)x[i];
            qd[i] = (PREFIX_real)x[DOF + i];
            tau[i] = (PREFIX_real)x[2 * DOF + i];
        }
        PREFIX_forward_dynamics(q, qd, tau, qdd);
        PREFIX_mass_matrix_inverse(q, Minv);
        for (i = 0; i < DOF; ++i)
            printf("%.17g ", (double)qdd[i]);
        for (i = 0; i < DOF * DOF; ++i)
            printf("%.17g ", (double)Minv[i]);
        printf("\\n");
    }
}
"""


@pytest.mark.parametrize("lang", ["c", "c++"])
@pytest.mark.parametrize("kind,interp,real", [("grid", "linear", "float"), ("plan", "exact", "float"),
                                              ("plan", "exact", "double"), ("compute:rod3", "exact", "float"),
                                              ("compute:ur5", "exact", "double")])
def test_the_headers_parts_compiled_and_run_are_within_the_printed_bounds(tmp_path, kind, interp, real, lang):
    f, r = subject_form(kind), arm(kind)
    n = r.dof
    header = generate(f, name="arm", real=real, interp=interp)
    assert ("void cstab_arm_forward_dynamics(const cstab_arm_real q[], const cstab_arm_real qd[],\n"
            "                                const cstab_arm_real tau[], cstab_arm_real qdd[])") in header
    assert "void cstab_arm_mass_matrix_inverse(const cstab_arm_real q[], cstab_arm_real Minv[])" in header
    assert "#define CSTAB_ARM_HAS_FORWARD_DYNAMICS 1" in header and "sqrt" not in header.split("*/", 1)[1]
    bounds = header_parts(f, interp=interp, real=real)
    for part in ("mass_matrix_inverse", "forward_dynamics"):  # the comment prints the bound the test checks
        assert f"  {part} [{registry.part(part).unit}]:" in header
    q, qd, tau = states(r, 25, 44, real)
    text = "\n".join(" ".join(repr(float(x)) for x in row) for row in np.hstack([q, qd, tau])) + "\n"
    main = MAIN.replace("PREFIX", "cstab_arm").replace("DOF", str(n))
    exe = compile_program(tmp_path / lang, header, "cstab_arm", main, lang)
    done = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True, timeout=60)
    out = np.array([[float(x) for x in line.split()] for line in done.stdout.splitlines()])
    assert out.shape == (len(q), n + n * n)
    c_fd, c_inv = out[:, :n], out[:, n:].reshape(-1, n, n)
    want_fd, want_inv = inverse.forward_reference(r, q, qd, tau), inverse.inverse_reference(r, q)
    assert np.array_equal(c_inv, np.swapaxes(c_inv, 1, 2))
    assert within(row_error("forward_dynamics", c_fd, want_fd).max(axis=0), bounds["forward_dynamics"],
                  np.abs(want_fd).max())
    assert within(row_error("mass_matrix_inverse", c_inv, want_inv).max(axis=0), bounds["mass_matrix_inverse"],
                  np.abs(want_inv).max())
    mode = real if kind.startswith("compute") else interp
    py_fd, py_inv = f.forward_dynamics(q, qd, tau, mode), f.mass_matrix_inverse(q, mode)
    if kind.startswith("compute"):  # the header's operations, in its real type: the same numbers
        assert np.array_equal(c_fd, py_fd) and np.array_equal(c_inv, py_inv)
    else:  # Python sums in double: the two within both bounds of each other
        own = f.certified_parts(mode)
        for part, c, py in (("forward_dynamics", c_fd, py_fd), ("mass_matrix_inverse", c_inv, py_inv)):
            assert np.all(row_error(part, c, py).max(axis=0) <= bounds[part] + own[part])


def test_the_operations_are_the_dependencies_and_the_factorisation_counted():
    for kind in ("plan", "compute:rod3"):
        f = subject_form(kind)
        deps = [operation_count(f, p, interp="exact", real="float") for p in ("mass_matrix", "gravity", "coriolis")]
        fd = operation_count(f, "forward_dynamics", interp="exact", real="float")
        own = inverse.forward_operations(f.dof)
        assert fd == {k: sum(d[k] for d in deps) + own[k] for k in own}
        inv = operation_count(f, "mass_matrix_inverse", interp="exact", real="float")
        assert inv == {k: deps[0][k] + inverse.inverse_operations(f.dof)[k] for k in own}
    # n = 3 by hand. LDL^T: 3 reciprocals, L_10 L_20 L_21 3, w_10 w_20 w_21 3, d_1 d_2 1 + 2 products and
    # subtractions, L_21's 1; forward 3 and 3; 3 scalings, backward 3 and 3; b = tau - (c + g) 6 additions
    assert inverse.forward_operations(3) == {"multiplications": 3 + 3 + 3 + 3 + 1 + 3 + 3 + 3,
                                             "additions": 3 + 1 + 3 + 3 + 6}


def test_fixed32_offers_neither_part_and_says_so_in_one_line(fresh_dir):
    f = subject_form("compute:rod3")
    text = generate(f, real="fixed32")
    assert "mass_matrix_inverse" not in text and "forward_dynamics" not in text
    with pytest.raises(PartError, match="not computed in fixed32; use --real float or double"):
        generate(f, real="fixed32", parts=("forward_dynamics",))
    bad = run_cli("build", "rod3", "--max-error", "1%", "--method", "compute", "--real", "fixed32", "-o", "x.h",
                  "--parts", "forward-dynamics")
    assert bad.exit_code == 1 and "not computed in fixed32" in bad.output and "Traceback" not in bad.output
    assert len(bad.output.strip().splitlines()) == 1


def test_python_and_eval_have_neither_part_in_fixed32_mode_and_inspect_claims_no_fixed32_bound(fresh_dir):
    """No fixed32 header has them, so Python's fixed32 mode (the header's arithmetic) does not either."""
    f = subject_form("compute:rod3")
    q = np.zeros((2, 3))
    with pytest.raises(PartError, match="not computed in fixed32"):
        f.forward_dynamics(q, q, q, mode="fixed32")
    with pytest.raises(PartError, match="not computed in fixed32"):
        f.mass_matrix_inverse(q, mode="fixed32")
    assert np.all(np.isfinite(f.mass_matrix_inverse(q, mode="float")))
    bounds = f.certified_parts("fixed32")
    assert "mass_matrix" in bounds and "mass_matrix_inverse" not in bounds and "forward_dynamics" not in bounds
    assert "forward_dynamics" in f.certified_parts("double")
    run_cli("build", "rod3", "--max-error", "1%", "--method", "compute", "-o", "r.h5", "-q", ok=True)
    bad = run_cli("eval", "r.h5", "--q", "0,0,0", "--qd", "0,0,0", "--tau", "0,0,0", "--mode", "fixed32",
                  "--quantity", "forward-dynamics")
    assert bad.exit_code != 0 and "not computed in fixed32" in bad.output and "Traceback" not in bad.output
    assert len(bad.output.strip().splitlines()) == 1


def test_without_a_positive_eigenvalue_bound_or_effort_limits_nothing_is_claimed():
    f = copy.copy(subject_form("plan"))
    f.eigenvalue_floor = None  # no derived floor: M⁻¹ and q̈ unbounded
    bounds = f.certified_parts()
    assert np.all(np.isinf(bounds["mass_matrix_inverse"])) and np.all(np.isinf(bounds["forward_dynamics"]))
    text = generate(f, name="rod3", real="float")
    row = text.split("  forward_dynamics [")[1].splitlines()[1]
    assert "not bounded (the mass matrix's eigenvalue bound is absent" in row
    from cstab.files.summary import summary

    s = summary(f)
    assert s["certified_error_parts"]["forward_dynamics"]["exact"] == [None] * 3
    g = subject_form("plan")
    free = inverse.forward_bound(g.certified_parts(), {p: g.part_magnitude(p) for p in ("mass_matrix", "gravity",
                                                                                           "coriolis")},
                                 None, None, 2.0**-53, floor=g.mass_matrix_eigenvalue_bound(), exact_floor=None,
                                 effort=[50.0, None, 50.0])
    assert np.all(np.isinf(free))


def test_the_build_check_fails_on_a_bound_that_aba_refutes(monkeypatch):
    f, r = subject_form("plan"), robot("rod3")
    dyn = Dynamics(r, threads=1)
    check_parts(f, dyn, r, 40, 45)  # the true bounds pass
    part = registry.part("forward_dynamics")
    monkeypatch.setitem(registry._PARTS, "forward_dynamics", replace(part, bound=lambda *a, **k: np.full(3, 1e-9)))
    with pytest.raises(RefutedBound, match="forward_dynamics misses row"):
        check_parts(f, dyn, r, 40, 45)


def test_eval_quantity_forward_dynamics_and_the_inverse_with_tau_and_its_refusals(tmp_path):
    from cstab.files.hdf5 import write

    f = subject_form("plan")
    path = tmp_path / "rod3.h5"
    write(f, path)
    q, qd, tau = "0.3,0.8,-0.4", "0.5,-1.0,2.0", "1.5,-2,3"
    qv, qdv, tv = (np.array([[float(x) for x in s.split(",")]]) for s in (q, qd, tau))
    out = run_cli("eval", path, "--q", q, "--qd", qd, "--tau", tau, "--quantity", "forward-dynamics", ok=True).output
    lines = out.splitlines()
    assert lines[0] == "theta1,theta2,theta3"
    assert np.array_equal(np.array([float(x) for x in lines[1].split(",")]), f.forward_dynamics(qv, qdv, tv)[0])
    data = json.loads(run_cli("eval", path, "--q", q, "--quantity", "mass_matrix_inverse", "--format", "json",
                              ok=True).output)
    assert data["quantity"] == "mass_matrix_inverse" and data["mass_matrix_inverse"] == f.mass_matrix_inverse(qv).tolist()
    for args, says in ((("--quantity", "forward-dynamics"), "--tau is missing"),
                       (("--quantity", "forward-dynamics", "--tau", "1,2"), "--tau has 2 values but the table has dof=3"),
                       (("--quantity", "forward-dynamics", "--tau", "1,x,2"), "--tau '1,x,2': not a comma-separated"),
                       (("--tau", "1,2,3"), "--tau goes with --quantity forward-dynamics"),
                       (("--quantity", "mass-matrix", "--tau", "1,2,3"), "--tau goes with --quantity forward-dynamics")):
        bad = run_cli("eval", path, "--q", q, *args)
        assert bad.exit_code == 1 and says in bad.output and "Traceback" not in bad.output, (args, bad.output)
        assert len(bad.output.strip().splitlines()) == 1
    outside = run_cli("eval", path, "--q", q, "--tau", "100,0,0", "--quantity", "forward-dynamics")
    assert outside.exit_code == 0 and "outside the joints' effort limits" in outside.output
    assert "--tau T1,...,Tn" in run_cli("eval", "--help", ok=True).output


def test_inspect_json_is_valid_and_keys_both_parts_by_mode(tmp_path):
    from cstab.files.hdf5 import write

    f = subject_form("grid")
    write(f, tmp_path / "g.h5")
    s = json.loads(run_cli("inspect", tmp_path / "g.h5", "--format", "json", ok=True).output)
    jsonschema.validate(s, json.loads((data_dir("schemas") / "inspect.schema.json").read_text()))
    for part in ("mass_matrix_inverse", "forward_dynamics"):
        assert set(s["certified_error_parts"][part]) == {"nearest", "linear", "cubic"}
        assert s["certified_error_parts"][part]["linear"] == pytest.approx(f.certified_parts("linear")[part].tolist(),
                                                                          rel=1e-12)
        assert s["operations_parts"][part] == operation_count(f, part, interp=f.modes[0], real="float")
    text = run_cli("inspect", tmp_path / "g.h5", ok=True).output
    assert "  forward_dynamics " in text and "[rad/s² or m/s², over |tau_i| <= effort_i]" in text


@pytest.mark.parametrize("kind,mode", [("compute:rod3", "float"), ("compute:rod3", "double"), ("plan", "exact")])
def test_native_evaluation_is_the_headers_function_and_the_numpy_path(tmp_path, monkeypatch, kind, mode):
    """form.forward_dynamics and form.mass_matrix_inverse through the form's own header compiled for the
    host (forms/native.py, tau in qdd's place) give what numpy gives: the same operations (a computed
    form's in its real type, bit for bit; a plan's double header to float64 rounding)."""
    from cstab.forms import native

    monkeypatch.setenv("CSTAB_NATIVE", "1")
    monkeypatch.setenv("CSTAB_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(native, "_LOADED", {})
    monkeypatch.setattr(native, "_FAILED", {})
    f, r = copy.copy(subject_form(kind)), arm(kind)  # a copy: its own compiled header, not the cached form's
    q, qd, tau = states(r, 20, 47, "float" if mode == "float" else "double")
    called, evaluate = [], native.Library.evaluate

    def spy(self, part, *args, **kwargs):
        called.append(part)
        return evaluate(self, part, *args, **kwargs)

    monkeypatch.setattr(native.Library, "evaluate", spy)
    for part, args, extra in (("forward_dynamics", (q, qd), {"tau": tau}), ("mass_matrix_inverse", (q, None), {})):
        called.clear()
        got = f.part(part, *args, mode, **extra)
        assert called == [part]  # one call of the header's own function, not of its dependencies
        python = f.part(part, *args, mode, native=False, **extra)
        if kind.startswith("compute"):
            assert np.array_equal(got, python), part
        else:
            assert np.abs(got - python).max() <= 1e-12 * np.abs(python).max(), part


def test_the_form_plant_steps_the_arm_as_aba_does_within_the_forward_dynamics_bound():
    """simulate --plant's step: the form's forward dynamics in place of aba, at states in the box the bound
    covers (torques within the effort limits), within the certified q̈ bound of aba's."""
    from cstab.analysis.simulate import closed_loop as sim

    f, r = subject_form("plan"), robot("rod3")
    plant = sim.make_plant(r)
    ours = sim.form_plant(plant, f, r, 0.0)
    q, qd, tau = states(r, 10, 48)
    bound = f.certified_parts()["forward_dynamics"]
    h = 1e-3  # one RK4 substep: the velocity change is h times a mean of four accelerations
    data = plant.model.createData()
    for x, v, t in zip(q, qd, tau):
        (_, v1), (_, v2) = (sim.step(r, p, data, x, v, t, h, 1) for p in (plant, ours))
        assert np.all(np.abs(v2 - v1) <= h * (bound + 1e-6 * (1 + np.abs(v).max())))
    with pytest.raises(Exception, match="--plant: the form plays the arm without a load"):
        sim.form_plant(plant, f, r, 1.0)


def test_simulate_plant_runs_each_controller_on_the_form_beside_aba(fresh_dir):
    from cstab.files.hdf5 import write

    write(subject_form("plan"), fresh_dir / "rod3.h5")
    t = np.linspace(0, 0.1, 101)  # 100 control periods of 1 ms, one RK4 step each: seconds, not minutes
    q = np.stack([0.1 * np.sin(2 * np.pi * t), 0.3 * np.sin(np.pi * t), -0.2 * t], axis=1)
    np.savetxt("traj.csv", np.hstack([t[:, None], q]), delimiter=",")
    args = ["simulate", "rod3", "--table", "rod3.h5", "--trajectory", "traj.csv", "--controllers", "inverse",
            "--substeps", "1"]
    data = json.loads(run_cli(*args, "--plant", "rod3.h5", "--format", "json", "-q", ok=True).stdout)
    assert list(data) == ["setup", "inverse", "inverse@plant"] and data["setup"]["plant"] == "rod3.h5"
    gap = data["setup"]["plant_deviation"]["inverse@plant"]
    assert len(gap) == 3 and 0 < max(gap) < 1e-3  # the form's motion is Pinocchio's, to its M, c, g errors
    assert not data["inverse@plant"]["diverged"]
    assert max(data["inverse@plant"]["max"]) < 2 * max(data["inverse"]["max"]) + 1e-6
    text = run_cli(*args, "--plant", "rod3.h5", "-q", ok=True).output
    assert "inverse@plant" in text and "max |q - q on aba| over the run:" in text and "(measured)" in text
    bad = run_cli(*args, "--plant", "rod3.h5", "--load", "1")
    assert bad.exit_code == 1 and "--plant: the form plays the arm without a load" in bad.output
    assert len(bad.output.strip().splitlines()) == 1
    other = run_cli("simulate", "rod1", "--trajectory", "traj.csv", "--plant", "rod3.h5")
    assert other.exit_code == 1 and "--plant rod3.h5 was built for rod3" in other.output


@functools.cache
def loaded_subject(kind: str):
    """rod3 carrying up to 2 kg within 5 cm of link3: a computed form, and a plan (ten point-mass plans)."""
    from cstab.forms.computed.compile import compile_computation
    from cstab.forms.plan.compile import compile_plan
    from cstab.model.payload import payload_spec
    from cstab.reduce.target import Target

    r = robot("rod3")
    loaded = replace(r, payload=payload_spec(r, "link3", 2.0, 0.05))
    return (compile_computation if kind == "compute" else compile_plan)(loaded, Target.parse("1%"))


LOADED_MAIN = MAIN.replace("PREFIX_forward_dynamics(q, qd, tau, qdd);", "PREFIX_forward_dynamics_loaded(q, qd, tau, &load, qdd);"
                           ).replace("PREFIX_mass_matrix_inverse(q, Minv);", "PREFIX_mass_matrix_inverse_loaded(q, &load, Minv);"
                                     ).replace("    int i;\n", "    int i;\n    PREFIX_payload load = {1.5, {0.01, -0.02, 0.03}, "
                                               "{0.002, 0.0, 0.002, 0.0, 0.0, 0.002}};\n")


@pytest.mark.parametrize("kind,real", [("compute", "double"), ("compute", "float"), ("plan", "double"), ("plan", "float")])
def test_the_loaded_functions_compute_what_python_computes_within_their_bound_of_pinocchio_where_derived(tmp_path, kind,
                                                                                                         real):
    """_loaded variants (build --payload), from the header's loaded M, g and c, compiled and run (C99): the
    numbers Python's form.forward_dynamics(..., payload=) gives (to the real type's rounding) and, for a
    plan, within the header's loaded bound (a physical load) of aba's and computeMinverse's with the load
    attached; a computed form built with --payload has no eigenvalue bound (floor.robot_floor), and its
    header says they are not bounded."""
    from cstab.cgen import header_loaded
    from cstab.model.payload import Payload, attached

    f, r = loaded_subject(kind), robot("rod3")
    header = generate(f, name="arm", real=real)
    assert "void cstab_arm_forward_dynamics_loaded(const cstab_arm_real q[], const cstab_arm_real qd[]," in header
    assert "#define CSTAB_ARM_HAS_MASS_MATRIX_INVERSE_LOADED 1" in header
    load = Payload(1.5, (0.01, -0.02, 0.03), (0.002, 0.0, 0.002, 0.0, 0.0, 0.002))
    assert f.payload_in_range(load)
    q, qd, tau = states(r, 15, 49, real)
    text = "\n".join(" ".join(repr(float(x)) for x in row) for row in np.hstack([q, qd, tau])) + "\n"
    exe = compile_program(tmp_path, header, "cstab_arm", LOADED_MAIN.replace("PREFIX", "cstab_arm").replace("DOF", "3"))
    done = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True, timeout=60)
    out = np.array([[float(x) for x in line.split()] for line in done.stdout.splitlines()])
    c_fd, c_inv = out[:, :3], out[:, 3:].reshape(-1, 3, 3)
    mode = real if kind == "compute" else "exact"
    py_fd, py_inv = f.forward_dynamics(q, qd, tau, mode, payload=load), f.mass_matrix_inverse(q, mode, payload=load)
    if kind == "compute":  # the header's operations in its real type: the same numbers
        assert np.array_equal(c_fd, py_fd) and np.array_equal(c_inv, py_inv)
        assert np.all(np.isinf(f.certified_loaded(real)["forward_dynamics"]))
        assert "forward_dynamics_loaded: not bounded (the mass matrix's eigenvalue bound is absent" in header
        return
    bounds = header_loaded(f, interp="exact", real=real)
    row = header.split(" *   forward_dynamics_loaded: ")[1].splitlines()[0]
    assert row.endswith("(a physical load)") and np.all(np.isfinite(bounds["forward_dynamics"]))
    truth = replace(r, model=attached(r, f.payload, load))
    want_fd, want_inv = inverse.forward_reference(truth, q, qd, tau), inverse.inverse_reference(truth, q)
    for part, c, py, want in (("forward_dynamics", c_fd, py_fd, want_fd), ("mass_matrix_inverse", c_inv, py_inv, want_inv)):
        assert within(row_error(part, c, want).max(axis=0), bounds[part], np.abs(want).max()), part
        assert within(row_error(part, py, want).max(axis=0), f.certified_loaded(mode)[part], np.abs(want).max()), part
    counts = operation_count(f, "forward_dynamics_loaded", interp="exact", real="float")
    deps = [operation_count(f, d + "_loaded", interp="exact", real="float") for d in ("mass_matrix", "gravity", "coriolis")]
    assert counts["multiplications"] == sum(d["multiplications"] for d in deps) + inverse.forward_operations(3)["multiplications"]

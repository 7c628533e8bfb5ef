"""The model's parts (gravity, mass matrix, Coriolis vector and Christoffel matrix) of every form,
in Python and in C, against Pinocchio: computeGeneralizedGravity, crba (symmetrised), rnea(q, qd, 0)
minus gravity, and computeCoriolisMatrix (C + C^T and C qd), within each part's certified bound."""

from __future__ import annotations

import functools
import json

import numpy as np
import pinocchio as pin
import pytest
from cbuild import compile_harness, run_parts_harness
from conftest import adversarial_states, eval_values, robot, run_cli, table
from test_compute import computed, subject

from cstab.cgen import generate, header_rounding
from cstab.forms.parts import BUILTIN, primitive
from cstab.forms.plan.compile import compile_plan
from cstab.model.dynamics import Dynamics
from cstab.reduce.target import Target

PARTS = tuple(p for p in BUILTIN if p in primitive())  # the derived ones: tests/test_forward_dynamics.py

# The worker that runs test_compute.py runs this module (pytest-xdist --dist loadgroup): its forms, and the computed
# forms it shares with test_compute.computed (the chain and UR5 at 1%), are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("compute")

SLACK = 1e-11  # relative to the part's peak: Pinocchio's own rounding and cstab's float64 evaluation


@functools.cache
def form(kind: str):
    """Forms no other module builds the same way: a rod3 grid, a rod3 plan, computed forms of
    a seeded random chain and of two arms."""
    if kind == "grid":
        return table("rod3", ("8",), "0.1%")
    if kind == "plan":
        return compile_plan(robot("rod3"), Target.parse("1%"))
    return computed(kind.split(":")[1], "1%")


def arm(kind: str):
    return robot("rod3") if kind in ("grid", "plan") else subject(kind.split(":")[1])


def truth(r, q, qd):
    """Part -> Pinocchio's value at each state, and dM/dt = C_p + C_p^T of Pinocchio's Coriolis matrix."""
    model, data = r.model, r.model.createData()
    out = {p: [] for p in ("gravity", "mass_matrix", "coriolis", "mdot")}
    for x, v in zip(r.configuration(q).T, qd):
        g = pin.computeGeneralizedGravity(model, data, x).copy()
        m = pin.crba(model, data, x).copy()
        out["gravity"].append(g)
        out["mass_matrix"].append(np.triu(m) + np.triu(m, 1).T)
        out["coriolis"].append(pin.nonLinearEffects(model, data, x, v) - g)
        c = pin.computeCoriolisMatrix(model, data, x, v).copy()
        out["mdot"].append(c + c.T)
    return {k: np.array(v) for k, v in out.items()}


def christoffel(r, q, qd):
    """The Christoffel matrix from rnea's exact coefficients (Gamma_ijk = C_ijk / 2, Gamma_ijj = C_ijj)."""
    dyn = Dynamics(r)
    return dyn.coefficients.coriolis_matrix(dyn.evaluate(q), dyn.coefficients.ids, qd)


def row_error(part: str, got, want):
    """Per state and row, the part's measure: |error| for vectors, sum_j |error_ij| for matrices."""
    err = np.abs(got - want)
    return err.sum(axis=2) if part.endswith("matrix") else err


KINDS = [("grid", "nearest"), ("grid", "linear"), ("grid", "cubic"), ("plan", "exact"),
         ("compute:chain", "double"), ("compute:chain", "float"), ("compute:ur5", "double"), ("compute:panda", "float")]


@pytest.mark.parametrize("kind,mode", KINDS)
def test_every_part_is_within_its_certified_bound_of_pinocchio_at_seeded_and_corner_states(kind, mode):
    f, r = form(kind), arm(kind)
    q, qd, _ = adversarial_states(r, 40, 11)
    want = truth(r, q, qd)
    want["coriolis_matrix"] = christoffel(r, q, qd)
    bound = f.certified_parts(mode)
    assert bound is not None and set(bound) == set(BUILTIN)
    for part in PARTS[1:]:
        got = f.part(part, q, qd if part.startswith("coriolis") else None, mode)
        err = row_error(part, got, want[part]).max(axis=0)
        slack = SLACK * (1 + np.abs(want[part]).max())
        assert np.all(err <= bound[part] + slack), (part, err, bound[part])


@pytest.mark.parametrize("kind,mode", KINDS)
def test_the_coriolis_matrix_gives_the_coriolis_vector_and_the_mass_matrix_rate(kind, mode):
    """C qd = c, and C + C^T = dM/dt (as Pinocchio's Coriolis matrix has it), within the bounds."""
    f, r = form(kind), arm(kind)
    q, qd, _ = adversarial_states(r, 30, 12)
    want = truth(r, q, qd)
    cmat, cvec = f.coriolis_matrix(q, qd, mode), f.coriolis(q, qd, mode)
    bound = f.certified_parts(mode)
    peak = 1 + np.abs(want["coriolis"]).max()
    speed = np.abs(qd).max()
    assert np.all(np.abs(np.einsum("nij,nj->ni", cmat, qd) - cvec).max(axis=0)
                  <= speed * bound["coriolis_matrix"] + bound["coriolis"] + SLACK * peak)
    sym = np.abs(cmat + np.swapaxes(cmat, 1, 2) - want["mdot"]).sum(axis=2).max(axis=0)
    columns = bound["coriolis_matrix"].sum()  # sum_j |dC_ji| is at most the sum of every row's bound
    assert np.all(sym <= bound["coriolis_matrix"] + columns + SLACK * (1 + np.abs(want["mdot"]).max()))


@pytest.mark.parametrize("kind,mode", KINDS)
def test_the_torque_is_the_sum_of_the_parts_and_the_mass_matrix_is_positive_definite(kind, mode):
    f, r = form(kind), arm(kind)
    q, qd, qdd = adversarial_states(r, 30, 13)
    parts = np.einsum("nij,nj->ni", f.mass_matrix(q, mode), qdd) + f.coriolis(q, qd, mode) + f.gravity(q, mode)
    b = f.certified_parts(mode)
    acc = np.array([j.acceleration for j in r.joints]).max()
    allowed = b["torque"] + b["gravity"] + acc * b["mass_matrix"] + b["coriolis"]
    assert np.all(np.abs(f.torque(q, qd, qdd, mode) - parts).max(axis=0)
                  <= allowed + SLACK * (1 + np.abs(parts).max()))
    m = f.mass_matrix(q, mode)
    assert np.array_equal(m, np.swapaxes(m, 1, 2))
    assert np.linalg.eigvalsh(m).min() > 0


CASES = [("grid", interp, real) for interp in ("nearest", "linear", "cubic") for real in ("float", "double")]
CASES += [(kind, "exact", real) for kind in ("plan", "compute:chain") for real in ("float", "double")]


@pytest.mark.parametrize("lang", ["c", "c++"])
@pytest.mark.parametrize("kind,interp,real", CASES)
def test_each_part_of_the_header_computes_what_python_computes(tmp_path, kind, interp, real, lang):
    """Every part of the C header, compiled as strict C99 and as C++17 with -Werror, against the
    form in Python, within the certified bound of what the header's own rounding adds."""
    f, r = form(kind), arm(kind)
    name = "rod3" if kind in ("grid", "plan") else "chain"
    header = generate(f, name=name, real=real, interp=interp if kind == "grid" else "linear")
    exe = compile_harness(tmp_path, header, f"cstab_{name}", r.dof, lang, PARTS)
    q, qd, qdd = adversarial_states(r, 25, 14)
    kind32 = np.float32 if real == "float" else np.float64
    q, qd, qdd = (x.astype(kind32).astype(np.float64) for x in (q, qd, qdd))
    out = run_parts_harness(exe, q, qd, qdd)
    mode = interp if kind == "grid" else (real if kind.startswith("compute") else None)
    for part in PARTS:
        want = f.torque(q, qd, qdd, mode) if part == "torque" else f.part(part, q, qd, mode)
        if kind.startswith("compute"):  # Python evaluates in `real` as the header does: the same operations
            allowed = 2 * f.certified_parts(real)[part] if real == "float" else 1e-12 * (1 + np.abs(want).max())
        else:
            allowed = header_rounding(f, part, interp=interp, real=real) + 1e-12 * (1 + np.abs(want).max())
        assert np.all(row_error(part, out[part], want).max(axis=0) <= allowed), part


def test_a_gravity_only_header_holds_gravity_alone_and_computes_the_same(tmp_path):
    f, r = form("compute:chain"), arm("compute:chain")
    full, only = (generate(f, name="chain", real="double", parts=p) for p in (PARTS, ("gravity",)))
    assert "cstab_chain_torque(" not in only and "cstab_chain_mass_matrix(" not in only
    assert "void cstab_chain_gravity(" in only and "CSTAB_CHAIN_HAS_GRAVITY 1" in only and len(only) < len(full) / 3
    q, qd, qdd = adversarial_states(r, 10, 15)
    a = run_parts_harness(compile_harness(tmp_path / "full", full, "cstab_chain", r.dof, parts=PARTS), q, qd, qdd)
    b = run_parts_harness(compile_harness(tmp_path / "only", only, "cstab_chain", r.dof, parts=("gravity",)),
                          q, qd, qdd, ("gravity",))
    assert np.array_equal(a["gravity"], b["gravity"]) and set(b) == {"gravity", "in_range", "state_in_range"}


def test_the_header_comment_prints_each_parts_certified_bound():
    f = form("plan")
    text = generate(f, real="float")
    for part in PARTS[1:]:
        assert f"  {part} [" in text
    assert "parts:        certified per row" in text


def test_eval_quantity_prints_each_part_as_the_library_computes_it(tmp_path):
    from cstab.files.hdf5 import write

    f = form("plan")
    write(f, tmp_path / "rod3.h5")
    q, qd = "0.3,0.8,-0.4", "0.5,-1.0,2.0"
    qv, qdv = np.array([[0.3, 0.8, -0.4]]), np.array([[0.5, -1.0, 2.0]])
    for quantity, want in (("gravity", f.gravity(qv)), ("mass-matrix", f.mass_matrix(qv)),
                           ("coriolis", f.coriolis(qv, qdv)), ("coriolis-matrix", f.coriolis_matrix(qv, qdv))):
        out = run_cli("eval", tmp_path / "rod3.h5", "--q", q, "--qd", qd, "--quantity", quantity, ok=True).output
        assert np.array_equal(eval_values(out)[0], want.reshape(-1))
        data = json.loads(run_cli("eval", tmp_path / "rod3.h5", "--q", q, "--qd", qd, "--quantity", quantity,
                                  "--format", "json", ok=True).output)
        key = quantity.replace("-", "_")
        assert data["quantity"] == key and np.array_equal(np.array(data[key]), want)


def test_build_parts_choose_the_headers_functions_and_refuse_what_they_cannot(fresh_dir):
    run_cli("build", "rod3", "--max-error", "1%", "-o", "g.h", "--parts", "gravity,mass-matrix", ok=True)
    text = (fresh_dir / "g.h").read_text()
    assert "void cstab_rod3_gravity(" in text and "void cstab_rod3_mass_matrix(" in text
    assert "cstab_rod3_torque(" not in text and "cstab_rod3_coriolis(" not in text
    bad = run_cli("build", "rod3", "--max-error", "1%", "-o", "x.h", "--parts", "gravity,inertia")
    assert bad.exit_code == 2 and "give a comma-separated list of torque" in bad.output
    hdf5 = run_cli("build", "rod3", "-o", "x.h5", "--parts", "gravity")
    assert hdf5.exit_code == 1 and "HDF5 file holds every part" in hdf5.output and "Traceback" not in hdf5.output


def test_inspect_json_keys_each_parts_bound_by_mode_and_counts_its_operations(tmp_path):
    from cstab.files.hdf5 import write
    from cstab.files.summary import summary

    t = form("grid")
    write(t, tmp_path / "g.h5")
    s = json.loads(run_cli("inspect", tmp_path / "g.h5", "--format", "json", ok=True).output)
    assert set(s["certified_error_parts"]) == set(BUILTIN)
    assert set(s["certified_error_parts"]["gravity"]) == {"nearest", "linear", "cubic"}
    assert s["certified_error_parts"]["torque"]["linear"] == pytest.approx(t.certified["linear"].tolist(), rel=1e-12)
    assert s["operations_parts"]["gravity"]["multiplications"] < s["operations_parts"]["torque"]["multiplications"]
    c = summary(form("compute:chain"))
    assert set(c["certified_error_parts"]["mass_matrix"]) == {"double", "float", "fixed32"}
    text = run_cli("inspect", tmp_path / "g.h5", ok=True).output
    assert "parts    operations per call" in text and "mass_matrix" in text


@pytest.mark.parametrize("name", ["ur5", "panda", "chain"])
def test_the_default_header_at_one_percent_has_every_part_within_the_target(name):
    """`cstab build ARM --max-error 1%`'s form: every part's certified bound in float (the default
    header's real type) within the 1% target (the mass matrix: sum_j |dM_ij| times the largest
    acceleration bound), and the parts as measured against Pinocchio within those bounds. (Panda's
    default is its computed form, its plan being 23,000 terms: compiled here directly, in a second.)"""
    from cstab.forms.choose import choose

    r = subject(name)
    chosen = computed("panda", "1%") if name == "panda" else choose(r, Target.parse("1%"), None, "auto", "float")[0]
    mode = "float" if chosen.kind == "compute" else None
    bounds = chosen.certified_parts(mode)
    if chosen.kind != "compute":
        bounds = {p: b + header_rounding(chosen, p, interp="exact", real="float") for p, b in bounds.items()}
    target = chosen.tolerance
    acc = max(j.acceleration for j in r.joints)
    assert np.all(bounds["gravity"] <= target) and np.all(bounds["coriolis"] <= target)
    assert np.all(bounds["mass_matrix"] * acc <= target) and np.all(bounds["torque"] <= target)
    q, qd, _ = adversarial_states(r, 20, 16)
    want = truth(r, q, qd)
    for part in ("gravity", "mass_matrix", "coriolis"):
        got = chosen.part(part, q, qd if part == "coriolis" else None, mode)
        assert np.all(row_error(part, got, want[part]).max(axis=0) <= bounds[part] + SLACK * (1 + np.abs(want[part]).max()))

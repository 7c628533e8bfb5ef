"""Native evaluation (forms/native.py): a form's own header compiled for the host and called through
ctypes gives the header's numbers bit for bit (against the test harness's build of the same header),
the numpy path's within float64 rounding, falls back to numpy without a compiler or with
CSTAB_NATIVE=0, reuses its cached object and compiles a corrupt one again. Every cache here is
a temporary directory."""

from __future__ import annotations

import os
import pickle

import numpy as np
import pytest
from cbuild import compile_harness, run_parts_harness
from conftest import adversarial_states, eval_values, robot, run_cli
from test_compute import computed
from test_parts import form as small_form

from cstab.cgen import generate
from cstab.forms import native
from cstab.forms.computed.fixed import fixed_plan, formats, to_fixed
from cstab.forms.grid.c import native_header
from cstab.forms.parts import BUILTIN, primitive

PARTS = tuple(p for p in BUILTIN if p in primitive())  # the derived ones: tests/test_forward_dynamics.py


@pytest.fixture
def on(tmp_path, monkeypatch):
    """Native evaluation on (conftest turns it off for every other test), cached in tmp_path."""
    monkeypatch.setenv("CSTAB_NATIVE", "1")
    monkeypatch.setenv("CSTAB_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(native, "_LOADED", {})
    monkeypatch.setattr(native, "_FAILED", {})
    return tmp_path / "cache" / "native"


def fresh(form):
    """The form without the libraries it holds: a form read again, in another process."""
    native._BY_FORM.pop(id(form), None)
    return form


def evaluate(form, part: str, q, qd, qdd, mode: str, native_: bool = True) -> np.ndarray:
    if part == "torque":
        return form.torque(q, qd, qdd, mode, native=native_)
    return form.part(part, q, qd, mode, native=native_)


def compiles(monkeypatch) -> list:
    """The objects compiled from now on (compile_object spied)."""
    done, real = [], native.compile_object
    monkeypatch.setattr(native, "compile_object", lambda text, path, cc: (done.append(path), real(text, path, cc)))
    return done


@pytest.mark.parametrize("real", ["double", "float", "fixed32"])
def test_native_computed_form_is_the_compiled_header_and_the_numpy_path_bit_for_bit(on, tmp_path, real):
    form, r = fresh(computed("rod3")), robot("rod3")
    q, qd, qdd = adversarial_states(r, 60, seed=17)
    if real == "fixed32":  # the harness reads the header's integers; native converts with the header's macros
        fmt = formats(form)
        ints = to_fixed(q, fmt.q), to_fixed(qd, fmt.qd), to_fixed(qdd, fmt.qdd)
        q, qd, qdd = (x / 2.0**k for x, k in zip(ints, (fmt.q, fmt.qd, fmt.qdd)))  # exactly representable
    else:
        t = np.float32 if real == "float" else np.float64
        q, qd, qdd = (x.astype(t).astype(np.float64) for x in (q, qd, qdd))
        ints = q, qd, qdd
    header = generate(form, name="rod3", real=real)
    exe = compile_harness(tmp_path / "harness", header, "cstab_rod3", r.dof, parts=PARTS)
    c = run_parts_harness(exe, *ints, PARTS)
    for part in PARTS:
        got = evaluate(form, part, q, qd, qdd, real)
        want = c[part] * 2.0 ** -fixed_plan(form, part).out_frac if real == "fixed32" else c[part]
        assert np.array_equal(got, want), part
        assert np.array_equal(got, evaluate(form, part, q, qd, qdd, real, False)), part
    assert len(list(on.glob("*.so"))) == 1  # every part of the mode in one object


@pytest.mark.parametrize("kind, mode", [("grid", "linear"), ("plan", "exact")])
def test_native_grid_and_plan_are_the_double_header_and_the_numpy_path_to_rounding(on, tmp_path, kind, mode):
    form, r = fresh(small_form(kind)), robot("rod3")
    q, qd, qdd = adversarial_states(r, 60, seed=23)
    header = generate(form, name="rod3", real="double", interp=mode if kind == "grid" else "linear")
    c = run_parts_harness(compile_harness(tmp_path / "harness", header, "cstab_rod3", r.dof, parts=PARTS), q, qd, qdd)
    for part in PARTS:
        got = evaluate(form, part, q, qd, qdd, mode)
        assert np.array_equal(got, c[part]), part
        python = evaluate(form, part, q, qd, qdd, mode, False)
        assert np.abs(got - python).max() <= 1e-12 * np.abs(python).max() + 1e-15, part


def test_without_a_compiler_with_cstab_native_0_or_too_large_forms_evaluate_in_numpy(on, tmp_path, monkeypatch):
    form, r = fresh(small_form("plan")), robot("rod3")
    q, qd, qdd = adversarial_states(r, 20, seed=3)
    python = form.torque(q, qd, qdd, native=False)
    path = os.environ["PATH"]
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))  # no cc, no gcc
    assert native.compiler() is None
    assert np.array_equal(form.torque(q, qd, qdd), python)
    monkeypatch.setenv("PATH", path)
    monkeypatch.setenv("CSTAB_NATIVE", "0")
    assert native.compiler() is not None and np.array_equal(form.torque(q, qd, qdd), python)
    monkeypatch.setenv("CSTAB_NATIVE", "1")
    monkeypatch.setattr(native, "MAX_NUMBERS", form.stored_numbers - 1)  # too large to compile in seconds
    assert np.array_equal(form.torque(q, qd, qdd), python)
    assert not on.exists()  # nothing compiled


def test_a_cached_object_is_loaded_again_not_compiled(on, monkeypatch):
    form, r = fresh(small_form("plan")), robot("rod3")
    q, qd, _ = adversarial_states(r, 20, seed=5)
    done = compiles(monkeypatch)
    first = form.gravity(q)
    assert len(done) == 1 and done[0].exists()
    stamp = done[0].stat().st_mtime_ns
    monkeypatch.setattr(native, "_LOADED", {})  # as another process: only the file is left
    assert np.array_equal(fresh(form).gravity(q), first)
    assert np.abs(form.coriolis(q, qd) - form.coriolis(q, qd, native=False)).max() <= 1e-12  # the same object
    assert len(done) == 1 and done[0].stat().st_mtime_ns == stamp
    assert np.array_equal(pickle.loads(pickle.dumps(form)).gravity(q), first)  # the library is beside the form


def test_a_corrupt_cached_object_is_compiled_again(on, monkeypatch):
    form, r = fresh(small_form("grid")), robot("rod3")
    target = native_header(form, "linear")
    _, digest = native.prepared(form, target, native.compiler())
    path = on / f"{digest}.so"
    path.parent.mkdir(parents=True)
    path.write_bytes(b"\x7fELF not an object" * 40)  # a half-written or damaged file
    done = compiles(monkeypatch)
    q, qd, qdd = adversarial_states(r, 20, seed=6)
    assert np.array_equal(form.torque(q, qd, qdd), native.library(form, target).evaluate("torque", q, qd, qdd))
    assert done == [path] and path.read_bytes()[:4] == b"\x7fELF" and b"not an object" not in path.read_bytes()
    assert np.abs(form.torque(q, qd, qdd) - form.torque(q, qd, qdd, native=False)).max() <= 1e-12


def test_the_builds_own_checks_never_compile(on, monkeypatch):
    """verify.py checks bounds in numpy alike with and without a compiler."""
    from cstab.forms.verify import check_against_rnea, check_parts
    from cstab.model.dynamics import Dynamics

    form, r = fresh(computed("rod3")), robot("rod3")
    monkeypatch.setattr(native, "library", lambda *args: pytest.fail("a check evaluated natively"))
    check_against_rnea(form, Dynamics(r), r, form.certified_error("float"), {"seeded": 1}, 50, "float")
    check_parts(form, Dynamics(r), r, 50, 2, "fixed32")


def test_cstab_eval_evaluates_natively(on, fresh_dir):
    from cstab.files.hdf5 import write

    form = computed("rod3")
    write(form, fresh_dir / "r.h5")
    out = run_cli("eval", "r.h5", "--q", "0.3,0.8,-0.4", "--qd", "0.5,-1,2", "--mode", "float", ok=True).output
    assert len(list(on.glob("*.so"))) == 1
    want = form.torque(np.array([0.3, 0.8, -0.4]), np.array([0.5, -1, 2]), None, "float", native=False)
    assert np.array_equal(eval_values(out)[0], want)


def test_native_loaded_parts_are_the_headers_loaded_functions(on, tmp_path):
    """A plan built with --payload: each part's _loaded function, the load as the header's struct."""
    from test_payload import stored_form

    from cstab.model.payload import sample_payloads

    form, r = fresh(stored_form("plan")), robot("rod3")
    load = sample_payloads(form.payload, 2, 50)[1]
    q, qd, qdd = adversarial_states(r, 30, seed=29)
    exe = compile_harness(tmp_path / "harness", generate(form, name="rod3", real="double"), "cstab_rod3", r.dof,
                          parts=PARTS, loaded=True)
    c = run_parts_harness(exe, q, qd, qdd, PARTS, load=load.vector)
    for part in PARTS:
        got = (form.torque(q, qd, qdd, payload=load) if part == "torque" else form.part(part, q, qd, payload=load))
        assert np.array_equal(got, c[part]), part
        python = (form.torque(q, qd, qdd, payload=load, native=False) if part == "torque" else
                  form.part(part, q, qd, payload=load, native=False))
        assert np.abs(got - python).max() <= 1e-12 * np.abs(python).max(), part

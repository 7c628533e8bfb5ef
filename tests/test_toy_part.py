"""A part cstab does not know (tests/toy_part.py: the kinetic energy ½ qdᵀ M qd, registered on import)
in every form's C (compiled as C99 and C++ and run), Python, `eval --quantity`, `inspect` and
bound, against Pinocchio's computeKineticEnergy at seeded states; no cstab module edited."""

from __future__ import annotations

import importlib
import json
import subprocess

import numpy as np
import pytest
from cbuild import compile_program
from conftest import adversarial_states, robot, run_cli
from test_compute import computed
from test_parts import form as cached_form

from cstab.cgen import generate, header_parts, operation_count
from cstab.errors import PartError, UnknownPart
from cstab.forms import parts as registry

NAME = "kinetic_energy"
SLACK = 1e-11  # relative to the peak energy: Pinocchio's own rounding and float64 evaluation


@pytest.fixture(scope="module", autouse=True)
def toy():
    """The toy part registered (by importing tests/toy_part.py) for this module's tests, and withdrawn
    after them, so that the other tests see cstab's own parts (the goldens)."""
    module = importlib.import_module("toy_part")
    if NAME not in registry.names():  # imported before and withdrawn since
        registry.register_part(module.KINETIC_ENERGY)
    yield module.KINETIC_ENERGY
    registry.unregister_part(NAME)


def subject(kind: str):
    """rod3 as a grid, a plan and a computed form (cached: tests/test_parts.py, tests/test_compute.py)."""
    return computed("rod3", "1%") if kind == "compute" else cached_form(kind)


def states(count: int, seed: int):
    """Seeded and corner states of rod3, as float32 numbers (a float header's inputs, exactly)."""
    q, qd, _ = adversarial_states(robot("rod3"), count, seed)
    return q.astype(np.float32).astype(np.float64), qd.astype(np.float32).astype(np.float64)


def test_the_toy_part_registered_on_import_is_one_of_the_parts(toy):
    assert registry.names()[-1] == NAME and registry.derived()[-1] == NAME and NAME not in registry.BUILTIN
    assert registry.part("kinetic-energy") is toy and toy.quantity == "kinetic-energy" and not toy.loadable
    with pytest.raises(UnknownPart, match="did you mean kinetic_energy"):
        registry.part("kinetic_enrgy")


MODES = [("grid", "linear"), ("grid", "cubic"), ("plan", "exact"), ("compute", "double"), ("compute", "float")]


@pytest.mark.parametrize("kind,mode", MODES)
def test_the_toy_part_in_python_is_within_its_certified_bound_of_pinocchio(toy, kind, mode):
    f, r = subject(kind), robot("rod3")
    q, qd = states(40, 21)
    got = f.kinetic_energy(q, qd, mode)  # the part's Python method, as form.part(NAME, q, qd, mode)
    truth = toy.reference(r, q, qd)
    bound = f.certified_parts(mode)[NAME]
    assert got.shape == truth.shape == (len(q), 1) and bound.shape == (1,)
    assert 0 < bound[0] < np.abs(truth).max()  # a bound that says something
    assert np.array_equal(got, f.part(NAME, q, qd, mode))
    assert np.abs(got - truth).max() <= bound[0] + SLACK * (1 + np.abs(truth).max())
    half = 0.5 * np.einsum("ni,nij,nj->n", qd, f.mass_matrix(q, mode), qd)  # ½ qdᵀ M qd of the form's own M
    assert np.allclose(got[:, 0], half, rtol=1e-5 if mode == "float" else 1e-13, atol=0)


MAIN = """#include "table.h"
#include <stdio.h>

int main(void)
{
    double x[2 * DOF];
    PREFIX_real q[DOF], qd[DOF], t[1];
    int i;
    for (;;) {
        for (i = 0; i < 2 * DOF; ++i)
            if (scanf("%lf", &x[i]) != 1)
                return 0;
        for (i = 0; i < DOF; ++i) {
            q[i] = (PREFIX_real)x[i];
            qd[i] = (PREFIX_real)x[DOF + i];
        }
        PREFIX_kinetic_energy(q, qd, t);
        printf("%.17g\\n", (double)t[0]);
    }
}
"""


@pytest.mark.parametrize("kind,interp,real", [("grid", "linear", "float"), ("plan", "exact", "float"),
                                              ("compute", "exact", "float"), ("compute", "exact", "double")])
def test_the_toy_part_in_every_forms_c_compiled_and_run_is_within_the_headers_bound(tmp_path, toy, kind, interp,
                                                                                   real):
    f, r = subject(kind), robot("rod3")
    header = generate(f, name="rod3", real=real, interp=interp if kind == "grid" else "linear")
    assert "void cstab_rod3_kinetic_energy(const cstab_rod3_real q[], const cstab_rod3_real qd[]," in header
    assert "#define CSTAB_ROD3_HAS_KINETIC_ENERGY 1" in header and f"  {NAME} [J]:" in header
    bound = header_parts(f, interp=interp, real=real)[NAME]
    assert f"    {NAME} " in header.split(f"  {NAME} [J]:")[1].splitlines()[1]  # its row's bound in the comment
    q, qd = states(25, 22)
    text = "\n".join(" ".join(repr(float(x)) for x in row) for row in np.hstack([q, qd])) + "\n"
    truth = toy.reference(r, q, qd)[:, 0]
    mode = real if kind == "compute" else interp
    python = f.kinetic_energy(q, qd, mode)[:, 0]
    main = MAIN.replace("PREFIX", "cstab_rod3").replace("DOF", str(r.dof))
    for lang in ("c", "c++"):
        exe = compile_program(tmp_path / lang, header, "cstab_rod3", main, lang)
        done = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True, timeout=60)
        c = np.array([float(line) for line in done.stdout.split()])
        assert len(c) == len(q)
        assert np.abs(c - truth).max() <= bound[0] + SLACK * (1 + np.abs(truth).max()), lang
        if kind == "compute":  # Python computes as the header does: the same operations, in its real type
            assert np.array_equal(c, python), lang
        else:
            assert np.abs(c - python).max() <= bound[0] + f.certified_parts(mode)[NAME][0]


def test_the_toy_part_counts_its_operations_on_top_of_the_mass_matrix(toy):
    f = subject("plan")
    mm, ke = (operation_count(f, p, interp="exact", real="float") for p in ("mass_matrix", NAME))
    n = f.dof
    assert ke == {"multiplications": mm["multiplications"] + n * n + n + 1, "additions": mm["additions"] + n * n + n}


def test_eval_quantity_and_inspect_show_the_toy_part_and_its_bound(tmp_path, toy):
    from cstab.files.hdf5 import write

    f = subject("plan")
    write(f, tmp_path / "rod3.h5")
    qv, qdv = np.array([[0.3, 0.8, -0.4]]), np.array([[0.5, -1.0, 2.0]])
    want = f.kinetic_energy(qv, qdv)
    for spelling in ("kinetic-energy", NAME):
        out = run_cli("eval", tmp_path / "rod3.h5", "--q", "0.3,0.8,-0.4", "--qd", "0.5,-1.0,2.0", "--quantity",
                      spelling, ok=True).output.splitlines()
        assert out[0] == NAME and float(out[1]) == want[0, 0]
    data = json.loads(run_cli("eval", tmp_path / "rod3.h5", "--q", "0.3,0.8,-0.4", "--qd", "0.5,-1.0,2.0",
                              "--quantity", NAME, "--format", "json", ok=True).output)
    assert data["quantity"] == NAME and data[NAME] == want.tolist()
    bad = run_cli("eval", tmp_path / "rod3.h5", "--q", "0.3,0.8,-0.4", "--quantity", "kinetic-enrgy")
    assert bad.exit_code == 2 and "did you mean kinetic_energy" in bad.output

    s = json.loads(run_cli("inspect", tmp_path / "rod3.h5", "--format", "json", ok=True).output)
    assert s["certified_error_parts"][NAME]["exact"] == pytest.approx(f.certified_parts()[NAME].tolist(), rel=1e-12)
    assert s["operations_parts"][NAME] == operation_count(f, NAME, interp="exact", real="float")
    text = run_cli("inspect", tmp_path / "rod3.h5", ok=True).output
    assert f"  {NAME}" in text and "[J]" in text


def test_build_parts_emits_the_toy_part_with_the_mass_matrix_and_fixed32_leaves_it_out(fresh_dir, toy):
    run_cli("build", "rod3", "--max-error", "1%", "-o", "k.h", "--parts", "kinetic-energy", ok=True)
    text = (fresh_dir / "k.h").read_text()
    assert "void cstab_rod3_kinetic_energy(" in text and "void cstab_rod3_mass_matrix(" in text
    assert "cstab_rod3_torque(" not in text and "cstab_rod3_coriolis(" not in text
    f = subject("compute")
    assert "kinetic_energy" not in generate(f, real="fixed32")  # a float and double part: not in fixed32 headers
    with pytest.raises(PartError, match="not computed in fixed32"):
        generate(f, real="fixed32", parts=(NAME,))

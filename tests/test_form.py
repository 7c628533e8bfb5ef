"""One interface for every form: coefficient_values means the same for a grid, a lazy table, a
plan and a computed form (and coefficient_torque takes what it returns); torque() is written once,
qd and qdd at rest unless given, as on the command line; modes are checked once; a loaded form's
repr is one short line."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from conftest import robot, run_cli, table

from cstab import load
from cstab.errors import InputError
from cstab.forms.base import Form
from cstab.forms.computed.compile import compile_computation
from cstab.forms.grid.lazy import LazyTable
from cstab.forms.plan.compile import compile_plan
from cstab.model.dynamics import Dynamics
from cstab.model.sampling import sample_states
from cstab.reduce.target import Target

# One worker runs this module (pytest-xdist --dist loadgroup): rod3's four forms are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("form")


@functools.cache
def forms() -> dict:
    """rod3's four forms, built when a test first asks (not at collection, in every worker)."""
    r = robot("rod3")
    return {"grid": table("rod3", ("8",), "0"), "lazy": LazyTable.of(r, Dynamics(r), 8),
            "plan": compile_plan(r, Target.parse("1e-10")), "compute": compile_computation(r, Target.parse("0"))}


KINDS = ["compute", "grid", "lazy", "plan"]


@pytest.mark.parametrize("kind", KINDS)
def test_coefficient_values_through_the_shared_torque_sum_give_the_forms_torque(kind):
    form = forms()[kind]
    assert isinstance(form, Form)
    q, qd, qdd = sample_states(robot("rod3"), 30, seed=3)
    ids, values = form.coefficient_values(q)
    assert ids.shape == (values.shape[1], 4) and values.shape[0] == len(q)
    tau = form.coefficients.torque(values, ids, qd, qdd)
    assert np.allclose(tau, form.torque(q, qd, qdd), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("kind", ["plan", "compute"])
def test_exact_forms_give_the_exact_coefficients(kind):
    """A plan at 1e-10 and the unpruned computed form hold every coefficient as Pinocchio computes it."""
    r = robot("rod3")
    q, _, _ = sample_states(r, 30, seed=4)
    ids, values = forms()[kind].coefficient_values(q)
    dyn = Dynamics(r)
    truth = dyn.evaluate(q)  # (N, K) canonical order
    order = [int(np.flatnonzero((dyn.coefficients.ids == row).all(axis=1))[0]) for row in ids]
    assert np.abs(values - truth[:, order]).max() <= 1e-9 * max(1.0, np.abs(truth).max())


@pytest.mark.parametrize("kind,bad", [("grid", "exact"), ("plan", "cubic"), ("compute", "linear"), ("lazy", "float")])
def test_a_mode_the_form_does_not_have_is_refused_naming_the_ones_it_has(kind, bad):
    form = forms()[kind]
    q = np.zeros(form.dof)
    with pytest.raises(InputError, match=f"evaluates {form.modes[0]}"):
        form.torque(q, q, q, bad)
    assert np.array_equal(form.torque(q, q, q), form.torque(q, q, q, form.modes[0]))  # the default is the first


@pytest.mark.parametrize("kind", KINDS)
def test_every_form_says_what_it_stores_and_reads(kind):
    form = forms()[kind]
    assert form.stored_numbers >= 0 and form.bytes >= 0 and isinstance(form.storage_type, str)
    assert set(form.read_joints) <= set(range(form.dof))
    assert 0 not in form.read_joints  # rod3's base joint is vertical: no form reads it
    assert "\n" not in repr(form) and form.kind in repr(form)


def test_coefficient_torque_takes_what_coefficient_values_returns(fresh_dir):
    run_cli("build", "rod3", "--resolution", "4", "-o", "t.h5", "-q", ok=True)
    t = load("t.h5")
    q, qd, qdd = np.array([[0.3, 0.8, -0.4]]), np.array([[0.5, -1, 2]]), np.array([[1, 0, -3.0]])
    ids, values = t.coefficient_values(q)
    assert np.allclose(t.coefficient_torque(ids, values, qd, qdd), t.torque(q, qd, qdd), atol=1e-12)
    assert np.allclose(t.coefficient_torque(ids, values), t.torque(q), atol=1e-12)


def test_repr_of_a_loaded_table_is_one_short_line(rod3_table):
    text = repr(load("t.h5"))
    assert text.startswith("<cstab grid of rod3") and len(text) < 120


def test_python_torque_defaults_qd_and_qdd_to_rest_like_the_cli():
    from conftest import table

    t = table("rod3", ("4",))
    q = np.array([[0.3, 0.8, -0.4]])
    assert np.array_equal(t.torque(q), t.torque(q, np.zeros_like(q), np.zeros_like(q)))
    assert np.array_equal(t.torque(q), t.gravity(q))

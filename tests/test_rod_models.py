"""Built-in rods against hand-derived closed forms, term by term, and the memo's errata."""

from __future__ import annotations

import numpy as np
import pytest
from closed_forms import rod1, rod3, rod3_memo_printed, rod3_torque
from conftest import exact, random_states, robot, table

from cstab.errors import InputError
from cstab.model.robots import load_robot

PARAMS = {"I1": 0.3, "m2": 2.0, "m3": 1.5, "l2": 0.7, "l3": 0.45, "delta2": 0.12, "delta3": -0.08}
PARAM_ARGS = tuple(f"{k}={v}" for k, v in PARAMS.items())


def test_rod1_is_the_memo_figure_3_system():
    """T = I qdd - k sin q with I = m l^2/3, k = m l g/2, at random states."""
    args = ("m=2.5", "l=0.8")
    q, qd, qdd = random_states(robot("rod1", args), 50, seed=4)
    tau = exact("rod1", q, qd, qdd, args)[:, 0]
    expected = np.array([rod1(a, 2.5, 0.8)["I11"] * b + rod1(a, 2.5, 0.8)["G1"] for a, b in zip(q[:, 0], qdd[:, 0])])
    assert tau == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_rod3_closed_form_matches_pinocchio():
    """The derivation and the URDF model describe the same arm (random states, 1e-10)."""
    q, qd, qdd = random_states(robot("rod3", PARAM_ARGS), 100, seed=5)
    ref = exact("rod3", q, qd, qdd, PARAM_ARGS)
    ours = np.array([rod3_torque(a, b, c, **PARAMS) for a, b, c in zip(q, qd, qdd)])
    assert ours == pytest.approx(ref, abs=1e-10)


def test_rod3_table_reproduces_every_term():
    """Each stored coefficient equals its closed form at grid nodes; the zero ones are pruned."""
    t = table("rod3", ("8",), "0", PARAM_ARGS)
    r = robot("rod3", PARAM_ARGS)
    q, _, _ = random_states(r, 40, seed=6, on_nodes_of=t)
    ids, values = t.coefficient_values(q, "nearest")
    names = [t.coefficients.name(*row) for row in ids]
    truth = [rod3(a, **PARAMS) for a in q]
    expected_nonzero = set(truth[0])
    assert set(names) == expected_nonzero  # 10 of the 18 C terms, 6 I terms, G2, G3
    assert sum(n.startswith("C") for n in names) == 10
    for col, name in enumerate(names):
        assert values[:, col] == pytest.approx([row[name] for row in truth], abs=1e-12)


def test_rod3_drops_theta1_as_the_memo_says():
    t = table("rod3", ("8",), "0", PARAM_ARGS)
    assert [d.name for d in t.dropped] == ["theta1"]
    assert "parallel to gravity" in t.dropped[0].reason
    assert t.grid.joints == [1, 2]


@pytest.mark.parametrize("term", ["C112", "C211", "G2", "G3"])
def test_memo_printed_terms_are_wrong_where_the_errata_say(term):
    """The printed versions of these four terms disagree with Pinocchio; the corrected ones agree."""
    q = np.array([0.0, 0.7, -0.4])
    printed = rod3_memo_printed(q, **PARAMS)[term]
    truth = rod3(q, **PARAMS)[term]
    t = table("rod3", ("8",), "0", PARAM_ARGS)
    q_node = np.array([[0.0, t.grid.axes[0].values()[1], t.grid.axes[1].values()[6]]])
    ids, values = t.coefficient_values(q_node, "nearest")
    col = [t.coefficients.name(*row) for row in ids].index(term)
    assert values[0, col] == pytest.approx(rod3(q_node[0], **PARAMS)[term], abs=1e-12)
    assert abs(printed - truth) > 1e-3


def test_bad_params_are_refused_with_valid_names():
    with pytest.raises(InputError, match="valid names: I1, m2, m3, l2, l3, delta2, delta3"):
        load_robot("rod3", params=["mass=2"])
    with pytest.raises(InputError, match="must be positive"):
        load_robot("rod3", params=["m2=-1"])
    with pytest.raises(InputError, match="must be positive"):
        load_robot("rod1", params=["l=0"])
    with pytest.raises(InputError, match="NAME=VALUE"):
        load_robot("rod1", params=["m"])
    assert load_robot("rod3", params=["delta2=-0.2"]).parameters["delta2"] == -0.2

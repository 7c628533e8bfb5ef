"""Grid arithmetic, wrap and clamp, and interpolation accuracy against rnea (O(h^2) for linear)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import exact, random_states, robot, table

from cstab.forms.grid.axes import Axis, Grid
from cstab.reduce.target import Target

# One worker runs this module (pytest-xdist --dist loadgroup): its grids are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("grid_interp")


def test_node_positions_follow_the_documented_formula():
    bounded = Axis.from_sections(0, -1.0, 3.0, 8, periodic=False)
    assert bounded.nodes == 9
    assert bounded.values() == pytest.approx(-1.0 + np.arange(9) * 4.0 / 8)
    periodic = Axis.from_sections(0, -math.pi, math.pi, 8, periodic=True)
    assert periodic.nodes == 8
    assert periodic.values() == pytest.approx(-math.pi + np.arange(8) * 2 * math.pi / 8)


def test_periodic_axes_wrap_and_bounded_axes_clamp():
    periodic = Axis.from_sections(0, -math.pi, math.pi, 8, periodic=True)
    x = np.array([-math.pi, math.pi, 3 * math.pi + 0.1, -0.01])
    k0, k1, t = periodic.bracket(x)
    assert list(k0[:2]) == [0, 0] and t[:2] == pytest.approx([0, 0])
    assert periodic.nearest(np.array([math.pi - 0.01]))[0] == 0  # wraps to node 0
    assert (k0[3], k1[3]) == (3, 4)
    bounded = Axis.from_sections(0, 0.0, 1.0, 4, periodic=False)
    assert bounded.nearest(np.array([-5.0, 5.0])).tolist() == [0, 4]
    k0, k1, t = bounded.bracket(np.array([1.0, 2.0]))
    assert (k0.tolist(), k1.tolist(), t.tolist()) == ([3, 3], [4, 4], [1.0, 1.0])


def test_flat_index_is_c_order_last_axis_fastest():
    grid = Grid((Axis.from_sections(2, 0, 1, 2, False), Axis.from_sections(5, 0, 1, 3, False)))
    assert grid.shape == (3, 4) and grid.strides.tolist() == [4, 1]
    values = grid.node_values()
    assert values[5].tolist() == pytest.approx([0.5, 1 / 3])


def test_linear_weights_sum_to_one():
    grid = Grid(tuple(Axis.from_sections(i, -1, 1, 5, i % 2 == 0) for i in range(3)))
    q = np.random.default_rng(0).uniform(-3, 3, (100, 3))
    total = sum(w for _, w in grid.stencil(q, "linear"))
    assert total == pytest.approx(np.ones(100))


@pytest.mark.parametrize("interp", ["nearest", "linear"])
@pytest.mark.parametrize("name", ["rod3", "ur5", "so101"])
def test_both_interpolations_reproduce_rnea_at_nodes(name, interp):
    """At grid nodes the table is exact (tolerance 0): 1e-9 relative to rnea, float64."""
    t = table(name, ("4",), "0")
    q, qd, qdd = random_states(robot(name), 200, seed=7, on_nodes_of=t)
    ref = exact(name, q, qd, qdd)
    tau = t.torque(q, qd, qdd, interp)
    scale = np.abs(ref).max(axis=1, keepdims=True)
    assert np.all(np.abs(tau - ref) <= 1e-9 * scale)


@pytest.mark.parametrize("interp,resolutions,low,high", [
    ("nearest", (16, 32, 64), 1.6, 2.5),  # O(h)
    ("linear", (8, 16, 32, 64), 3.3, 4.8),  # O(h^2)
    ("cubic", (16, 32, 64), 7.0, 14.0),  # Catmull-Rom: O(h^3)
])
def test_error_shrinks_at_the_interpolation_order(interp, resolutions, low, high):
    """Doubling rod3's resolution divides the error by 2, 4 or 8 (and a little more) by interpolation."""
    r = robot("rod3")
    q, qd, qdd = random_states(r, 2000, seed=8)
    ref = exact("rod3", q, qd, qdd)
    errors = [np.abs(table("rod3", (str(m),), "0").torque(q, qd, qdd, interp) - ref).max() for m in resolutions]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > low) & (ratios < high)), (errors, ratios)


def test_per_joint_resolution_and_range_overrides():
    from cstab.forms.grid.build import build
    from cstab.model.robots import load_robot

    r = load_robot("ur5", ranges=["elbow_joint=-1:1"])
    t, _ = build(r, resolution=["3", "elbow_joint=5"], tolerance=Target.parse("0"))
    elbow = next(a for a in t.grid.axes if a.joint == 2)
    assert (elbow.lower, elbow.upper, elbow.nodes, elbow.periodic) == (-1.0, 1.0, 6, False)
    assert all(a.nodes == 3 for a in t.grid.axes if a.joint != 2)  # periodic: M nodes


def test_cubic_is_exact_at_nodes_and_handles_bounded_ends():
    """Weights sum to one, nodes are reproduced, and a quadratic along a bounded axis is exact."""
    axis = Axis.from_sections(0, -1.0, 2.0, 6, periodic=False)
    x = np.concatenate([axis.values(), np.random.default_rng(1).uniform(-1, 2, 200)])
    k, w = axis.cubic(x)
    assert w.sum(axis=1) == pytest.approx(np.ones(len(x)))
    f = lambda v: 1.5 * v**2 - v + 0.3  # noqa: E731
    values = (w * f(axis.values())[k]).sum(axis=1)
    assert values == pytest.approx(f(x), abs=1e-12)

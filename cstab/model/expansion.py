"""Exact trigonometric plans: each coefficient as a sparse sum of basis products over its own joints.

For a revolute joint every coefficient is a trigonometric polynomial of degree <= 2 in
its angle (I and C come from products of two rotations, G from one), so five samples
per turn determine it exactly: c(q) = sum_a A[a] prod_j phi_{a_j}(q_j) with phi in
{1, cos q, sin q, cos 2q, sin 2q}. A prismatic joint enters as a polynomial of degree
<= 2: phi in {1, u, 2u^2 - 1} (Chebyshev T0..T2) of u = its position scaled to [-1, 1].
Every |phi| <= 1 in range, so dropping a term costs at most |A| times the coefficient's
multiplier bound: the plan's error bound is a guarantee, not an estimate.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ModelError

EXACT = 1e-10  # relative size below which a change is rounding noise, not dynamics
MAX_NODES = 2_000_000  # product-grid size refused beyond this (5^9)
MAX_DEGREE = 4  # exact_fit tries degrees 2 .. MAX_DEGREE - 1 above the structural one


@dataclass(frozen=True)
class Basis:
    """The 1-D basis of one axis: (2d+1) trig functions or d+1 Chebyshev polynomials.

    The axis is one joint's position, or (for a chain of parallel revolute joints) the sum
    of the angles up to `joint` along the chain: the links' absolute angle in their plane,
    in which the dynamics have far fewer terms (cos(q2 + q3) is one term, not two).
    """

    joint: int
    kind: str  # "trig" or "chebyshev"
    degree: int
    lower: float = -math.pi  # chebyshev: the range mapped to [-1, 1]
    upper: float = math.pi
    sum_of: tuple[int, ...] = ()  # joints whose angles add up to this axis; () means (joint,)

    @property
    def joints(self) -> tuple[int, ...]:
        return self.sum_of or (self.joint,)

    def angle(self, q: np.ndarray) -> np.ndarray:
        """The axis coordinate at joint values q (N, n)."""
        return q[:, list(self.joints)].sum(axis=1)

    @property
    def size(self) -> int:
        return 2 * self.degree + 1 if self.kind == "trig" else self.degree + 1

    def nodes(self) -> np.ndarray:
        """Sample positions [rad or m] that determine a polynomial of this degree exactly."""
        if self.kind == "trig":
            return 2 * math.pi * np.arange(self.size) / self.size
        u = np.cos(math.pi * np.arange(self.size)[::-1] / max(self.degree, 1)) if self.degree else np.zeros(1)
        return self.lower + (u + 1) * 0.5 * (self.upper - self.lower)

    def values(self, x: np.ndarray) -> np.ndarray:
        """(N, size) basis functions at positions x (N,)."""
        x = np.asarray(x, dtype=float)
        if self.kind == "trig":
            cols = [np.ones_like(x)]
            for k in range(1, self.degree + 1):
                cols += [np.cos(k * x), np.sin(k * x)]
            return np.stack(cols, axis=1)
        u = np.clip((2 * x - self.lower - self.upper) / (self.upper - self.lower), -1.0, 1.0)
        cols = [np.ones_like(u), u]
        for _ in range(2, self.degree + 1):
            cols.append(2 * u * cols[-1] - cols[-2])
        return np.stack(cols[: self.size], axis=1)

    def names(self) -> list[str]:
        if self.kind == "trig":
            return ["1"] + [f"{f}{k}" for k in range(1, self.degree + 1) for f in ("c", "s")]
        return [f"T{k}" for k in range(self.size)]


def bases_for(robot, joints: list[int], extra: int = 0, chains: bool = True) -> list[Basis]:
    """Trig bases for revolute joints (cumulative along parallel chains), Chebyshev for prismatic.

    A plain revolute axis needs degree 2; a cumulative axis appears in two joints' angles and
    needs degree 4, the chain's last axis 2. `extra` raises every degree (the fit's safety net).
    """
    chains = parallel_chains(robot, joints) if chains else []
    out = []
    for j in joints:
        joint = robot.joints[j]
        if joint.type == "prismatic":
            out.append(Basis(j, "chebyshev", 2 + extra, joint.lower, joint.upper))
            continue
        chain = next((c for c in chains if j in c), (j,))
        prefix = chain[: chain.index(j) + 1]
        last = j == chain[-1]
        out.append(Basis(j, "trig", (2 if last else 4) + extra, sum_of=prefix if len(prefix) > 1 else ()))
    return out


def parallel_chains(robot, joints: list[int]) -> list[tuple[int, ...]]:
    """Runs of consecutive revolute joints (child of the previous) whose axes are parallel."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    chosen = set(joints)
    chains: list[list[int]] = []
    for j in joints:
        jid = j + 1
        parent = model.parents[jid] - 1
        revolute = robot.joints[j].type != "prismatic"
        if (revolute and parent in chosen and robot.joints[parent].type != "prismatic"
                and _parallel(data, jid, parent + 1)):
            for chain in chains:
                if chain[-1] == parent:
                    chain.append(j)
                    break
            else:
                chains.append([parent, j])
    return [tuple(c) for c in chains]


def _parallel(data, a: int, b: int) -> bool:
    """Are the axes of joints a and b parallel (as placed at the neutral configuration)?"""
    axis = lambda jid: data.oMi[jid].rotation @ np.asarray(data.joints[jid].S).reshape(6)[3:]  # noqa: E731
    return bool(np.linalg.norm(np.cross(axis(a), axis(b))) < 1e-9)


def fit(dynamics, robot, bases: list[Basis], reference: np.ndarray) -> np.ndarray:
    """(prod of basis sizes, K) expansion coefficients of every coefficient, from exact samples."""
    shape = [b.size for b in bases]
    nodes = math.prod(shape)
    if nodes > MAX_NODES:
        raise ModelError(
            f"an exact plan over {len(bases)} joints needs {nodes:,} samples (over {MAX_NODES:,}); "
            "lock or drop joints (--lock), or use a grid table (no --max-error)"
        )
    grid = np.array(list(itertools.product(*[b.nodes() for b in bases]))) if bases else np.zeros((1, 0))
    angles = np.broadcast_to(reference, (len(grid), robot.dof)).copy()
    if bases:  # axis coordinates -> joint values: invert the (cumulative) sums
        joints = [b.joint for b in bases]
        sums = np.array([[1.0 if j in b.joints else 0.0 for j in joints] for b in bases])
        angles[:, joints] = grid @ np.linalg.inv(sums).T
    values = dynamics.evaluate(angles).reshape(shape + [-1])
    for axis, b in enumerate(bases):  # solve the 1-D interpolation problem along each axis
        inverse = np.linalg.inv(b.values(b.nodes()))
        values = np.moveaxis(np.tensordot(inverse, values, axes=([1], [axis])), 0, axis)
    return values.reshape(nodes, -1)


def multi_indices(bases: list[Basis]) -> np.ndarray:
    """(prod sizes, r) basis index of each axis for each row of fit()'s result."""
    if not bases:
        return np.zeros((1, 0), dtype=np.int64)
    return np.array(list(itertools.product(*[range(b.size) for b in bases])), dtype=np.int64)


def basis_products(bases: list[Basis], alpha: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N, len(alpha)) products prod_j phi_{alpha_j}(q_j) at joint values q (N, n)."""
    out = np.ones((q.shape[0], len(alpha)))
    for axis, b in enumerate(bases):
        vals = b.values(b.angle(q))
        out *= vals[:, alpha[:, axis]]
    return out


def exact_fit(dyn, robot, joints, reference, weights, allowed, seed, chains: bool = True, zero_noise: bool = True):
    """(bases, coef (A, K), zeroed (K,)): fit degree 2, and raise the degree until held-out samples
    show the expansion is exact (torque miss per joint within `allowed` [N·m or N]); terms within
    EXACT of a coefficient's largest are the fit's rounding noise and set to 0, and `zeroed` is
    the sum of their |values|, what that can move each coefficient (every basis function is
    bounded by 1); without `zero_noise` they are kept (a plan prunes them with the other terms,
    at their cost). `chains`: cumulative angles along parallel chains (plans); without, every
    axis is one joint's own angle."""
    rng = np.random.default_rng(seed + 7919)
    lower = np.array([j.lower for j in robot.joints])
    upper = np.array([j.upper for j in robot.joints])
    check = np.broadcast_to(reference, (256, robot.dof)).copy()
    check[:, joints] = rng.uniform(lower[joints], upper[joints], (256, len(joints)))
    truth = dyn.evaluate(check)
    for extra in range(0, MAX_DEGREE - 1):
        bases = bases_for(robot, joints, extra, chains)
        coef = fit(dyn, robot, bases, reference)
        alpha = multi_indices(bases)
        approx = basis_products(bases, alpha, check) @ coef
        miss = (np.abs(approx - truth).max(axis=0)[:, None] * weights).sum(axis=0)
        if np.all(miss <= allowed):
            peak = np.abs(coef).max(axis=0, keepdims=True)
            noise = (np.abs(coef) <= EXACT * np.maximum(peak, 1e-300)) & zero_noise  # the fit's rounding noise
            zeroed = np.where(noise, np.abs(coef), 0.0).sum(axis=0)
            coef[noise] = 0.0
            return bases, coef, zeroed
    raise ModelError(
        f"the coefficients are not trigonometric polynomials of low degree in the joint angles "
        f"(held-out miss {miss.max():.3g}); build a grid table instead (without --max-error)"
    )


def derivative_factor(basis: Basis, order: int) -> np.ndarray:
    """(size,) bound of |d^order phi_k / dq^order| over the axis for each basis function."""
    if basis.kind == "trig":
        k = np.array([0] + [m for m in range(1, basis.degree + 1) for _ in (0, 1)], dtype=float)
        return k**order
    k = np.arange(basis.size, dtype=float)
    scale = 2.0 / (basis.upper - basis.lower)  # du/dq
    markov = np.ones_like(k)  # |T_k^(m)| <= prod_{j<m} (k^2 - j^2) / (2j + 1) on [-1, 1]
    for j in range(order):
        markov = markov * np.maximum(k * k - j * j, 0.0) / (2 * j + 1)
    return markov * scale**order


def held_change(basis: Basis, joint, reference: float, samples: int = 4096) -> np.ndarray:
    """(size,) bound of |phi_k(x) - phi_k(reference)| over the joint's range: the largest value
    at `samples` evenly spaced points, plus the most a function of slope <= max|phi_k'| can
    rise between neighbours (half a spacing)."""
    x = np.linspace(joint.lower, joint.upper, samples)
    spacing = (joint.upper - joint.lower) / (samples - 1)
    change = np.abs(basis.values(x) - basis.values(np.array([reference]))).max(axis=0)
    return change + derivative_factor(basis, 1) * spacing / 2

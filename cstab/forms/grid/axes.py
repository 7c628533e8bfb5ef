"""Grid axes over the tabulated joints: nodes, periodic wrap, index arithmetic, interpolation."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ...errors import InputError

INTERPOLATIONS = ("nearest", "linear", "cubic")


@dataclass(frozen=True)
class Axis:
    """One tabulated joint: node k sits at lower + k·step [rad or m].

    A bounded axis has `nodes` = M + 1 nodes spanning [lower, upper] and clamps
    outside it; a periodic axis has M nodes over one period [lower, upper) and wraps.
    """

    joint: int  # index of the joint in the robot's joint order
    lower: float
    upper: float
    nodes: int
    periodic: bool

    @classmethod
    def from_sections(cls, joint: int, lower: float, upper: float, sections: int, periodic: bool) -> Axis:
        """The memo's m sections per joint: m + 1 nodes, or m when periodic."""
        return cls(joint, lower, upper, sections if periodic else sections + 1, periodic)

    @property
    def sections(self) -> int:
        return self.nodes if self.periodic else self.nodes - 1

    @property
    def step(self) -> float:
        """Node spacing h [rad or m]."""
        return (self.upper - self.lower) / max(self.sections, 1)

    def values(self) -> np.ndarray:
        """Node positions [rad or m]."""
        return self.lower + self.step * np.arange(self.nodes)

    def position(self, x: np.ndarray) -> np.ndarray:
        """Continuous node coordinate u of x: clamped to [0, nodes-1], or wrapped to [0, nodes)."""
        u = (np.asarray(x, dtype=float) - self.lower) / self.step
        if self.periodic:
            return np.mod(u, self.nodes)
        return np.clip(u, 0.0, self.nodes - 1)

    def nearest(self, x: np.ndarray) -> np.ndarray:
        """Index of the nearest node (ties round up, as floor(u + 1/2))."""
        k = np.floor(self.position(x) + 0.5).astype(np.int64)
        return np.mod(k, self.nodes) if self.periodic else np.minimum(k, self.nodes - 1)

    def bracket(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(k0, k1, t): x lies between nodes k0 and k1 at fraction t in [0, 1)."""
        u = self.position(x)
        if self.nodes == 1:
            zero = np.zeros(np.shape(u), dtype=np.int64)
            return zero, zero, np.zeros(np.shape(u))
        if self.periodic:
            k0 = np.floor(u).astype(np.int64) % self.nodes
            return k0, (k0 + 1) % self.nodes, u - np.floor(u)
        k0 = np.minimum(np.floor(u).astype(np.int64), self.nodes - 2)
        return k0, k0 + 1, u - k0


    def cubic(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(nodes (N, 4), weights (N, 4)) of Catmull-Rom interpolation at x.

        Periodic axes wrap; a bounded axis extends itself past its ends with quadratic ghost
        nodes (f[-1] = 3 f[0] - 3 f[1] + f[2]), folded into the weights of real nodes.
        """
        k0, k1, t = self.bracket(x)
        if self.nodes < (3 if self.periodic else 4):  # too few nodes for a cubic: linear
            zero = np.zeros_like(t)
            return np.stack([k0, k0, k1, k1], axis=1), np.stack([zero, 1 - t, t, zero], axis=1)
        t2, t3 = t * t, t * t * t
        w = np.stack([(-t3 + 2 * t2 - t) / 2, (3 * t3 - 5 * t2 + 2) / 2, (-3 * t3 + 4 * t2 + t) / 2, (t3 - t2) / 2], axis=1)
        k = k0[:, None] + np.arange(-1, 3)[None, :]
        if self.periodic:
            return k % self.nodes, w
        w = w.copy()
        low = k[:, 0] < 0  # ghost below node 0: 3 f0 - 3 f1 + f2
        w[low, 1] += 3 * w[low, 0]
        w[low, 2] -= 3 * w[low, 0]
        w[low, 3] += w[low, 0]
        w[low, 0] = 0
        k[low, 0] = 0
        high = k[:, 3] > self.nodes - 1  # ghost above the last node
        w[high, 2] += 3 * w[high, 3]
        w[high, 1] -= 3 * w[high, 3]
        w[high, 0] += w[high, 3]
        w[high, 3] = 0
        k[high, 3] = self.nodes - 1
        return k, w


def uniform(joints, sections, skip=()) -> Grid:
    """The memo's grid over `joints` (anything with lower, upper, periodic) minus those in `skip`;
    `sections` is one number for all joints or a sequence with one per joint."""
    per_joint = [sections] * len(joints) if isinstance(sections, int) else list(sections)
    return Grid(tuple(
        Axis.from_sections(i, j.lower, j.upper, per_joint[i], j.periodic)
        for i, j in enumerate(joints)
        if i not in skip
    ))


@dataclass(frozen=True)
class Grid:
    """The product of axes; data are stored C-order, last axis fastest, coefficients innermost."""

    axes: tuple[Axis, ...]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(a.nodes for a in self.axes)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    @property
    def joints(self) -> list[int]:
        return [a.joint for a in self.axes]

    @property
    def strides(self) -> np.ndarray:
        """Flat-index stride of each axis (in nodes)."""
        out = np.ones(len(self.axes), dtype=np.int64)
        for d in range(len(self.axes) - 2, -1, -1):
            out[d] = out[d + 1] * self.axes[d + 1].nodes
        return out

    def node_values(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """(stop - start, r) joint values of flat nodes start..stop [rad or m]."""
        stop = self.size if stop is None else stop
        flat = np.arange(start, stop, dtype=np.int64)
        cols = [a.values()[(flat // s) % a.nodes] for a, s in zip(self.axes, self.strides)]
        return np.stack(cols, axis=1) if cols else np.zeros((stop - start, 0))

    def stencil(self, q: np.ndarray, interp: str) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """(flat node index, weight) pairs whose weighted sum interpolates at q (N, n)."""
        if interp not in INTERPOLATIONS:
            raise InputError(f"interpolation {interp!r} is not one of {', '.join(INTERPOLATIONS)}")
        count = q.shape[0]
        if interp == "nearest" or not self.axes:
            flat = np.zeros(count, dtype=np.int64)
            for a, s in zip(self.axes, self.strides):
                flat += a.nearest(q[:, a.joint]) * s
            yield flat, np.ones(count)
            return
        if interp == "cubic":
            stencils = [a.cubic(q[:, a.joint]) for a in self.axes]
            for digits in itertools.product(range(4), repeat=len(self.axes)):
                flat = np.zeros(count, dtype=np.int64)
                weight = np.ones(count)
                for d, ((k, w), s) in enumerate(zip(stencils, self.strides)):
                    flat += k[:, digits[d]] * s
                    weight = weight * w[:, digits[d]]
                yield flat, weight
            return
        brackets = [a.bracket(q[:, a.joint]) for a in self.axes]
        for corner in range(1 << len(self.axes)):
            flat = np.zeros(count, dtype=np.int64)
            weight = np.ones(count)
            for d, ((k0, k1, t), s) in enumerate(zip(brackets, self.strides)):
                if corner >> (len(self.axes) - 1 - d) & 1:
                    flat += k1 * s
                    weight = weight * t
                else:
                    flat += k0 * s
                    weight = weight * (1.0 - t)
            yield flat, weight

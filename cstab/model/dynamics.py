"""Batched G(q), I(q), C(q) from Pinocchio's multi-threaded RNEA, many configurations at once."""

from __future__ import annotations

import os
import time

import numpy as np

from .coefficients import CoefficientSet, pairs
from .robots import Robot


def default_threads() -> int:
    """Threads for Pinocchio's parallel calls: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


class Dynamics:
    """Inverse dynamics of a robot, evaluated in batches by `pinocchio.rneaInParallel`.

    Coefficients come from probes of RNEA at each configuration q [rad or m]:
    G = rnea(q, 0, 0); with gravity off, I e_j = rnea(q, 0, e_j), C_ijj = rnea(q, e_j, 0)_i
    and C_ijk = rnea(q, e_j + e_k, 0)_i - C_ijj - C_ikk for j < k. On a tree, two joints on
    different branches (neither carries the other) move disjoint sets of bodies, whose forces
    add: their C_ijk is exactly 0 and not probed (a hand's fingers: most of the pairs).
    """

    def __init__(self, robot: Robot, threads: int | None = None, chunk: int = 2048):
        import pinocchio as pin

        self.robot = robot
        self.n = robot.dof
        self.coefficients = CoefficientSet(self.n)
        self.threads = threads or default_threads()
        self.chunk = chunk
        self._pool = pin.ModelPool(robot.model, self.threads)
        weightless = robot.model.copy()
        weightless.gravity = pin.Motion.Zero()
        self._pool0 = pin.ModelPool(weightless, self.threads)
        pair_list = pairs(self.n)
        carries = _carries(robot.model, self.n)
        self._probed = [p for p, (j, k) in enumerate(pair_list) if carries[j, k] or carries[k, j]]
        self._unprobed = np.setdiff1d(np.arange(len(pair_list)), self._probed)
        self._probes = self._probe_states()
        self._block: tuple[np.ndarray, np.ndarray, int] | None = None
        self._upper = np.triu_indices(self.n)
        diagonal = {j: idx for idx, (j, k) in enumerate(pair_list) if j == k}
        self._dj = np.array([diagonal[j] for j, _ in pair_list])
        self._dk = np.array([diagonal[k] for _, k in pair_list])
        self._off_diagonal = np.array([float(j != k) for j, k in pair_list])[None, :, None]
        self.rnea_calls = 0  # RNEA evaluations made, for benchmarks
        self.rnea_seconds = 0.0  # wall time spent inside Pinocchio [s]

    def _probe_states(self) -> tuple[np.ndarray, np.ndarray]:
        """(v, a) of the weightless probes, each (n, P): n accelerations then the pairs."""
        n = self.n
        pair_list = pairs(n)
        v = np.zeros((n, n + len(self._probed)))
        a = np.zeros_like(v)
        a[np.arange(n), np.arange(n)] = 1.0
        for column, p in enumerate(self._probed, start=n):
            j, k = pair_list[p]
            v[j, column] = 1.0
            v[k, column] = 1.0
        return v, a

    @property
    def evaluations(self) -> int:
        """RNEA evaluations the coefficients of one configuration take (gravity and the probes)."""
        return 1 + self._probes[0].shape[1]

    def rnea(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, gravity: bool = True) -> np.ndarray:
        """Torques (n, N) [N·m or N] for configurations q (nq, N), v, a (n, N)."""
        import pinocchio as pin

        pool = self._pool if gravity else self._pool0
        start = time.perf_counter()
        tau = pin.rneaInParallel(
            self.threads, pool, np.ascontiguousarray(q), np.ascontiguousarray(v), np.ascontiguousarray(a)
        )
        self.rnea_seconds += time.perf_counter() - start
        self.rnea_calls += q.shape[1]
        return np.asarray(tau).reshape(self.n, q.shape[1])

    def torque(self, angles: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Exact torques (N, n) at joint values, velocities, accelerations (N, n), with the robot's
        identified friction where it has one (cstab fit)."""
        q = self.robot.configuration(angles)
        tau = self.rnea(q, qd.T, qdd.T).T
        friction = self.robot.friction
        return tau if friction is None else tau + friction.torque(qd)

    def evaluate(self, angles: np.ndarray, out: np.ndarray | None = None, progress=None) -> np.ndarray:
        """All coefficients (N, K) in canonical order at joint values (N, n) [rad or m]."""
        angles = np.atleast_2d(np.asarray(angles, dtype=float))
        count = angles.shape[0]
        if out is None:
            out = np.empty((count, self.coefficients.size))
        for start in range(0, count, self.chunk):
            stop = min(count, start + self.chunk)
            self._evaluate_chunk(angles[start:stop], out[start:stop])
            if progress is not None:
                progress(stop - start)
        return out

    def _evaluate_chunk(self, angles: np.ndarray, out: np.ndarray) -> None:
        """Coefficients of one chunk; probes are probe-major: column = probe * m + node."""
        n, m = self.n, angles.shape[0]
        q = self.robot.configuration(angles)  # (nq, m)
        big_v, big_a, p = self._probe_block(m)
        tau = self.rnea(np.tile(q, (1, p)), big_v, big_a, gravity=False).reshape(n, p, m)
        zero = big_v[:, :m] * 0.0
        gravity = self.rnea(q, zero, zero, gravity=True)  # (n, m)
        iu, ju = self._upper
        chain = len(self._probed) == len(self._dj)  # every pair probed
        quad = tau[:, n:, :] if chain else np.zeros((n, len(self._dj), m))  # quad[i, pair, node]
        if not chain:
            quad[:, self._probed, :] = tau[:, n:, :]
        coriolis = quad - self._off_diagonal * (quad[:, self._dj, :] + quad[:, self._dk, :])
        if not chain:  # pairs on different branches
            coriolis[:, self._unprobed, :] = 0.0
        inertia = len(iu)  # written into out's columns as they are: no (K, m) stack copied again
        out[:, :n] = gravity.T
        out[:, n : n + inertia] = tau[iu, ju, :].T
        out[:, n + inertia :] = coriolis.reshape(-1, m).T

    def _probe_block(self, m: int) -> tuple[np.ndarray, np.ndarray, int]:
        """Probe velocities and accelerations repeated for m nodes (cached per m)."""
        if self._block is None or self._block[0].shape[1] != m * self._block[2]:
            v_probe, a_probe = self._probes
            p = v_probe.shape[1]
            self._block = (np.repeat(v_probe, m, axis=1), np.repeat(a_probe, m, axis=1), p)
        return self._block


def _carries(model, n: int) -> np.ndarray:
    """(n, n) carries[j, k]: joint j is joint k or one of its ancestors (moving j moves k's body)."""
    out = np.eye(n, dtype=bool)
    for k in range(n):
        parent = model.parents[k + 1]
        while parent > 0:
            out[parent - 1, k] = True
            parent = model.parents[parent]
    return out

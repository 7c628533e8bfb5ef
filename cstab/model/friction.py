"""Joint friction, a first-class term of an identified robot (memo, figure 8: friction limits low speeds).

    tau_f,i = viscous_i qd_i + coulomb_i s(qd_i) + offset_i,   s(x) = x / (|x| + eps_i)

s is a smooth sign: odd, continuous with a continuous derivative, |s| < 1, within eps_i of
sign(x) once |x| >> eps_i, and computed with one addition, one absolute value and one
division, so the C header needs no libm. The same expression runs in Python and in C.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TERMS = ("viscous", "coulomb", "offset")


@dataclass(frozen=True)
class Friction:
    """Per-joint friction of an identified robot."""

    viscous: np.ndarray  # (n,) [N·m·s/rad or N·s/m]
    coulomb: np.ndarray  # (n,) [N·m or N]
    offset: np.ndarray  # (n,) [N·m or N], the torque sensor's bias or an unmodelled constant load
    smoothing: np.ndarray  # (n,) eps of the smooth sign [rad/s or m/s]

    @classmethod
    def zero(cls, n: int, smoothing: float = 0.01) -> "Friction":
        return cls(np.zeros(n), np.zeros(n), np.zeros(n), np.full(n, smoothing))

    @property
    def dof(self) -> int:
        return len(self.viscous)

    def torque(self, qd: np.ndarray) -> np.ndarray:
        """(N, n) friction torques [N·m or N] at velocities qd (N, n) [rad/s or m/s]."""
        qd = np.asarray(qd, dtype=float)
        return self.viscous * qd + self.coulomb * smooth_sign(qd, self.smoothing) + self.offset

    def columns(self, qd: np.ndarray) -> np.ndarray:
        """(N, n, 3n) regressor of the friction terms: tau_f = columns @ [viscous, coulomb, offset]."""
        qd = np.atleast_2d(qd)
        N, n = qd.shape
        out = np.zeros((N, n, 3 * n))
        idx = np.arange(n)
        out[:, idx, idx] = qd
        out[:, idx, n + idx] = smooth_sign(qd, self.smoothing)
        out[:, idx, 2 * n + idx] = 1.0
        return out

    def magnitude(self, velocity: np.ndarray) -> np.ndarray:
        """(n,) bound of |tau_f| over |qd| <= velocity [N·m or N]."""
        return np.abs(self.viscous) * velocity + np.abs(self.coulomb) + np.abs(self.offset)

    def rounding(self, unit: float, velocity: np.ndarray) -> np.ndarray:
        """(n,) bound of the rounding [N·m or N] of computing tau_f in a real type of unit roundoff
        `unit`: |qd| + eps and the division round s by at most 3u relative, each product and
        each of the two additions once more; 6u of the magnitude covers it."""
        return 6.0 * unit * self.magnitude(velocity)

    def parameters(self) -> np.ndarray:
        """(3n,) [viscous, coulomb, offset]."""
        return np.concatenate([self.viscous, self.coulomb, self.offset])


def smooth_sign(x: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """x / (|x| + eps): the smooth sign of friction.py's docstring."""
    return x / (np.abs(x) + eps)

"""A part defined outside cstab, as forms/parts.py says to add one: the kinetic energy T = ½ qdᵀ M(q) qd [J].

It is a derived part: computed from the mass matrix's values (Python), from the header's own
cstab_<name>_mass_matrix() (C), and bounded from the mass matrix's certified bound and magnitude:

    |dT| <= ½ sum_i |qd_i| sum_j |dM_ij| |qd_j| <= ½ max|qd| sum_i v_i b_i      (b_i: M's bound of row i)

plus the rounding of its own sums, w_i = sum_j M_ij qd_j and T = ½ sum_i qd_i w_i: at most
gamma_{2n+1} ½ max|qd| sum_i v_i m_i (m_i: M's magnitude of row i as computed, Higham's
gamma_k = k u / (1 - k u)). Pinocchio's computeKineticEnergy is its reference. Importing this
module is the whole registration; no cstab module is edited.
"""

from __future__ import annotations

import numpy as np

from cstab.forms.parts import Part, register_part
from cstab.forms.reals import Real


def combine(values: dict, q: np.ndarray, qd: np.ndarray, dtype) -> np.ndarray:
    """(N, 1) T [J] from M (N, n, n) at velocities qd (N, n), each operation rounded to `dtype` in
    the C function's order."""
    m, v = values["mass_matrix"].astype(dtype), qd.astype(dtype)
    t = np.zeros(len(v), dtype)
    for i in range(v.shape[1]):
        w = np.zeros(len(v), dtype)
        for j in range(v.shape[1]):
            w = w + m[:, i, j] * v[:, j]
        t = t + v[:, i] * w
    return (dtype(0.5) * t).astype(np.float64)[:, None]


def c_body(p: str, n: int, real: Real) -> str:
    """cstab_<name>_kinetic_energy(q, qd, T): the header's mass matrix, then qdᵀ M qd / 2."""
    return (f"    {p}_real M[{n * n}], t = 0;\n    int i, j;\n    {p}_mass_matrix(q, M);\n"
            f"    for (i = 0; i < {n}; ++i) {{\n        {p}_real w = 0;\n"
            f"        for (j = 0; j < {n}; ++j)\n            w += M[i * {n} + j] * qd[j];\n"
            f"        t += qd[i] * w;\n    }}\n    T[0] = 0.5{real.suffix} * t;\n")


def bound(bounds: dict, magnitudes: dict, velocity: np.ndarray, acceleration: np.ndarray, unit: float) -> np.ndarray:
    """(1,) [J]: M's error through T, and T's own rounding (the module's docstring)."""
    n = len(velocity)
    gamma = (2 * n + 1) * unit / (1 - (2 * n + 1) * unit)
    top = float(np.max(velocity))
    error = 0.5 * top * float(velocity @ bounds["mass_matrix"])
    rounding = gamma * 0.5 * top * float(velocity @ magnitudes["mass_matrix"])
    return np.array([error + rounding])


def reference(robot, q: np.ndarray, qd: np.ndarray, qdd=None) -> np.ndarray:
    """(N, 1) Pinocchio's kinetic energy [J] at the states."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    return np.array([[pin.computeKineticEnergy(model, data, x, v)] for x, v in zip(robot.configuration(q).T, qd)])


KINETIC_ENERGY = register_part(Part(
    "kinetic_energy", "Kinetic energy T = qd^T M(q) qd / 2 [J] at positions q and velocities qd.",
    ("q", "qd"), "T", lambda n: (1,), "J", reference=reference, depends=("mass_matrix",), combine=combine,
    c_body=c_body, bound=bound, operations=lambda n: {"multiplications": n * n + n + 1, "additions": n * n + n},
    reals=("float", "double")))

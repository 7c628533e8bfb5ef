"""Hand-derived coefficients of the memo's rod models (Lagrange, thin rods), for tests.

Derived independently of the memo's printed equations, which contain errors; see
docs/memo-errata.md. Coefficient names are 1-based as in the memo: C112 multiplies
qd1 qd2, C122 multiplies qd2^2, and so on.
"""

from __future__ import annotations

import numpy as np

G0 = 9.81


def rod1(q: float, m: float = 1.0, l: float = 1.0) -> dict[str, float]:
    """T = I qdd - k sin q with I = m l^2 / 3, k = m l g / 2."""
    return {"G1": -(m * l * G0 / 2) * np.sin(q), "I11": m * l**2 / 3}


def rod3(q, I1=0.1, m2=1.0, m3=1.0, l2=1.0, l3=1.0, delta2=0.1, delta3=0.05) -> dict[str, float]:
    """All non-zero coefficients of the figure-6 arm at q = (theta1, theta2, theta3)."""
    _, t2, t3 = q
    s2, c2, s3, c3 = np.sin(t2), np.cos(t2), np.sin(t3), np.cos(t3)
    s23, c23 = np.sin(t2 + t3), np.cos(t2 + t3)
    d2, d3, g = delta2, delta3, G0
    return {
        "G2": -g * (m2 * l2 / 2 * s2 + m3 * (l2 * s2 + l3 / 2 * s23)),
        "G3": -g * m3 * l3 / 2 * s23,
        "I11": I1 + m2 * (d2**2 + l2**2 / 3 * s2**2)
        + m3 * (l2**2 * s2**2 + l2 * l3 * s2 * s23 + l3**2 / 3 * s23**2 + d3**2),
        "I12": -(m2 / 2 * d2 * l2 * c2 + m3 / 2 * d3 * (2 * l2 * c2 + l3 * c23)),
        "I13": -(m3 / 2 * d3 * l3 * c23),
        "I22": m2 * l2**2 / 3 + m3 * (l2**2 + l2 * l3 * c3 + l3**2 / 3),
        "I23": m3 / 2 * (l2 * l3 * c3 + 2 * l3**2 / 3),
        "I33": m3 * l3**2 / 3,
        "C112": m2 * 2 * l2**2 / 3 * s2 * c2
        + m3 * (2 * l2**2 * s2 * c2 + l2 * l3 * (c2 * s23 + s2 * c23) + 2 * l3**2 / 3 * s23 * c23),
        "C113": m3 * l3 * c23 * (l2 * s2 + 2 * l3 / 3 * s23),
        "C122": m2 / 2 * d2 * l2 * s2 + m3 / 2 * d3 * (2 * l2 * s2 + l3 * s23),
        "C123": m3 * d3 * l3 * s23,
        "C133": m3 / 2 * d3 * l3 * s23,
        "C211": -(m2 * l2**2 / 3 * s2 * c2
                  + m3 / 2 * (2 * l2**2 * s2 * c2 + l2 * l3 * (c2 * s23 + s2 * c23) + 2 * l3**2 / 3 * s23 * c23)),
        "C223": -m3 * l2 * l3 * s3,
        "C233": -m3 / 2 * l2 * l3 * s3,
        "C311": -(m3 / 2 * l3 * c23 * (l2 * s2 + 2 * l3 / 3 * s23)),
        "C322": m3 / 2 * l2 * l3 * s3,
    }


def rod3_memo_printed(q, I1=0.1, m2=1.0, m3=1.0, l2=1.0, l3=1.0, delta2=0.1, delta3=0.05) -> dict[str, float]:
    """The four terms as printed in AI Memo 458, where they differ from the derivation."""
    _, t2, t3 = q
    s2, c2 = np.sin(t2), np.cos(t2)
    s23, c23 = np.sin(t2 + t3), np.cos(t2 + t3)
    g = G0
    return {
        "C112": m2 * 2 * l2**2 / 3 * s2 * c2
        + m3 * (2 * l2**2 * s2 * c2 + l2 * l3 * (c2 * s23 + s2 * c23)) + 2 * l3**2 / 3 * s23 * c23,
        "C211": -(m2 * l2**2 / 3 * s2 * c2
                  + m3 / 2 * (2 * l2**2 * s2 * c2 + l2 * l3 * (c2 * s23 + s2 * c23)) + 2 * l3**2 / 3 * s23 * c23),
        "G2": -g * (m2 * l2**2 / 2 * s2 + m3 * (l2 * s2 + l3 / 2 * s23)),
        "G3": -g * m3 * l3**2 / 2 * s23,
    }


def rod3_torque(q, qd, qdd, **params) -> np.ndarray:
    """Torques (3,) of the figure-6 arm from the closed forms."""
    c = rod3(q, **params)
    tau = np.zeros(3)
    for name, value in c.items():
        kind, idx = name[0], [int(ch) - 1 for ch in name[1:]]
        i = idx[0]
        if kind == "G":
            tau[i] += value
        elif kind == "I":
            j = idx[1]
            tau[i] += value * qdd[j]
            if i != j:
                tau[j] += value * qdd[i]
        else:
            tau[i] += value * qd[idx[1]] * qd[idx[2]]
    return tau

"""The header's sine and cosine, in numpy: what a float or double header computes, bit for bit.

The computed form's C evaluates sin and cos of q + offset with its own polynomials
(templates/sincos_float.c.in, sincos_double.c.in: no libm). Python's float and double modes
evaluate the same operations in the same order here (symbolic.inputs with sincos=header_sincos),
rounded to the same type, so that a form evaluated from Python gives the header's numbers, not
libm's (tests/test_compute.py compiles the header and compares bit for bit). Angles [rad].
"""

from __future__ import annotations

import numpy as np

QUADRANT = ((1, 0), (0, 1), (-1, 0), (0, -1))  # (a, b): (s, c) = (a sr + b cr, a cr - b sr)
ROUNDER = 6755399441055744.0  # 1.5 2^52: x + ROUNDER - ROUNDER is x rounded to an integer, |x| < 2^51

# each template's constants, as its C source writes them (parsed to the type as C does: these
# decimal strings round to the same float32 through float64 as directly, tests check it)
FLOAT = {"two_over_pi": "0.636619772", "pi2": ("1.5703125", "4.837512969970703125e-4", "7.54978995489188216e-8"),
         "sin": ("-1.6666654611e-1", "8.3321608736e-3", "-1.9515295891e-4"),
         "cos": ("4.166664568298827e-2", "-1.388731625493765e-3", "2.443315711809948e-5")}
DOUBLE = {"two_over_pi": "0.63661977236758134", "pi2": ("1.57079632673412561417", "6.07710050650619224932e-11"),
          "sin": ("-1.66666666666666307295e-1", "8.33333333332211858878e-3", "-1.98412698295895385996e-4",
                  "2.75573136213857245213e-6", "-2.50507477628578072866e-8", "1.58962301576546568060e-10"),
          "cos": ("4.16666666666665929218e-2", "-1.38888888888730564116e-3", "2.48015872888517045348e-5",
                  "-2.75573141792967388112e-7", "2.08757008419747316778e-9", "-1.13585365213876817300e-11")}


def _horner(z, coefficients, t):
    """c0 + z (c1 + z (c2 + ...)), innermost first, as the float template nests it."""
    out = t(coefficients[-1])
    for c in reversed(coefficients[:-1]):
        out = t(c) + z * out
    return out


def _estrin(z, coefficients, t):
    """((c0 + z c1) + z^2 (c2 + z c3)) + z^4 (c4 + z c5), as the double template groups it."""
    z2 = z * z
    c = [t(v) for v in coefficients]
    return ((c[0] + z * c[1]) + z2 * (c[2] + z * c[3])) + (z2 * z2) * (c[4] + z * c[5])


def header_sincos(x: np.ndarray, dtype) -> tuple[np.ndarray, np.ndarray]:
    """(sin x, cos x) as the header of real type `dtype` (np.float32 or np.float64) computes them,
    for x already in that type."""
    t = np.dtype(dtype).type
    consts = FLOAT if t is np.float32 else DOUBLE
    x = np.asarray(x, dtype=t)
    with np.errstate(over="ignore", invalid="ignore"):
        if t is np.float32:  # the header's (int32_t) truncation of x 2/pi +- 1/2
            half = np.where(x >= 0, t(0.5), t(-0.5))
            kf = (x * t(consts["two_over_pi"]) + half).astype(np.int64).astype(np.int32).astype(t)
            polynomial = _horner
        else:  # x 2/pi to the nearest integer: 1.5 2^52 added and taken away, as the template does
            kf = (x * t(consts["two_over_pi"]) + t(ROUNDER)) - t(ROUNDER)
            polynomial = _estrin
        k = kf.astype(np.int64).astype(np.int32)
        r = x
        for part in consts["pi2"]:
            r = r - kf * t(part)
        z = r * r
        sr = r + r * z * polynomial(z, consts["sin"], t)
        cr = t(1.0) - t(0.5) * z + z * z * polynomial(z, consts["cos"], t)
    quadrant = np.array(QUADRANT, dtype=t)[k & 3]
    a, b = quadrant[..., 0], quadrant[..., 1]
    return a * sr + b * cr, a * cr - b * sr


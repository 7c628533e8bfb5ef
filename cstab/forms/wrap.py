"""The header's wrap of periodic joints: q outside its turn brought back by whole turns, derived.

A periodic joint (model.robots: continuous, or revolute with a range of a full turn or more) has
dynamics that repeat every 2π, but a header's own sine and cosine, and a grid's node coordinate,
round by amounts that grow with |q|. So every float and double header first wraps each periodic
joint the form reads (templates/wrap.c.in): inside its range [lower, upper] q is left as given
(not one operation, the same bits as before), outside it

    t = q (1/2π),  k = (int32) (t ± 1/2),  y = ((q - k H1) - k H2) - k H3     (no libm)

with 2π = H1 + H2 + H3 + e3 split so that k H1 and k H2 are exact for |k| <= 2^KBITS. The
reduction holds for |q| <= LIMIT (2^16 rad in float, 2^22 rad in double; beyond it, where
|t| >= 2^KBITS, and for NaN, the angle is taken as 0 and state_in_range() says 0). For
|q| <= LIMIT, |y| <= `magnitude` and |y - (q - 2π k)| <= `error` [rad]: the rounding of the
three subtractions and of k H3, and k times the split's own error e3, each bounded below. Every
form adds that error to the periodic angle's (computed: each angle input's; plan: each trig
basis's; grid: the node coordinate's), and takes |y| <= magnitude as the angle's size. `wrap`
evaluates the same operations in numpy, so Python's float and double modes keep the header's
bits. A fixed32 header needs none of this: its integer sincos wraps a whole int32 turn exactly
(forms/computed/fixed.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import Decimal, getcontext
from fractions import Fraction
from functools import cache

import numpy as np

getcontext().prec = 60
TWO_PI = Fraction(Decimal("6.28318530717958647692528676655900576839433879875021164194988918461563281257"))
KBITS = {"float": 14, "double": 20}  # |k| <= 2^KBITS turns taken off
PRECISION = {"float": 24, "double": 53}  # significand bits
DTYPE = {"float": np.float32, "double": np.float64}


@dataclass(frozen=True)
class Wrap:
    """The constants of one real type's wrap and what it is certified to do."""

    real: str
    inverse: float  # 1/(2π) rounded to the type
    parts: tuple[float, float, float]  # H1, H2, H3 [rad]: H1 + H2 + H3 + e3 = 2π
    limit: float  # [rad] the certified |q|
    guard: float  # the reduction runs where |q / 2π| < guard (= 2^KBITS); else the angle is 0
    magnitude: float  # [rad] bound of |y| for every |q| <= limit wrapped
    error: float  # [rad] bound of |y - (q - 2π k)| for every |q| <= limit wrapped


def _truncated(x: Fraction, bits: int) -> Fraction:
    """x cut to `bits` significant bits (towards 0): a dyadic number of that many bits."""
    e = math.floor(math.log2(x))
    scale = Fraction(2) ** (bits - 1 - e)
    return Fraction(math.floor(x * scale)) / scale


@cache
def wrap_of(real: str) -> Wrap:
    """The wrap of `real` ("float" or "double"), its bounds derived in exact rational arithmetic
    from the constants as the type holds them (u: the unit roundoff, 2^-24 or 2^-53)."""
    t = DTYPE[real]
    p, kb = PRECISION[real], KBITS[real]
    u = Fraction(1, 2**p)
    bits = p - kb - 1  # k (kb + 1 bits) times H1 or H2 (bits bits) is exact
    h1 = _truncated(TWO_PI, bits)
    h2 = _truncated(TWO_PI - h1, bits)
    h3 = Fraction(float(t(float(TWO_PI - h1 - h2))))
    e3 = abs(TWO_PI - h1 - h2 - h3)
    inverse = float(t(float(1 / TWO_PI)))
    limit = Fraction(2) ** (kb + 2)
    # |t| <= limit/2π (1 + u)^2 < 2^kb: the guard passes; |k| <= |t| + 1/2 + u (|t| + 1/2)
    rel = abs(Fraction(inverse) * TWO_PI - 1)  # 1/2π's own rounding, relative (<= u)
    tau = limit / TWO_PI
    t_max = tau * (1 + rel) * (1 + u)
    assert t_max < 2**kb
    k_max = math.floor(t_max + Fraction(1, 2) + u * (t_max + 1))
    assert k_max <= 2**kb
    # |q/2π - k| <= 1/2 + |t - q/2π| + u (|t| + 1/2): the reduced angle's size before rounding
    eps = t_max - tau + u * (t_max + Fraction(1, 2))
    r0 = TWO_PI * (Fraction(1, 2) + eps)
    # s1 = q - k H1 is exact: k H1 is, and q and k H1 are multiples of m = min(ulp(q), lowbit(H1)),
    # so s1 is exact where |s1| < 2^p m. With m = lowbit(H1): |s1| <= s1_max, far below 2^p lowbit(H1);
    # with m = ulp(q) >= 2^(floor(log2 |q|) + 1 - p): for |k| >= 2, |s1| <= |q|; for |k| = 1, |q| >= 2π - r0
    # and |s1| <= s1_max < 2^(floor(log2(2π - r0)) + 1); k = 0 leaves q as it is.
    dh = h2 + abs(h3) + e3
    s1_max = r0 + k_max * dh
    assert s1_max < 2**p * _lowbit(h1, bits)
    assert 2 * r0 <= 2 * (TWO_PI - dh) and r0 + dh < 2 ** (math.floor(math.log2(TWO_PI - r0)) + 1)
    # s2 = s1 - k H2 (k H2 exact), p3 = k H3, y = s2 - p3 round by u times their exact results' sizes
    s2 = r0 + k_max * (abs(h3) + e3)
    p3 = k_max * abs(h3)
    error = (u * (s2 + p3 + r0) + k_max * e3) / (1 - u)  # u |y| <= u (r0 + error)
    return Wrap(real, inverse, (float(h1), float(h2), float(h3)), float(limit), float(2**kb),
                _up(r0 + error), _up(error))


def _lowbit(x: Fraction, bits: int) -> Fraction:
    """The value of the lowest of `bits` significant bits of x."""
    return Fraction(2) ** (math.floor(math.log2(x)) - bits + 1)


def _up(x: Fraction) -> float:
    """The nearest double at or above x."""
    f = float(x)
    return f if Fraction(f) >= x else math.nextafter(f, math.inf)


def periodic_joints(form) -> list[int]:
    """Joints the header wraps: the periodic ones the form reads (their type is never prismatic)."""
    return [j for j in form.read_joints if form.joints[j].periodic]


def angle_size(joint, real: str) -> float:
    """[rad] the largest |q| a header of `real` computes with for a periodic `joint`: its range's
    ends (as the type rounds them) inside, the wrapped `magnitude` outside."""
    inside = max(abs(joint.lower), abs(joint.upper)) * (1 + 2.0 ** -PRECISION[real])
    return max(inside, wrap_of(real).magnitude)


def wrap(x: np.ndarray, lower: float, upper: float, dtype) -> np.ndarray:
    """x (already in `dtype`, np.float32 or np.float64) wrapped as the header of that type wraps a
    periodic joint of range [lower, upper]: the same operations in the same order, so the same bits."""
    t = np.dtype(dtype).type
    w = wrap_of("float" if t is np.float32 else "double")
    x = np.asarray(x, dtype=t)
    outside = ~((x >= t(lower)) & (x <= t(upper)))
    if not outside.any():
        return x
    with np.errstate(over="ignore", invalid="ignore"):
        s = x * t(w.inverse)
        runs = (s > -t(w.guard)) & (s < t(w.guard))
        k = np.where(runs, s + np.where(s >= 0, t(0.5), t(-0.5)), t(0)).astype(np.int32).astype(t)
        h1, h2, h3 = (t(h) for h in w.parts)
        y = ((x - k * h1) - k * h2) - k * h3
    return np.where(outside, np.where(runs, y, t(0)), x)


def wrapped(form, q: np.ndarray, dtype=np.float64) -> np.ndarray:
    """q (N, n) with each periodic joint the form reads wrapped as its header of `dtype` does."""
    joints = periodic_joints(form)
    if not joints:
        return q
    q = np.array(q, dtype=dtype)
    for j in joints:
        q[:, j] = wrap(q[:, j], form.joints[j].lower, form.joints[j].upper, dtype)
    return q

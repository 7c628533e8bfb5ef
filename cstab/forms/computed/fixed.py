"""Fixed point for MCUs without an FPU: the computed form's program in int32, certified (`--real fixed32`).

Every value of the straight-line program (program.py) becomes an int32 v with its own binary
point f: the real value is v 2^-f. f is chosen from the value's derived bound B over the
certified box (program.magnitudes: |a + b| <= |a| + |b|, |a b| = |a| |b|) so that B 2^f <= 2^30,
a bit below int32's 2^31. Then, with E the bound of a value's error (fixed minus exact):

    a * b:  (int64) a b >> (fa + fb - f)   E = Ba Eb + Bb Ea + Ea Eb + 2^-f   (the shift floors)
    a ± b:  (a >> (fa - f)) ± (b >> (fb - f))   E = Ea + Eb + 2^-f per shifted operand
    -a:     exact;  a constant c: round(c 2^f), E = 2^-(f+1)

and no overflow anywhere is proven, not sampled: every value's (B + E) 2^f, and every sum's two
shifted operands together, stay below 2^31 (checked when the plan is made; a product of two
int32 always fits an int64). Sine and cosine are integers too (templates/sincos_fixed32.c.in,
mirrored by `sincos` here bit for bit): the angle becomes a 32-bit phase (one turn = 2^32,
wrapping exactly), is reduced to |theta| <= pi/4 and a quadrant, and two Taylor polynomials in
theta^2 (to theta^9 and theta^10) give sin and cos in Q30, their error derived by the same
running analysis plus the Taylor remainder.

The header's arrays have one binary point each (q, qd, qdd in; tau, g, M, cor, C out), and
`evaluate` runs the same integer program in numpy int64, so host and target agree bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import CstabError, UnsupportedReal
from .program import ADD, MUL, NEG, Program, magnitudes
from .symbolic import input_box

HEAD = 30  # a value's bound times 2^f stays <= 2^HEAD
MAX_FRAC = 62
MAX_SHIFT = 62  # of an int64 product
MAX_OPERAND_SHIFT = 31  # of an int32 operand of a sum (C: a shift by 32 or more is undefined)
LIMIT = 2.0**31  # int32

# the integer sincos: Taylor coefficients in Q30 (sin: theta (1 + S3 u + ...), cos: 1 + C2 u + ...)
Q30 = 1 << 30
SIN_TERMS = [(-1) ** k / math.factorial(2 * k + 1) for k in range(1, 5)]  # u, u^2, u^3, u^4
COS_TERMS = [(-1) ** k / math.factorial(2 * k) for k in range(1, 6)]  # u .. u^5
SIN_COEF = [int(round(c * Q30)) for c in SIN_TERMS]
COS_COEF = [int(round(c * Q30)) for c in COS_TERMS]
TWO_PI_Q30 = int(round(2 * math.pi * Q30))  # turns (Q32) -> radians (Q30): r P >> 32
THETA_MAX = math.pi / 4 * (1 + 2.0**-20)  # |theta| after the reduction, its own error included


def frac_bits(bound: float) -> int:
    """The binary point of a value bounded by `bound`: bound 2^f <= 2^HEAD."""
    if not bound > 0:
        return HEAD
    return int(min(MAX_FRAC, math.floor(HEAD - math.log2(bound))))


@dataclass(frozen=True)
class Angle:
    """The integer sincos of angles given with `frac` fractional bits: the phase multiplier K
    and shift m (phase = x K >> m, one turn = 2^32), and the derived error of its results [1]."""

    frac: int
    K: int
    m: int
    error: float  # |computed - exact| of sin and cos, for |x| 2^-frac within the header's range

    @classmethod
    def of(cls, frac: int, largest: float) -> "Angle":
        """`largest`: the biggest |angle| [rad] the header takes (q's range plus the frame offset)."""
        C = 2.0 ** (32 - frac) / (2 * math.pi)
        m = int(math.floor(math.log2((LIMIT - 1) / C)))
        K = int(round(C * 2.0**m))
        if not 0 < K < LIMIT:
            raise CstabError(f"internal error: sincos multiplier {K} out of int32")
        x_max = largest * 2.0**frac
        phase = x_max * abs(K / 2.0**m - C) + 1.0  # units of 2^-32 turn: the multiplier's rounding, the floor
        e_theta = phase * 2 * math.pi / 2.0**32 + (2.0**29 * abs(TWO_PI_Q30 - 2 * math.pi * Q30) / 2.0**32 + 1) / Q30
        return cls(frac, K, m, sincos_error(e_theta))


def sincos_error(e_theta: float) -> float:
    """Bound of |sin, cos computed - exact| given the reduced angle's error `e_theta` [rad]: the
    running error of u = theta^2 and of both Horner sums (floors 2^-30, coefficients 2^-31),
    plus each Taylor remainder (|theta|^11 / 11!, |theta|^12 / 12!)."""
    unit = 1.0 / Q30
    t = THETA_MAX
    u, e_u = t * t, 2 * t * e_theta + e_theta**2 + unit

    def horner(coefficients: list[float]) -> tuple[float, float]:
        size, err = abs(coefficients[-1]), unit / 2  # the highest coefficient, rounded
        for c in reversed(coefficients[:-1]):
            err = u * err + size * e_u + err * e_u + unit + unit / 2
            size = u * size + abs(c)
        err = u * err + size * e_u + err * e_u + unit  # times u, plus the exact 1
        return u * size + 1.0, err

    s_size, s_err = horner(SIN_TERMS)
    sin_err = t * s_err + s_size * e_theta + s_err * e_theta + unit + t**11 / math.factorial(11)
    _, c_err = horner(COS_TERMS)
    cos_err = c_err + t**12 / math.factorial(12)
    return max(sin_err, cos_err)


def sincos(x: np.ndarray, angle: Angle) -> tuple[np.ndarray, np.ndarray]:
    """(sin, cos) in Q30 of int angles x (Q angle.frac), as the header computes them, bit for bit."""
    x = np.asarray(x, dtype=np.int64)
    phase = ((x * angle.K) >> angle.m) & 0xFFFFFFFF
    w = (phase + (1 << 29)) & 0xFFFFFFFF
    quadrant = w >> 30
    r = (w & 0x3FFFFFFF) - (1 << 29)
    theta = (r * TWO_PI_Q30) >> 32
    u = (theta * theta) >> 30
    s = np.full_like(u, SIN_COEF[-1])
    for c in reversed(SIN_COEF[:-1]):
        s = ((u * s) >> 30) + c
    s = ((u * s) >> 30) + Q30
    s = (theta * s) >> 30
    c = np.full_like(u, COS_COEF[-1])
    for k in reversed(COS_COEF[:-1]):
        c = ((u * c) >> 30) + k
    c = ((u * c) >> 30) + Q30
    sin = np.select([quadrant == 0, quadrant == 1, quadrant == 2], [s, c, -s], -c)
    cos = np.select([quadrant == 0, quadrant == 1, quadrant == 2], [c, -s, -c], s)
    return sin, cos


@dataclass(frozen=True)
class Fixed:
    """A program's fixed-point plan: every value's binary point and shifts, its constants as
    int32, the outputs' common binary point and the derived error bound of each output."""

    frac: np.ndarray  # (values,) binary point of each value (inputs first)
    const_frac: np.ndarray  # (C,) of each constant
    const_int: np.ndarray  # (C,) int64: round(c 2^f)
    shift0: np.ndarray  # (T,) right shift of operand 0 (mul: of the product), or -1: operand dropped
    shift1: np.ndarray  # (T,) right shift of operand 1 (add, sub), or -1: dropped
    out_frac: int  # the output array's binary point
    error: np.ndarray  # (O,) bound of |fixed output - exact output| [the output's unit]
    out_dropped: np.ndarray  # (O,) bool: outputs more than 31 bits below the array's point, written as 0

    def operand_frac(self, k: int) -> int:
        return int(self.frac[k]) if k >= 0 else int(self.const_frac[-1 - k])


def plan(program: Program, bounds: np.ndarray, input_frac: np.ndarray, input_error: np.ndarray) -> Fixed:
    """The fixed-point plan of `program` whose inputs are bounded by `bounds`, given with
    `input_frac` fractional bits and errors `input_error`; refuses (CstabError) where a value
    could overflow."""
    size = magnitudes(program, bounds)
    n_in = program.n_inputs
    frac = np.empty(n_in + program.size, dtype=np.int64)
    frac[:n_in] = input_frac
    err = np.zeros(n_in + program.size)
    err[:n_in] = input_error
    const_frac = np.array([frac_bits(abs(c)) for c in program.constants], dtype=np.int64)
    const_int = np.array([int(round(c * 2.0**f)) for c, f in zip(program.constants, const_frac)], dtype=np.int64)
    const_err = 2.0 ** (-const_frac - 1.0)
    csize = np.abs(program.constants)
    shift0 = np.zeros(program.size, dtype=np.int64)
    shift1 = np.zeros(program.size, dtype=np.int64)

    def fetch(k: int) -> tuple[float, float, int]:
        return (size[k], err[k], int(frac[k])) if k >= 0 else (csize[-1 - k], const_err[-1 - k], int(const_frac[-1 - k]))

    for t, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        v = n_in + t
        ba, ea, fa = fetch(a)
        if op == NEG:
            frac[v], err[v] = fa, ea
            continue
        bb, eb, fb = fetch(b)
        if op == MUL:
            f = frac_bits(size[v])
            s = fa + fb - f
            if s < 0:
                f, s = fa + fb, 0  # a product of small values: kept exactly
            if s > MAX_SHIFT:
                raise CstabError(f"internal error: fixed-point product shift {s} at value {v}")
            frac[v], shift0[t] = f, s
            err[v] = ba * eb + bb * ea + ea * eb + (2.0**-f if s else 0.0)
        else:
            f = frac_bits(size[v])
            f = min(f, fa, fb)
            total = 0.0
            for which, (bx, ex, fx) in enumerate(((ba, ea, fa), (bb, eb, fb))):
                s = fx - f
                shifts = shift0 if which == 0 else shift1
                if s > MAX_OPERAND_SHIFT:  # below the result's last bit by far: left out, its size in the error
                    shifts[t] = -1
                    total += bx + ex
                else:
                    shifts[t] = s
                    total += ex + (2.0**-f if s else 0.0)
            frac[v], err[v] = f, total
            if (ba + ea + bb + eb) * 2.0**f + 2 >= LIMIT:
                raise CstabError(f"fixed32: a sum could overflow at value {v}")
        if (size[v] + err[v]) * 2.0 ** frac[v] >= LIMIT:
            raise CstabError(f"fixed32: value {v} could overflow (bound {size[v]:.3g}, error {err[v]:.3g})")
    outs = [k for k in program.outputs.tolist() if k != Program.ZERO]
    out_frac = min([HEAD] + [min(f, frac_bits(b + e)) for b, e, f in map(fetch, outs)])
    error = np.zeros(len(program.outputs))
    dropped = np.zeros(len(program.outputs), dtype=bool)
    for col, k in enumerate(program.outputs.tolist()):
        if k == Program.ZERO:
            continue
        b, e, f = fetch(k)
        if k >= 0 and f - out_frac > MAX_OPERAND_SHIFT:  # below the array's last bit: 0, its size the error
            dropped[col], error[col] = True, b + e
        else:
            error[col] = e + (2.0**-out_frac if f > out_frac else 0.0)
    return Fixed(frac, const_frac, const_int, shift0, shift1, int(out_frac), error, dropped)


def live(program: Program, fixed: Fixed) -> np.ndarray:
    """(inputs + T,) bool: the inputs and instructions an output still reads once the operands
    below their sum's (or the output's) last bit are left out (the header emits only these)."""
    n_in = program.n_inputs
    needed = np.zeros(n_in + program.size, dtype=bool)
    needed[[k for k, gone in zip(program.outputs.tolist(), fixed.out_dropped) if k >= 0 and not gone]] = True
    for t in range(program.size - 1, -1, -1):
        if not needed[n_in + t]:
            continue
        op, a, b = int(program.op[t]), int(program.arg0[t]), int(program.arg1[t])
        reads = [a] if op == NEG else [a, b] if op == MUL else \
            [k for k, s in ((a, fixed.shift0[t]), (b, fixed.shift1[t])) if s >= 0]
        for k in reads:
            if k >= 0:
                needed[k] = True
    return needed


def evaluate(program: Program, fixed: Fixed, inputs: np.ndarray) -> np.ndarray:
    """(N, O) int64 outputs (binary point fixed.out_frac) of the integer program at int inputs
    (N, n_inputs), every operation as the header's C performs it."""
    inputs = np.asarray(inputs, dtype=np.int64)
    values: list[np.ndarray] = list(inputs.T)
    const = fixed.const_int

    def fetch(k: int):
        return values[k] if k >= 0 else np.int64(const[-1 - k])

    zero = np.zeros(inputs.shape[0], dtype=np.int64)
    for t, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        x = fetch(a)
        if op == NEG:
            values.append(-x + zero)
        elif op == MUL:
            values.append(((x * fetch(b)) >> int(fixed.shift0[t])) + zero)
        else:
            s0, s1 = int(fixed.shift0[t]), int(fixed.shift1[t])
            left = zero if s0 < 0 else x >> s0
            right = zero if s1 < 0 else fetch(b) >> s1
            values.append(left + right if op == ADD else left - right)
    out = np.zeros((inputs.shape[0], len(program.outputs)), dtype=np.int64)
    for col, k in enumerate(program.outputs.tolist()):
        if k != Program.ZERO and not fixed.out_dropped[col]:
            out[:, col] = fetch(k) >> (fixed.operand_frac(k) - fixed.out_frac)
    return out


@dataclass(frozen=True)
class Formats:
    """The header's arrays' binary points: q [rad or m], qd, qdd in; and the integer sincos."""

    q: int
    qd: int
    qdd: int
    angle: Angle
    offsets: np.ndarray  # (n,) int64: each frame offset [rad] in q's binary point


def formats(form) -> Formats:
    """Binary points of the inputs from the joints' ranges (plus the frames' offsets), velocity
    limits and acceleration bounds: the largest of each array within 2^30."""
    joints = form.joints
    offsets = np.asarray(form.offsets, dtype=float)
    largest = max([max(abs(j.lower), abs(j.upper)) + (abs(o) if j.type != "prismatic" else 0.0)
                   for j, o in zip(joints, offsets)] + [1.0])
    fq = frac_bits(largest)
    fqd = frac_bits(max(j.velocity for j in joints))
    fqdd = frac_bits(max(j.acceleration for j in joints))
    # the largest |q + offset| the integer sincos takes: a bounded joint's range; a periodic one's
    # any int32 q (its phase wraps a turn exactly, so in_range() does not check it)
    angles = [(2.0 ** (31 - fq) if j.periodic else max(abs(j.lower), abs(j.upper))) + abs(o)
              for j, o in zip(joints, offsets) if j.type != "prismatic"]
    angle = Angle.of(fq, max(angles + [1.0]))
    return Formats(fq, fqd, fqdd, angle, np.round(offsets * 2.0**fq).astype(np.int64))


def inputs_of(form, fmt: Formats) -> tuple[np.ndarray, np.ndarray]:
    """(binary point, error bound) of each of the program's 4n inputs: cos and sin in Q30 off by
    the integer sincos' error plus q's and the offset's rounding to their binary point (sin and
    cos change by at most the angle's change), a prismatic q, qd and qdd by their rounding."""
    n = form.dof
    frac = np.zeros(4 * n, dtype=np.int64)
    error = np.zeros(4 * n)
    for i, j in enumerate(form.joints):
        if j.type == "prismatic":
            frac[2 * i : 2 * i + 2] = fmt.q
            error[2 * i] = 2.0 ** (-fmt.q - 1)
        else:
            frac[2 * i : 2 * i + 2] = HEAD
            error[2 * i : 2 * i + 2] = fmt.angle.error + 2 * 2.0 ** (-fmt.q - 1)
    frac[2 * n : 3 * n], error[2 * n : 3 * n] = fmt.qd, 2.0 ** (-fmt.qd - 1)
    frac[3 * n :], error[3 * n :] = fmt.qdd, 2.0 ** (-fmt.qdd - 1)
    return frac, error


def to_fixed(x: np.ndarray, frac: int) -> np.ndarray:
    """Real values [rad, m, /s, /s²] as int64 with `frac` fractional bits, rounded to nearest, ties
    away from zero: the header's CSTAB_<NAME>_TO_FIXED, (int32_t)(x 2^frac + (x < 0 ? -0.5 : 0.5)),
    to the bit (x 2^frac is exact, and the sum rounds symmetrically in sign)."""
    scaled = np.asarray(x, dtype=float) * 2.0**frac
    return (np.sign(scaled) * np.floor(np.abs(scaled) + 0.5)).astype(np.int64)


def program_inputs(form, fmt: Formats, q, qd, qdd) -> np.ndarray:
    """(N, 4n) int64 inputs of the fixed program: cos and sin of q + offset by the integer sincos,
    a prismatic q, qd and qdd in their binary points."""
    n = form.dof
    qi, qdi, qddi = to_fixed(q, fmt.q), to_fixed(qd, fmt.qd), to_fixed(qdd, fmt.qdd)
    x = np.zeros((qi.shape[0], 4 * n), dtype=np.int64)
    for i, j in enumerate(form.joints):
        if j.type == "prismatic":
            x[:, 2 * i] = qi[:, i]
        else:
            s, c = sincos(qi[:, i] + fmt.offsets[i], fmt.angle)
            x[:, 2 * i], x[:, 2 * i + 1] = c, s
    x[:, 2 * n : 3 * n], x[:, 3 * n :] = qdi, qddi
    return x


def fixed_plan(form, part: str) -> Fixed:
    """The fixed-point plan of the form's `part` program (cached on the form)."""
    cache = form.__dict__.setdefault("_fixed_plans", {})
    if part not in cache:
        refuse_friction(form)
        fmt = formats(form)
        bounds, _ = input_box(form, form.offsets)
        frac, error = inputs_of(form, fmt)
        program = form.program if part == "torque" else form.parts[part]
        cache[part] = plan(program, bounds, frac, error)
    return cache[part]


def run(form, part: str, q, qd, qdd) -> np.ndarray:
    """(N, O) the part's outputs [their units] as the fixed32 header computes them, bit for bit,
    at real states rounded to the header's binary points."""
    fixed = fixed_plan(form, part)
    program = form.program if part == "torque" else form.parts[part]
    out = evaluate(program, fixed, program_inputs(form, formats(form), q, qd, qdd))
    return out.astype(np.float64) * 2.0**-fixed.out_frac


def refuse_friction(form) -> None:
    if form.provenance.friction is not None:
        raise UnsupportedReal(" fixed32: a fitted robot's friction (its smooth sign divides) is not in fixed "
                              "point; use --real float or double", "real")


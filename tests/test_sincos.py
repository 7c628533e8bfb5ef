"""The header's own sine and cosine (templates/sincos_<real>.c.in, no libm): within what every
certified bound charges for them (SINCOS_ULPS units of roundoff, and SINCOS_REDUCTION's more per
radian where the reduction's products round) of the exact values, at dense and worst-case angles;
the C and its numpy mirror (forms/computed/sincos.py) the same bits, as C and as C++; and under
-ffast-math, which may fold double's rounding of x 2/pi away, still sin and cos (the bounds
assume IEEE arithmetic in the order written, which -ffast-math does not keep)."""

from __future__ import annotations

import decimal
import functools
import shutil
import subprocess

import numpy as np
import pytest
from cbuild import C_FLAGS, CXX_FLAGS

from cstab.forms.computed.computation import SINCOS_ULPS, UNIT_ROUNDOFF, sincos_error
from cstab.forms.computed.sincos import header_sincos
from cstab.resources import render

LIMIT = 1e5  # [rad] the templates' documented range
_PI = decimal.Decimal("3.14159265358979323846264338327950288419716939937510582097494459230781640628620899863")


def _exact(x: float) -> tuple[float, float]:
    """(sin x, cos x) of the binary value x [rad], to 60 digits, rounded to double."""
    with decimal.localcontext() as ctx:
        ctx.prec = 60
        d = decimal.Decimal(float(x))  # exact: every double is a finite decimal
        turns = (d / (2 * _PI)).to_integral_value(rounding=decimal.ROUND_HALF_EVEN)
        r = d - turns * 2 * _PI
        s = c = decimal.Decimal(0)
        term, k = decimal.Decimal(1), 0  # r^k / k!, added to cos (k even) or sin (k odd) with its sign
        while k < 4 or abs(term) > decimal.Decimal("1e-70"):
            if k % 4 == 0:
                c += term
            elif k % 4 == 1:
                s += term
            elif k % 4 == 2:
                c -= term
            else:
                s -= term
            k += 1
            term = term * r / k
        return float(s), float(c)


def _angles(dtype) -> np.ndarray:
    """Seeded angles over the range, near 0, and at the reduction's edges: x 2/pi at half
    integers (|r| = pi/4, the polynomials' ends, and the rounding's ties) and at integers
    (r near 0), each a few units in the last place either side."""
    rng = np.random.default_rng(53)
    eps = np.finfo(dtype).eps
    edges = np.concatenate([(np.arange(-40, 41) + 0.5) * (np.pi / 2), np.arange(-40, 41) * (np.pi / 2),
                            (np.array([1, 7, 99, 1001, 30001, 63661]) + 0.5) * (np.pi / 2)])
    near = (edges[:, None] * (1 + eps * np.arange(-3, 4))[None, :]).ravel()
    x = np.concatenate([rng.uniform(-LIMIT, LIMIT, 1500), rng.uniform(-4 * np.pi, 4 * np.pi, 1500), near,
                        [0.0, -0.0, 1e-300, -1e-30, 1e-8, 0.5, -0.78539816339744828, 0.78539816339744839]])
    return x.astype(dtype)


@functools.cache
def _reference(dtype) -> tuple[np.ndarray, np.ndarray]:
    """(_angles(dtype), their exact (sin, cos) (N, 2)), computed once a test process."""
    x = _angles(dtype)
    return x, np.array([_exact(float(v)) for v in x])


@pytest.mark.parametrize("real", ["double", "float"])
def test_header_sincos_stays_within_its_charged_error_of_the_exact_values(real):
    dtype = np.float64 if real == "double" else np.float32
    x, exact = _reference(dtype)
    s, c = header_sincos(x, dtype)
    error = np.maximum(np.abs(s.astype(np.float64) - exact[:, 0]), np.abs(c.astype(np.float64) - exact[:, 1]))
    unit = UNIT_ROUNDOFF[real]
    charged = sincos_error(real, np.abs(x.astype(np.float64)), summed=False)  # what the bounds charge an exact x
    assert np.all(error <= charged), float(np.max(error / charged))
    small = np.abs(x) < 1000  # where every product of the reduction is exact: SINCOS_ULPS alone
    assert float(error[small].max()) <= SINCOS_ULPS * unit
    assert float(error.max()) > 0.05 * unit  # a real measurement, not a copy of the reference


def _program(t: str) -> str:
    """A C program printing (%a) the sin and cos of real type `t` of each number read."""
    return "\n".join(["#include <stdint.h>", "#include <stdio.h>", "#include <stdlib.h>",
                      render(f"sincos_{t}.c.in", p="cstab_s"), "int main(void)", "{", "    char word[64];",
                      "    while (scanf(\"%63s\", word) == 1) {",
                      f"        {t} s, c; cstab_s_sincos(({t})strtod(word, NULL), &s, &c);",
                      "        printf(\"%a %a\\n\", (double)s, (double)c);", "    }", "    return 0;", "}", ""])


def _run(tmp_path, real: str, lang: str, flags: list[str], x: np.ndarray, tag: str = "") -> np.ndarray:
    """_program(real) compiled as `lang` with `flags`, run on x: (N, 2) its sin and cos."""
    source = tmp_path / f"sincos_{real}.{'c' if lang == 'c' else 'cpp'}"
    source.write_text(_program(real))
    exe = tmp_path / f"sincos_{real}_{lang}{tag}"
    compiler = shutil.which("cc" if lang == "c" else "c++") or ("cc" if lang == "c" else "c++")
    subprocess.run([compiler, *flags, str(source), "-o", str(exe)], check=True, capture_output=True, text=True,
                   timeout=120)
    text = "\n".join(float(v).hex() for v in x) + "\n"
    out = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True, timeout=60).stdout
    return np.array([[float.fromhex(w) for w in line.split()] for line in out.strip().splitlines()])


@pytest.mark.parametrize("real", ["double", "float"])
def test_the_c_sincos_computes_its_numpy_mirrors_bits_in_c_and_cpp(tmp_path, real):
    dtype = np.float64 if real == "double" else np.float32
    x, _ = _reference(dtype)
    s, c = header_sincos(x, dtype)
    mirror = np.stack([s, c], axis=1).astype(np.float64)
    for lang, flags in (("c", C_FLAGS), ("c++", CXX_FLAGS)):
        got = _run(tmp_path, real, lang, flags, x)
        assert np.array_equal(got, mirror), lang


def test_double_sincos_under_fast_math_rounds_through_an_integer_and_is_still_sin_and_cos(tmp_path):
    x, exact = _reference(np.float64)
    got = _run(tmp_path, "double", "c", [*C_FLAGS, "-ffast-math"], x, tag="_fast_math")
    # reassociated, k pi/2 is no longer taken away in two exact parts: off by about |x| u, not by 1
    assert np.all(np.abs(got - exact) <= ((SINCOS_ULPS + 2 * np.abs(x)) * UNIT_ROUNDOFF["double"])[:, None])

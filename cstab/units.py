"""Quantities as people read them: sizes in bytes [B, KiB, MiB, GiB]."""

from __future__ import annotations

import math


def human_size(nbytes: float) -> str:
    """1536 -> '1.5 KiB'."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if nbytes < 1024 or unit == "TiB":
            return f"{int(nbytes)} B" if unit == "B" else f"{nbytes:.1f} {unit}"
        nbytes /= 1024
    return f"{nbytes:.1f} TiB"


def upward(bound: float, digits: int = 3) -> str:
    """A bound as printed: `digits` significant digits, rounded up (0.001881597 -> '0.00189'),
    so that a printed bound is never below the certified one; 0 and inf as they are."""
    from decimal import ROUND_CEILING, Decimal

    value = float(bound)
    nearest = f"{value:.{digits}g}"
    if value == 0.0 or not math.isfinite(value) or float(nearest) >= value:  # reads back as no less
        return nearest
    exact = Decimal(value)
    step = Decimal(1).scaleb(exact.adjusted() - digits + 1)
    rounded = float(exact.quantize(step, rounding=ROUND_CEILING))
    text = f"{rounded:.{digits}g}"
    return text if float(text) >= value else f"{math.nextafter(rounded, math.inf):.{digits + 1}g}"


def downward(bound: float, digits: int = 3) -> str:
    """A lower bound as printed: `digits` significant digits, rounded down (0.01582 -> '0.0158'), so that
    a printed lower bound is never above the certified one."""
    text = upward(-float(bound), digits)
    return text[1:] if text.startswith("-") else ("0" if float(text) == 0.0 else "-" + text)


def per_joint(joints, bounds, digits: int = 3) -> str:
    """'j1 0.0123, j2 4.56e-05, ...': each joint's bound rounded up (upward)."""
    return ", ".join(f"{j.name} {upward(b, digits)}" for j, b in zip(joints, bounds))

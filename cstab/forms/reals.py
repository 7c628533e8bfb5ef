"""The real types a form's header computes in (`--real`): each one definition (`Real`).

A real type says what a header's numbers are (its C type, the bytes of a stored number, how a
literal is printed so that it reads back exactly), what one of its operations may cost (the unit
roundoff u: fl(a op b) = (a op b)(1 + d), |d| <= u [1]; none for fixed32, whose binary points
are chosen per value: forms/computed/fixed.py) and which form families emit it (fixed32: the
computed forms only, a table's or plan's sums are float or double). Everything that computes a
unit roundoff or checks whether a family supports a real type reads it here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Real:
    """One real type of the headers."""

    name: str  # as --real spells it
    c_type: str  # the C type of the header's <name>_real
    itemsize: int  # [bytes] of a stored number
    dtype: type | None = None  # numpy's type of the same arithmetic (None: integers in binary points)
    digits: str = ""  # format of a literal that reads back as the same number of this type
    suffix: str = ""  # of a C literal
    families: tuple[str, ...] | None = None  # form kinds that emit it (None: every family)

    @property
    def unit(self) -> float:
        """Unit roundoff u [1] of one operation (half the machine epsilon); a floating type's only."""
        if self.dtype is None:
            raise ValueError(f"{self.name} is fixed point: its rounding is bounded per value (forms/computed/fixed.py)")
        return float(np.finfo(self.dtype).eps) / 2

    @property
    def floating(self) -> bool:
        return self.dtype is not None

    def supports(self, kind: str) -> bool:
        """Does the form family of `kind` ("grid", "plan", "compute") emit headers in this type?"""
        return self.families is None or kind in self.families


REALS: dict[str, Real] = {r.name: r for r in (
    Real("float", "float", 4, np.float32, ".9g", "f"),
    Real("double", "double", 8, np.float64, ".17g", ""),
    Real("fixed32", "int32_t", 4, families=("compute",)),
)}
FLOATING = tuple(name for name, r in REALS.items() if r.floating)  # the types numpy evaluates in: float, double


def unit_roundoff(real: str) -> float:
    """u [1] of `real` ("float" or "double")."""
    return REALS[real].unit

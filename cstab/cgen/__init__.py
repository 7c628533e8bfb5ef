"""C99 single headers for every form: `generate(form)` returns the header's text.

One module per form (grid.py, plan.py, compute.py) fills the skeleton in header.py, whose
whole-file template is templates/header.h.in; sums.py writes the torque sum that grids and
plans share. The functions below dispatch on the form's class, once.
"""

from __future__ import annotations

from functools import singledispatch

import numpy as np

from ..computation import Computation
from ..form import Form
from ..lazy import LazyTable
from ..plan import Plan
from ..table import Table
from . import compute, grid, plan
from .header import REALS, c_name, check_name, check_real, header_bytes, literal

__all__ = ["REALS", "c_name", "check_name", "generate", "header_bytes", "header_rounding", "literal",
           "operation_count"]

_GENERATE = singledispatch(lambda form, *args: _unsupported(form))
_OPERATIONS = singledispatch(lambda form, *args: _unsupported(form))
_ROUNDING = singledispatch(lambda form, *args: _unsupported(form))
for cls, module in ((Table, grid), (Plan, plan), (Computation, compute)):
    _GENERATE.register(cls, module.generate)
    _OPERATIONS.register(cls, module.operation_count)
_OPERATIONS.register(LazyTable, grid.operation_count)
_ROUNDING.register(Table, grid.rounding)
_ROUNDING.register(Plan, lambda form, real, interp: plan.rounding(form, real))


def _unsupported(form):
    raise TypeError(f"cstab has no C generator for a {type(form).__name__}")


def generate(form: Form, name: str | None = None, real: str = "float", interp: str = "linear",
             filename: str | None = None) -> str:
    """The whole header for `form`: C99, freestanding, byte-reproducible. `interp` is a grid's."""
    check_real(real)
    return _GENERATE(form, check_name(name) if name else c_name(form.robot), real, interp, filename)


def operation_count(form: Form, interp: str = "linear", real: str = "float") -> dict[str, int]:
    """Multiplications and additions per call of the emitted cstab_<name>_torque."""
    return _OPERATIONS(form, interp, real)


def header_rounding(form: Form, real: str, interp: str) -> np.ndarray:
    """(n,) derived bound of what computing a grid or plan header in `real` adds [N·m or N]."""
    return _ROUNDING(form, real, interp)

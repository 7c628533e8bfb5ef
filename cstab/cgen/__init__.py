"""C99 single headers for every form: `generate(form)` returns the header's text.

The skeleton every form fills is header.py (its whole-file template is templates/header.h.in);
sums.py writes the torque sum that grids and plans share. Each form family writes its own
body (cstab/forms/<family>/c.py) and registers it here with `register`, so this package
knows no form class: the functions below look the form's class up, once.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import singledispatch

import numpy as np

from ..forms import load_families
from .header import REALS, c_name, check_name, check_real, header_bytes, literal

__all__ = ["REALS", "c_name", "check_name", "generate", "header_bytes", "header_rounding", "literal",
           "operation_count", "register"]

_GENERATE = singledispatch(lambda form, *args: _unsupported(form))
_OPERATIONS = singledispatch(lambda form, *args: _unsupported(form))
_ROUNDING = singledispatch(lambda form, *args: _unsupported(form))


def register(cls: type, *, generate: Callable | None = None, operation_count: Callable | None = None,
             rounding: Callable | None = None) -> None:
    """The C emitter of the form class `cls` (its subclasses too): `generate(form, name, real, interp,
    filename) -> str`, `operation_count(form, interp, real) -> dict` and, for forms whose header
    rounding is bounded apart from the form, `rounding(form, real, interp) -> (n,) [N·m or N]`."""
    for table, fn in ((_GENERATE, generate), (_OPERATIONS, operation_count), (_ROUNDING, rounding)):
        if fn is not None:
            table.register(cls, fn)


def _unsupported(form):
    raise TypeError(f"cstab has no C generator for a {type(form).__name__}")


def generate(form, name: str | None = None, real: str = "float", interp: str = "linear",
             filename: str | None = None) -> str:
    """The whole header for `form`: C99, freestanding, byte-reproducible. `interp` is a grid's."""
    check_real(real)
    load_families()
    return _GENERATE(form, check_name(name) if name else c_name(form.robot), real, interp, filename)


def operation_count(form, interp: str = "linear", real: str = "float") -> dict[str, int]:
    """Multiplications and additions per call of the emitted cstab_<name>_torque."""
    load_families()
    return _OPERATIONS(form, interp, real)


def header_rounding(form, real: str, interp: str) -> np.ndarray:
    """(n,) derived bound of what computing a grid or plan header in `real` adds [N·m or N]."""
    load_families()
    return _ROUNDING(form, real, interp)

"""C99 single headers for every form: `generate(form)` returns the header's text.

The skeleton every form fills is header.py (its whole-file template is templates/header.h.in);
sums.py writes the torque sum that grids and plans share. Each form family writes its own
body (cstab/forms/<family>/c.py) and registers it here with `register`, so this package
knows no form class: the functions below look the form's class up, once.

An evaluation is (interpolation, real type): `interp` is a grid's interpolation (nearest, linear,
cubic; a plan's and a computed form's is exact), `real` the header's number type (float, double,
fixed32); every function that takes both takes them by keyword.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import singledispatch

import numpy as np

from ..errors import InputError, PartError, UnsupportedReal
from ..forms import load_families
from ..forms import parts as registry
from ..forms.reals import REALS as REAL_TYPES
from .header import (
    REALS,
    c_name,
    check_name,
    check_real,
    header_bytes,
    literal,
    register_frames,
)

__all__ = ["REALS", "c_name", "check_name", "check_parts", "default_parts", "generate", "header_bound",
           "header_bytes", "header_loaded", "header_parts", "header_rounding", "literal", "operation_count", "register",
           "register_frames"]

_GENERATE = singledispatch(lambda form, *args: _unsupported(form))
_OPERATIONS = singledispatch(lambda form, *args: _unsupported(form))
_ROUNDING = singledispatch(lambda form, *args: _unsupported(form))


def register(cls: type, *, generate: Callable | None = None, operation_count: Callable | None = None,
             rounding: Callable | None = None) -> None:
    """The C emitter of the form class `cls` (its subclasses too): `generate(form, name, real, interp,
    filename, parts) -> str` (a function for each primitive part of `parts`, forms/parts.py),
    `operation_count(form, interp=, real=, part=) -> dict` and, for forms whose header rounding is
    bounded apart from the form, `rounding(form, real=, interp=, part=) -> (n,) [N·m or N]`: called
    by keyword."""
    for table, fn in ((_GENERATE, generate), (_OPERATIONS, operation_count), (_ROUNDING, rounding)):
        if fn is not None:
            table.register(cls, fn)


def _unsupported(form):
    raise TypeError(f"cstab has no C generator for a {type(form).__name__}")


def generate(form, name: str | None = None, *, real: str = "float", interp: str = "linear",
             filename: str | None = None, parts: tuple[str, ...] | None = None) -> str:
    """The whole header for `form`: C99, freestanding, byte-reproducible, with a function for each
    of `parts` (forms/parts.py; by default every part `real` has) and for the parts these are
    derived from. `interp` is a grid's."""
    check_real(real)
    asked = parts
    parts = default_parts(real) if parts is None else parts
    check_parts(parts)
    frames = tuple(p for p in registry.FRAME_PARTS if p in parts)
    kinematics = getattr(form, "kinematics", None)
    if asked is not None and frames and kinematics is None:
        raise PartError(f" {','.join(frames)}: this {form.kind} form carries no frames; build it with --frame NAME "
                        "(the tip frame by default)", value=frames)
    if asked is None and kinematics is not None:  # by default, the frames' parts every frame has in `real`
        frames = tuple(p for p in frames if all(real in kinematics.reals(f, p) for f in range(len(kinematics.frames))))
    parts = tuple(p for p in parts if p not in registry.FRAME_PARTS)
    unsupported = [p for p in parts if real not in registry.part(p).reals]
    if unsupported:
        raise PartError(f" {','.join(unsupported)}: not computed in {real}; use --real "
                        + " or ".join(registry.part(unsupported[0]).reals), value=tuple(unsupported))
    parts = registry.closure(parts) + frames
    load_families()
    name = check_name(name) if name else c_name(form.robot)
    text = _GENERATE(form, name, real, interp, filename, tuple(parts))
    if getattr(form, "payload_basis", None) is None:
        return text
    if not REAL_TYPES[real].floating:
        raise UnsupportedReal(": the loaded functions are float or double; use --real float or double", "payload")
    from . import loaded

    loadable = tuple(p for p in parts if p not in frames and registry.part(p).loadable)
    before, after = loaded.sections(
        form, name, real, loadable,
        lambda point, prefix, kept: _GENERATE(point, prefix, real, interp, f"{prefix}.h", tuple(kept)),
        header_loaded(form, interp=interp, real=real),
        registry.derived_loaded(p for p in parts if p not in frames and real in registry.part(p).reals))
    return before + text + after


def default_parts(real: str) -> tuple[str, ...]:
    """The parts a header in `real` holds unless --parts says otherwise: every one it has."""
    return tuple(p.name for p in registry.parts() if real in p.reals) + tuple(registry.FRAME_PARTS)


def header_loaded(form, *, interp: str = "linear", real: str = "float") -> dict[str, np.ndarray] | None:
    """Part -> (n,) the certified error of the header's <part>_loaded in `real` over the payload box,
    for a grid or plan built with --payload (forms/payload.py; a computed form's: certified_loaded);
    a derived part's (mass_matrix_inverse, forward_dynamics) from those, for a physical load."""
    from ..forms.payload import header_loaded_bounds

    load_families()
    mode = interp if interp in form.modes else form.modes[0]
    out = header_loaded_bounds(form, real, mode, lambda f, part: _ROUNDING(f, real=real, interp=mode, part=part))
    return None if out is None else form.with_derived(out, mode, loaded=True, unit=REAL_TYPES[real].unit)


def check_parts(parts) -> None:
    known = registry.names() + tuple(registry.FRAME_PARTS)
    unknown = [part for part in parts if part not in known]
    if unknown or not parts:
        raise InputError(f" {','.join(parts)}: choose among {', '.join(known)}", "parts")


def operation_count(form, part: str = "torque", *, interp: str = "linear", real: str = "float") -> dict[str, int]:
    """Multiplications and additions per call of the emitted cstab_<name>_<part> (the torque's by default)."""
    load_families()
    p = registry.part(registry.base_name(part))
    if p.derived:  # its dependencies' functions (loaded, for its loaded one), then its own arithmetic
        suffix = registry.LOADED if part.endswith(registry.LOADED) else ""
        counts = [operation_count(form, d + suffix, interp=interp, real=real) for d in p.depends] + [p.operations(form.dof)]
        return {k: sum(c[k] for c in counts) for k in ("multiplications", "additions")}
    basis = getattr(form, "payload_basis", None)
    if basis is not None and part.endswith(registry.LOADED):
        from . import loaded

        base = registry.base_name(part)
        return loaded.operation_count(form, [_OPERATIONS(f, interp=interp, real=real, part=base) for f in basis.forms],
                                      _OPERATIONS(form, interp=interp, real=real, part=base), base)
    return _OPERATIONS(form, interp=interp, real=real, part=part)


def header_rounding(form, part: str = "torque", *, interp: str, real: str) -> np.ndarray:
    """(n,) derived bound of what a header's `part` in `real` adds to the form's own bound [N·m or N,
    or the part's per-row measure]: its rounding for grids and plans (evaluated in float64 in
    Python), a fitted robot's friction rounding for computed forms (rounded as the header already)."""
    load_families()
    return _ROUNDING(form, real=real, interp=interp, part=part)


def header_parts(form, *, interp: str = "linear", real: str = "float") -> dict[str, np.ndarray] | None:
    """Part -> (rows,) the certified bound of each part's function in a `real` header of `form`
    (the form's bound in the mode the header evaluates plus header_rounding; a derived part's from
    those, its own rounding in `real` included), as the header's comment prints them; None where
    the form has no derived bound."""
    from .header import derived_parts

    load_families()
    mode = real if real in form.modes else interp if interp in form.modes else form.modes[0]
    own = form.certified_parts(mode)
    if own is None:
        return None
    primitive = registry.primitive()
    bounds = {part: b + _ROUNDING(form, real=real, interp=mode, part=part) for part, b in own.items()
              if part in primitive}
    return derived_parts(form, "", real, interp, {part: "" for part in bounds}, bounds, registry.names())[1]


def header_bound(form, *, interp: str = "linear", real: str = "float") -> np.ndarray | None:
    """(n,) the certified torque error of `form`'s header in `real` [N·m or N]: the form's bound in
    the mode the header evaluates (a grid's interpolation, a plan's exact sums, a computed form's
    real type) plus what the header adds to it (header_rounding), where the form says; None
    where the form has no derived bound."""
    load_families()
    mode = real if real in form.modes else interp if interp in form.modes else None
    bound = form.certified_error(mode)
    if bound is None:
        return None
    if _ROUNDING.dispatch(type(form)) is not _ROUNDING.dispatch(object):
        bound = bound + _ROUNDING(form, real=real, interp=form.mode(mode), part="torque")
    return bound

"""The header skeleton every form shares: names, literals, provenance rows, in_range(), the template.

templates/header.h.in is the whole file; each form family's C emitter (cstab/forms/<family>/c.py)
fills its form-specific slots, and `skeleton` fills the rest the same way for every form.
"""

from __future__ import annotations

import re

import numpy as np

from ..errors import OptionError
from ..forms.base import Form
from ..resources import render
from ..version import __version__

REALS = {"float": (np.float32, ".9g", "f"), "double": (np.float64, ".17g", "")}
# Operations of one call of the header's own sincos (templates/sincos_<real>.c.in): argument
# reduction, the two minimax polynomials, and the branchless quadrant.
SINCOS_OPERATIONS = {"double": {"multiplications": 23, "additions": 18},
                     "float": {"multiplications": 18, "additions": 13}}
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def c_name(text: str) -> str:
    """A lower-case C identifier made from a robot name ('UR5-e' -> 'ur5_e', '2dof' -> 'r2dof')."""
    name = re.sub(r"[^0-9a-zA-Z_]", "_", text).lower().strip("_") or "robot"
    return "r" + name if name[0].isdigit() else name


def check_name(name: str) -> str:
    if not _IDENT.match(name):
        raise OptionError(f"--name {name!r} is not a valid C identifier; try --name {c_name(name)}")
    return name.lower()


def check_real(real: str) -> None:
    if real not in REALS:
        raise OptionError(f"--real {real!r}: choose float or double")


def literal(value: float, real: str) -> str:
    """A C constant that round-trips `value` rounded to `real` ("float" or "double")."""
    kind, fmt, suffix = REALS[real]
    text = format(float(kind(value)), fmt)
    if not any(ch in text for ch in ".en"):
        text += ".0"
    return text + suffix


def fast_literal(value: float, fmt: str, suffix: str) -> str:
    """`literal` for a value already rounded to the real type (the table's many rows)."""
    text = format(value, fmt)
    if "." not in text and "e" not in text and "n" not in text:
        text += ".0"
    return text + suffix


def c_string(text: str) -> str:
    """A C string literal; bytes outside printable ASCII become octal escapes."""
    out = []
    for byte in text.encode("utf-8"):
        ch = chr(byte)
        out.append("\\" + ch if ch in '"\\' else ch if 32 <= byte < 127 else f"\\{byte:03o}")
    return '"' + "".join(out) + '"'


def c_list(values, real: str | None = None) -> str:
    return ", ".join(literal(v, real) if real else str(v) for v in values)


def header_bytes(form: Form, real: str) -> int:
    """Bytes of numbers a header of `form` holds in `real`: tabulated data and constants (grid),
    term values and constants (plan), the program's constants (computed form)."""
    return int(form.stored_numbers * np.dtype(REALS[real][0]).itemsize)


def provenance_rows(t: Form) -> list[str]:
    """The header comment's first rows, the same for every form: robot, source, joints."""
    rows = [f"robot:        {t.robot} ({t.source})", f"sha256:       {t.sha256}"]
    if t.parameters:
        rows.append("parameters:   " + ", ".join(f"{k}={v:g}" for k, v in t.parameters.items()))
    if t.locked:
        rows.append("locked:       " + ", ".join(f"{k}={v:g}" for k, v in t.locked.items()))
    rows.append(f"joints:       {t.dof}")
    for i, j in enumerate(t.joints):
        rows.append(f"  [{i}] {j.name} ({j.type}) [{j.lower:.6g}, {j.upper:.6g}]" + (" periodic" if j.periodic else ""))
    return rows


def comment(rows: list[str]) -> str:
    return "\n".join(f" * {row}".rstrip() for row in rows)


def in_range(t: Form, p: str) -> str:
    """Body of in_range(): true where every bounded joint the form reads lies in its range."""
    checks = [f"    if (!(q[{j}] >= {p}_lower[{j}] && q[{j}] <= {p}_upper[{j}])) return 0;" for j in t.bounded_joints]
    body = checks or ["    (void)q;"]
    return "\n".join(body) + "\n    return 1;\n"


def skeleton(form: Form, name: str, real: str, filename: str | None, *, title: str, about: list[str],
             interp: str, evaluation: str, grid: str = "", constants: str = "", table: str = "", lookup: str = "",
             products: str = "", torques: str = "") -> str:
    """templates/header.h.in filled: the slots every form fills alike, and the form's own."""
    p = f"cstab_{name}"
    friction = form.provenance.friction
    return render(
        "header.h.in", file=filename or f"{name}.h", title=title, robot=form.robot, version=__version__,
        about=comment(about), NAME=name.upper(), name=name, INTERP=interp.upper(), evaluation=evaluation,
        dof=form.dof, table_bytes=header_bytes(form, real), real=real,
        joint_names=", ".join(c_string(n) for n in form.joint_names),
        lower=c_list([j.lower for j in form.joints], real), upper=c_list([j.upper for j in form.joints], real),
        periodic=c_list([int(j.periodic) for j in form.joints]), grid=grid, constants=constants, table=table,
        in_range=in_range(form, p), lookup=lookup, products=products, torques=torques,
        friction="" if friction is None else render(
            "friction.c.in", p=p, P=p.upper(), viscous=c_list(friction.viscous, real),
            coulomb=c_list(friction.coulomb, real), offset=c_list(friction.offset, real),
            eps=c_list(friction.smoothing, real)),
    )


def friction_rounding(form: Form, real: str, magnitude: np.ndarray) -> np.ndarray:
    """(n,) what adding the friction costs in `real` [N·m or N]: its own rounding, and the final
    addition's, u |tau + tau_f| <= u (magnitude + |tau_f|), `magnitude` bounding |tau| without it."""
    friction = form.provenance.friction
    if friction is None:
        return np.zeros(form.dof)
    unit = float(np.finfo(REALS[real][0]).eps) / 2
    velocity = np.array([j.velocity for j in form.joints])
    return friction.rounding(unit, velocity) + unit * (magnitude + friction.magnitude(velocity))

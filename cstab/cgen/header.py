"""The header skeleton every form shares: names, literals, provenance rows, in_range(), the template.

templates/header.h.in is the whole file; each form family's C emitter (cstab/forms/<family>/c.py)
fills its form-specific slots, and `skeleton` fills the rest the same way for every form.
"""

from __future__ import annotations

import hashlib
import re

import numpy as np

from ..errors import InputError
from ..forms import parts as registry
from ..forms.base import Form
from ..forms.parts import LOADED, base_name
from ..forms.reals import REALS as REAL_TYPES
from ..resources import render
from ..units import downward, per_joint, upward
from ..version import __version__

# real type -> (numpy type, literal format, literal suffix) of the floating ones (forms/reals.py)
REALS = {name: (r.dtype, r.digits, r.suffix) for name, r in REAL_TYPES.items() if r.floating}
# Operations of one call of the header's own sincos (templates/sincos_<real>.c.in): argument
# reduction, the two minimax polynomials, and the branchless quadrant. It is static inline: UR5's
# torque on a Cortex-M4F takes 771 instructions with it called (its results stored and loaded
# again), 667 inlined. Double's rounding of x 2/pi is two additions, its polynomials Estrin's (z^4
# once more): one multiplication and one addition more than Horner's through an integer, and about
# a quarter shorter in latency, which is what a chain's kinematics waits on.
SINCOS_OPERATIONS = {"double": {"multiplications": 24, "additions": 19},
                     "float": {"multiplications": 18, "additions": 13},
                     # integer (templates/sincos_fixed32.c.in): phase, theta, theta^2; sin; cos; quadrant
                     "fixed32": {"multiplications": 13, "additions": 14}}
ITEMSIZE = {name: r.itemsize for name, r in REAL_TYPES.items()}  # [bytes] of a stored number, per --real
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def c_name(text: str) -> str:
    """A lower-case C identifier made from a robot name ('UR5-e' -> 'ur5_e', '2dof' -> 'r2dof')."""
    name = re.sub(r"[^0-9a-zA-Z_]", "_", text).lower().strip("_") or "robot"
    return "r" + name if name[0].isdigit() else name


def check_name(name: str) -> str:
    if not _IDENT.match(name):
        raise InputError(f" {name!r} is not a valid C identifier; try --name {c_name(name)}", "name")
    return name.lower()


def check_real(real: str) -> None:
    if real not in REAL_TYPES:
        raise InputError(f" {real!r}: choose float, double or fixed32", "real")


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
    return int(form.stored_numbers * ITEMSIZE[real])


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


def _inward(value: float, real: str, upward: bool, frac: int | None) -> str:
    """A C constant of `real` at or inside `value` (at or above it where `upward`): a range's end or
    a state bound as the header can compare with it without accepting anything outside (fixed32:
    an int32 in the binary point `frac`)."""
    if real == "fixed32":
        scaled = value * 2.0**frac
        return f"INT32_C({int(np.ceil(scaled) if upward else np.floor(scaled))})"
    kind = REALS[real][0]
    x = kind(value)
    if (float(x) < value) if upward else (float(x) > value):
        x = np.nextafter(x, kind(np.inf) if upward else kind(-np.inf))
    return literal(float(x), real)


def state_arrays(form: Form, p: str, P: str, real: str, fracs: tuple[int, int, int] | None) -> tuple[str, str]:
    """(declarations, definitions) of CSTAB_<NAME>_QD_MAX[] and _QDD_MAX[], the certificate's state
    bounds [rad/s, rad/s² or m/s, m/s²], rounded towards 0 to the header's type."""
    qd = ", ".join(_inward(j.velocity, real, False, fracs and fracs[1]) for j in form.joints)
    qdd = ", ".join(_inward(j.acceleration, real, False, fracs and fracs[2]) for j in form.joints)
    where = " in qd's and qdd's binary points" if real == "fixed32" else ""
    declarations = (f"/* The state bounds the certified error holds over{where}: |qd[i]| <= {P}_QD_MAX[i],\n"
                    f"   |qdd[i]| <= {P}_QDD_MAX[i] [rad/s and rad/s², or m/s and m/s²], rounded towards 0. */\n"
                    f"extern const {p}_real {P}_QD_MAX[{P}_DOF];\nextern const {p}_real {P}_QDD_MAX[{P}_DOF];\n")
    definitions = (f"const {p}_real {P}_QD_MAX[{P}_DOF] = {{{qd}}};\n"
                   f"const {p}_real {P}_QDD_MAX[{P}_DOF] = {{{qdd}}};\n")
    return declarations, definitions


def state_in_range(form: Form, p: str, P: str, real: str, fracs: tuple[int, int, int] | None,
                   every: bool = False) -> tuple[str, str]:
    """(declaration, definition) of p_state_in_range(q, qd, qdd): 1 where the state lies in the box
    the certified bound holds over: each bounded joint within its range (a dropped one too), each periodic
    one the header wraps (`every`: all of them, as wrap_helper) within the wrap's certified |q|
    (forms/wrap.py; a fixed32 header: any int32), every |qd|, |qdd| within the state bounds; the
    constants rounded inwards, so that no state outside is accepted."""
    from ..forms.wrap import wrap_of

    periodic = _wrapped(form, every)

    head = f"int {p}_state_in_range("
    args = f"const {p}_real q[{P}_DOF], const {p}_real qd[{P}_DOF],\n{' ' * len(head)}const {p}_real qdd[{P}_DOF])"
    lines = [head + args, "{", "    int j;"]
    frac = fracs and fracs[0]
    bounded = [j for j, joint in enumerate(form.joints) if not joint.periodic]  # read or dropped: each bound
    for j in bounded:  # holds over the range (a dropped joint's: the change over it)
        joint = form.joints[j]
        lines.append(f"    if (!(q[{j}] >= {_inward(joint.lower, real, True, frac)} && "
                     f"q[{j}] <= {_inward(joint.upper, real, False, frac)})) return 0; /* {joint.name} */")
    if real != "fixed32":
        limit = literal(wrap_of(real).limit, real)
        for j in periodic:
            lines.append(f"    if (!(q[{j}] >= -{limit} && q[{j}] <= {limit})) return 0; /* {form.joints[j].name}, "
                         "periodic */")
    if not bounded and (real == "fixed32" or not periodic):
        lines.append("    (void)q;")
    lines += [f"    for (j = 0; j < {P}_DOF; ++j) {{",
              f"        if (!(qd[j] >= -{P}_QD_MAX[j] && qd[j] <= {P}_QD_MAX[j])) return 0;",
              f"        if (!(qdd[j] >= -{P}_QDD_MAX[j] && qdd[j] <= {P}_QDD_MAX[j])) return 0;",
              "    }", "    return 1;", "}"]
    if real == "fixed32":
        where = "any int32 angle of a periodic joint (its sincos wraps exactly)"
    else:
        where = f"a periodic joint's |q| <= {wrap_of(real).limit:g} rad (it is wrapped)"
    declaration = (f"/* 1 if the state (q, qd, qdd) lies in the box the certified error bound holds over, else 0:\n"
                   f"   every bounded joint within its range (dropped ones too), {where},\n"
                   f"   |qd| <= {P}_QD_MAX and |qdd| <= {P}_QDD_MAX. */\n"
                   f"{head}{args};\n")
    return declaration, "\n".join(lines) + "\n"


def _wrapped(form: Form, every: bool) -> list[int]:
    """The periodic joints a float or double header wraps: those the form reads, or (`every`: a header
    carrying frames, whose kinematics read every joint) all of them."""
    from ..forms.wrap import periodic_joints

    return [j for j, joint in enumerate(form.joints) if joint.periodic] if every else periodic_joints(form)


def wrap_helper(form: Form, p: str, P: str, real: str, every: bool = False) -> str:
    """The header's wrap of the periodic joints it reads (`every`: all of them, as its frames'
    kinematics read every joint; templates/wrap.c.in), or "" where it reads none (and in fixed32,
    whose integer sincos wraps a turn exactly)."""
    from ..forms.wrap import wrap_of

    joints = _wrapped(form, every)
    if real == "fixed32" or not joints:
        return ""
    w = wrap_of(real)
    lines = "".join(f"    if (!(q[{j}] >= {p}_lower[{j}] && q[{j}] <= {p}_upper[{j}])) w[{j}] = {p}_wrap(q[{j}]);\n"
                    for j in joints)
    h1, h2, h3 = (literal(h, real) for h in w.parts)
    return render("wrap.c.in", p=p, P=P, limit=f"{w.limit:g}", magnitude=f"{w.magnitude:.9g}",
                  error=f"{w.error:.3g}", guard=literal(w.guard, real), inverse=literal(w.inverse, real),
                  half=literal(0.5, real), h1=h1, h2=h2, h3=h3, lines=lines, turns=f"{w.guard:.0f}")


def in_range(t: Form, p: str) -> str:
    """Body of in_range(): true where every bounded joint the form reads lies in its range."""
    checks = [f"    if (!(q[{j}] >= {p}_lower[{j}] && q[{j}] <= {p}_upper[{j}])) return 0;" for j in t.bounded_joints]
    body = checks or ["    (void)q;"]
    return "\n".join(body) + "\n    return 1;\n"


# The friction's function: not a part (forms/parts.py), a fitted robot's addition to the torque.
FRICTION = ("Joint friction [N·m or N] identified by cstab fit, at velocities qd; torque() adds it,\n"
            "   the other parts do not.", ("const R qd[]", "R f[]"))


def loaded_signature(name: str) -> tuple[str, tuple[str, ...]]:
    """A loaded part's comment and arguments: the plain part's, the load before the output."""
    args = registry.part(name).arguments()
    return (f"As cstab_{{name}}_{name}, carrying the load *load on the payload frame (cstab_{{name}}_payload).",
            args[:-1] + ("const P *load",) + args[-1:])


def _signature(function: str) -> tuple[str, tuple[str, ...]]:
    """(comment, arguments) of a header's function: a part's, its loaded variant's, or the friction's."""
    if function == "friction":
        return FRICTION
    if function.endswith(LOADED):
        return loaded_signature(base_name(function))
    p = registry.part(function)
    return p.about, p.arguments()


def signature(p: str, part: str, end: str) -> str:
    """`void p_part(args)` wrapped below 100 columns, the continuation under the first argument."""
    args = [a.replace("R ", f"{p}_real ").replace("P ", f"{p}_payload ") for a in _signature(part)[1]]
    head = f"void {p}_{part}("
    lines, line = [], head
    for k, arg in enumerate(args):
        piece = arg + (", " if k < len(args) - 1 else ")" + end)
        if len(line) + len(piece.rstrip()) > 100 and line != head:
            lines.append(line.rstrip())
            line = " " * len(head)
        line += piece
    return "\n".join(lines + [line])


def loaded_bound_text(form: Form, part: str, bound: np.ndarray | None) -> str:
    """A derived part's loaded bound as the comment prints it: per joint, claimed for a physical load
    (its inertia positive semi-definite: forms/inverse.py), or why there is none."""
    if bound is None or not np.all(np.isfinite(bound)):
        return f"not bounded ({registry.part(part).unbounded})"
    return per_joint(form.joints, bound) + " (a physical load)"


def part_rows(form: Form, bounds: dict[str, np.ndarray] | None, parts, interp: str | None = None) -> list[str]:
    """The header comment's rows of each part's certified bound (the torque's has its own rows)."""
    parts = [name for name in registry.names() if name in parts and name != "torque"]
    if not parts:
        return []
    if bounds is None:
        return ["parts:        " + ", ".join(parts) + ": not bounded (no exact expansion of the coefficients)"]
    rows = ["parts:        certified per row over the ranges and state bounds, this header's rounding included:"]
    for name in parts:
        rows.append(f"  {name} [{registry.part(name).unit}]:")
        bounded = name in bounds and np.all(np.isfinite(bounds[name]))
        rows.append("    " + (row_text(form, name, bounds[name]) if bounded else "not bounded" if name not in bounds
                              else f"not bounded ({registry.part(name).unbounded})"))
    if "mass_matrix" in parts:
        floor = form.mass_matrix_eigenvalue_bound(interp, rows=bounds["mass_matrix"])
        how = ("the least grid node's, or the exact M's bound less the largest row's" if interp in form.convex_modes
               and form.node_floor is not None else "the exact M's bound less the largest row's")
        rows.append("  mass_matrix smallest eigenvalue over the ranges [kg·m² or kg]: "
                    + ("not bounded (checked at samples only)" if floor is None else
                       f">= {downward(floor)} (derived: {how})"
                       + ("; not proven positive definite" if floor <= 0 else "")))
    return rows


def row_text(form: Form, name: str, bound: np.ndarray) -> str:
    """A part's bound per row as printed: 'j1 0.0123, j2 4.56e-05' (rounded up, per row name)."""
    p = registry.part(name)
    if p.rows(form.dof) == form.dof:
        return per_joint(form.joints, bound)
    return ", ".join(f"{r} {upward(b)}" for r, b in zip(p.row_names(form.joints), bound))


def skeleton(form: Form, name: str, real: str, filename: str | None, *, title: str, about: list[str],
             interp: str, evaluation: str, bodies: dict[str, str], part_bounds: dict[str, np.ndarray] | None = None,
             grid: str = "", constants: str = "", table: str = "", macros: str = "",
             fracs: tuple[int, int, int] | None = None, payload: object = None, parts: tuple[str, ...] = ()) -> str:
    """templates/header.h.in filled: the slots every form fills alike, and the form's own: the
    body of each part's function in `bodies` (forms/parts.py order; the torque gets the
    friction of a fitted robot added, and a fitted robot gets its friction function), and the
    parts' certified bounds in the comment (`part_bounds`, part -> (n,), or None: not bounded).
    With `payload` (a PayloadSpec; bodies then hold <part>_loaded functions) the header has the
    load's struct and cstab_<name>_payload_in_range(). Every header says what it is (the robot's
    name and its URDF's sha256), its state bounds and state_in_range(); a float or double header
    wraps the periodic joints it reads at the top of each function that takes q (wrap_helper).
    `fracs`: a fixed32 header's binary points of q, qd and qdd. The derived parts among `parts`
    (forms/parts.py) whose dependencies `bodies` holds get their functions here, calling those.
    A form carrying frames (form.kinematics) gets, for the FRAME_PARTS among `parts`, what the
    registered frames' emitter writes (register_frames): their functions, enum, macros and rows,
    every periodic joint wrapped (the frames read every joint)."""
    p = f"cstab_{name}"
    P = f"CSTAB_{name.upper()}"
    framed = bool(_FRAMES) and form.kinematics is not None and any(x in parts for x in registry.FRAME_PARTS)
    wrap = wrap_helper(form, p, P, real, every=framed)
    frames = _FRAMES[0](form, p, P, real, parts, bool(wrap), f"void {p}_sincos(" in grid, fracs) if framed else None
    bodies, part_bounds = derived_parts(form, p, real, interp, bodies, part_bounds, parts)
    about = about + part_rows(form, part_bounds, bodies, interp) + (frames.rows if frames else [])
    friction = form.provenance.friction
    bodies = dict(bodies)
    if friction is not None:
        fields = dict(p=p, P=p.upper(), viscous=c_list(friction.viscous, real), coulomb=c_list(friction.coulomb, real),
                      offset=c_list(friction.offset, real), eps=c_list(friction.smoothing, real))
        for part in ("torque", "torque" + LOADED):  # a computed form's loaded torque is its own program
            if part in bodies:
                bodies[part] += render("friction.c.in", **fields)
        bodies["friction"] = render("friction_part.c.in", **fields)
    declarations, definitions = [], []
    prelude = f"    {p}_real wrapped[{P}_DOF];\n    q = {p}_wrapped(q, wrapped);\n" if wrap else ""
    for part, body in bodies.items():
        # every function of q reads it wrapped; a derived part's hands q to the parts it calls, which wrap it
        if prelude and part != "friction" and not registry.part(base_name(part)).derived:
            body = prelude + body
        about_part = _signature(part)[0].replace("{NAME}", name.upper()).replace("{name}", name)
        declarations.append(f"/* {about_part} */\n{signature(p, part, ';')}\n")
        definitions.append(f"{signature(p, part, '')}\n{{\n{body}}}\n")
    if frames:
        declarations += frames.declarations
        definitions += frames.definitions
        macros += frames.macros
    load = ""
    if payload is not None:
        load, declaration, check = payload_struct(p, name, real, payload)
        declarations.append(declaration)
        definitions.append(check)
    parts = "".join(f"#define CSTAB_{name.upper()}_HAS_{part.upper()} 1\n" for part in bodies) + macros
    state_declarations, state_definitions = state_arrays(form, p, P, real, fracs)
    check_declaration, check = state_in_range(form, p, P, real, fracs, every=framed)
    declarations.append(check_declaration)
    definitions.append(check)
    if real == "fixed32":  # the ranges as int32 in q's binary point: in_range() compares integers
        lower = ", ".join(f"INT32_C({int(np.floor(j.lower * 2.0**fracs[0] + 0.5))})" for j in form.joints)
        upper = ", ".join(f"INT32_C({int(np.floor(j.upper * 2.0**fracs[0] + 0.5))})" for j in form.joints)
    else:
        lower = c_list([j.lower for j in form.joints], real)
        upper = c_list([j.upper for j in form.joints], real)
    text = render(
        "header.h.in", file=filename or f"{name}.h", title=title, robot=form.robot, version=__version__,
        about=comment(about), NAME=name.upper(), name=name, INTERP=interp.upper(), evaluation=evaluation,
        dof=form.dof, table_bytes=header_bytes(form, real), real=REAL_TYPES[real].c_type, parts=parts,
        joint_names=", ".join(c_string(n) for n in form.joint_names),
        lower=lower, upper=upper,
        periodic=c_list([int(j.periodic) for j in form.joints]), grid=grid + wrap + (frames.helpers if frames else ""),
        constants=constants, table=table,
        robot_name=c_string(form.robot), urdf_sha256=c_string(form.sha256), state_declarations=state_declarations,
        state_definitions=state_definitions,
        payload=load,
        in_range=in_range(form, p), declarations="\n".join(declarations), definitions="\n".join(definitions),
        digest="@DIGEST@",
    )
    file = filename or f"{name}.h"  # the same header under another file name is the same header
    digest = hashlib.sha256(text.replace(file, "@FILE@").encode()).hexdigest()[:12].upper()
    return text.replace("@DIGEST@", digest)


_FRAMES: list = []  # the one emitter of a form's frames (forms/computed/kinematics/c.py: sections)


def register_frames(emitter) -> None:
    """`emitter(form, p, P, real, parts, wrapped, has_sincos, fracs) -> FrameSections`: the C of
    the frames a form carries (form.kinematics), in every family's header."""
    _FRAMES[:] = [emitter]


def derived_parts(form: Form, p: str, real: str, interp: str, bodies: dict[str, str],
                  bounds: dict[str, np.ndarray] | None, parts) -> tuple[dict[str, str], dict | None]:
    """(bodies, bounds) with each derived part of `parts` the header's real type has: its body from
    its dependencies' functions, and its bound from theirs (the header's, rounding included) and
    their magnitudes, in the header's arithmetic (forms/parts.py)."""
    wanted = [registry.part(n) for n in registry.derived() if n in parts]
    wanted = [d for d in wanted if real in d.reals and all(x in bodies for x in d.depends)]
    if not wanted:
        return bodies, bounds
    from ..reduce.economies import state_bounds

    bodies, bounds = dict(bodies), None if bounds is None else dict(bounds)
    mode = real if real in form.modes else interp if interp in form.modes else form.modes[0]
    velocity, acceleration = state_bounds(form)
    for d in wanted:
        bodies[d.name] = d.c_body(p, form.dof, REAL_TYPES[real])
        if d.loads and all(registry.loaded_name(x) in bodies for x in d.depends):  # a computed form's loaded parts
            bodies[registry.loaded_name(d.name)] = d.c_body(p, form.dof, REAL_TYPES[real], loaded=True)
        if bounds is None:
            continue
        magnitudes = {x: form.part_magnitude(x, mode) for x in d.depends}
        if any(m is None for m in magnitudes.values()):
            continue
        magnitudes = {x: m + bounds[x] for x, m in magnitudes.items()}
        bounds[d.name] = registry.derived_bound(d, bounds, magnitudes, velocity, acceleration, REAL_TYPES[real].unit,
                                                form, mode)
    return bodies, bounds


def friction_rounding(form: Form, real: str, magnitude: np.ndarray) -> np.ndarray:
    """(n,) what adding the friction costs in `real` [N·m or N]: its own rounding, and the final
    addition's, u |tau + tau_f| <= u (magnitude + |tau_f|), `magnitude` bounding |tau| without it."""
    friction = form.provenance.friction
    if friction is None:
        return np.zeros(form.dof)
    unit = REAL_TYPES[real].unit
    velocity = np.array([j.velocity for j in form.joints])
    return friction.rounding(unit, velocity) + unit * (magnitude + friction.magnitude(velocity))


def payload_struct(p: str, name: str, real: str, spec) -> tuple[str, str, str]:
    """(the load's typedef and its box's macros, the declaration and the definition of
    p_payload_in_range()): model.payload's BOX_CONDITIONS printed as C, evaluated in double in
    every header (a float header's load is widened exactly), so that it accepts the loads
    PayloadSpec.contains accepts, and only those."""
    from ..model.payload import BOX_CONDITIONS, BOX_TERMS, EDGE

    P = name.upper()
    typedef = (
        f"/* The load carried on {spec.frame} (cstab build --payload): mass [kg]; com [m] in {spec.frame}'s frame;\n"
        f"   inertia [kg·m²] about the com in {spec.frame}'s axes: xx, xy, yy, xz, yz, zz. The loaded functions'\n"
        f"   bounds hold inside the box {p}_payload_in_range() checks: mass <= CSTAB_{P}_PAYLOAD_MAX_MASS,\n"
        f"   |com| <= CSTAB_{P}_PAYLOAD_RADIUS, inertia positive semi-definite with trace <= 2 mass R², each\n"
        f"   grown by {EDGE:g} of itself (the check's own rounding; the bounds cover the grown box). */\n"
        f"typedef struct {{\n    {p}_real mass;\n    {p}_real com[3];\n    {p}_real inertia[6];\n}} {p}_payload;\n"
        f"#define CSTAB_{P}_PAYLOAD_MAX_MASS {literal(spec.max_mass, real)} /* [kg] */\n"
        f"#define CSTAB_{P}_PAYLOAD_RADIUS {literal(spec.radius, real)} /* [m] */\n"
    )
    constants = spec.box_constants()
    lines = [f"int {p}_payload_in_range(const {p}_payload *load)", "{",
             "    /* in double: the same operations, in the same order, as the build's own check */",
             "    const double " + ", ".join(f"{k} = {constants[k]!r}" for k in ("max_mass", "radius2", "edge")) + ";",
             "    const double m = load->mass, " + ", ".join(f"c{k} = load->com[{k}]" for k in range(3)) + ";",
             "    const double " + ", ".join(f"i{k} = load->inertia[{k}]" for k in range(6)) + ";",
             *(f"    const double {term} = {expression};" for term, expression in BOX_TERMS),
             *(f"    if (!({condition})) return 0;" for condition in BOX_CONDITIONS),
             "    return 1;", "}"]
    check = "\n".join(lines) + "\n"
    declaration = (f"/* 1 if *load lies inside the box the loaded functions' bounds hold in, else 0. */\n"
                   f"int {p}_payload_in_range(const {p}_payload *load);\n")
    return typedef, declaration, check

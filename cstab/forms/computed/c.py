"""C for the computed form (`cstab build --method compute`): straight-line RNEA, or its compact table."""

from __future__ import annotations

import numpy as np

from ...cgen.header import (
    LOADED,
    SINCOS_OPERATIONS,
    friction_rounding,
    header_bytes,
    literal,
    loaded_bound_text,
    provenance_rows,
    skeleton,
)
from ...errors import InputError, UnsupportedReal
from ...resources import render
from ...units import per_joint, upward
from .. import parts as registry
from ..native import NativeHeader
from ..reals import REALS
from ..wrap import wrap_of
from .computation import Computation
from .fixed import COS_COEF, SIN_COEF, TWO_PI_Q30
from .program import C_OPERATORS, MUL, NEG, Program, slots
from .symbolic import input_box


def generate(form: Computation, name: str, real: str, interp: str, filename: str | None, parts=None) -> str:
    """The header of a computed form: the same skeleton, the torque straight-line RNEA, and each
    other part of `parts` its own straight-line program (compile.part_programs); in int32 only
    for --real fixed32 (fixed.py)."""
    parts = registry.names() if parts is None else parts
    if not REALS[real].floating:
        return generate_fixed(form, name, filename, parts)
    p = f"cstab_{name}"
    loaded = [f"{part}{LOADED}" for part in registry.loadable() if part in parts and part in form.loaded]
    rows = _about(form, "straight-line;")
    own = [part for part in registry.primitive()[1:] if part in parts and part in form.parts]
    if own:
        rows.append("programs:     each part its own, straight-line: " + ", ".join(
            f"{part} {sum(form.parts[part].counts().values())}" for part in own) + " operations")
    for d in form.dropped:
        rows.append(f"dropped:      {d.name}: {d.reason} (held at {form.reference[d.joint]:g}, exact)")
    rows.append(f"error bound:  certified for {real} over the ranges and state bounds, per joint [N·m or N]")
    rows.append("              (pruning + rounding, derived, not sampled):")
    bound = form.certified_error(real) + rounding(form, real, interp)
    rows.append("  " + per_joint(form.joints, bound))
    rows += _payload_rows(form, real, loaded)
    rows += _derived_loaded_rows(form, real, parts, loaded)
    rows.append(f"storage:      no table; {header_bytes(form, real)} bytes of {real} constants in the code; libm calls: none")
    evaluation = (
        " * tau = rnea(q, qd, qdd), computed: no table, no interpolation. The error bound\n"
        " * above holds for q within the ranges listed (a periodic joint: at any angle up to\n"
        f" * |q| <= {wrap_of(real).limit:g} rad, wrapped to one turn first) and |qd|, |qdd| within the state\n"
        " * bounds. Outside the ranges a bounded q is not clamped but computed as given;\n"
        f" * cstab_{name}_in_range() says whether q is inside, cstab_{name}_state_in_range() the whole state. With\n"
        f" * CSTAB_{name.upper()}_COMPACT defined as 1 (the default under -Os) the same operations,\n"
        " * in the same order, are read from a table: far less code, slower.\n"
    )
    asked, parts = parts, [part for part in registry.primitive() if part in parts]
    missing = [part for part in parts if part != "torque" and part not in form.parts]
    if missing:
        raise InputError(f"this computed form was written before cstab compiled its parts ({', '.join(missing)}): "
                         "rebuild it, or give --parts torque")
    functions = parts + loaded
    bodies = {part: body(form, part, p, real, name.upper()) for part in functions}
    return skeleton(form, name, real, filename, title="computed inverse dynamics", about=rows, interp="exact",
                    evaluation=evaluation, grid=helpers(form, p, real, functions) + tables(form, p, name.upper(), real,
                                                                                         functions),
                    bodies=bodies, part_bounds=_own(form.certified_parts(real)),
                    payload=form.payload if loaded else None, parts=tuple(asked))


def _derived_loaded_rows(form: Computation, real: str, parts, loaded: list[str]) -> list[str]:
    """The comment's rows of the derived parts' loaded functions (forms/inverse.py): their bound over the
    payload box for a physical load (its inertia positive semi-definite), or why there is none."""
    bounds = form.certified_loaded(real) if loaded else None
    rows = []
    for part in registry.derived_loaded(parts):
        p = registry.part(part)
        if real not in p.reals or not all(f"{x}{LOADED}" in loaded for x in p.depends):
            continue
        rows.append(f"  {part}{LOADED}: {loaded_bound_text(form, part, bounds.get(part))}")
    return rows


def _own(bounds: dict | None) -> dict | None:
    """The primitive parts' bounds of `bounds` (the header derives the derived parts' from them)."""
    return None if bounds is None else {k: v for k, v in bounds.items() if not registry.part(k).derived}


def _payload_rows(form: Computation, real: str, loaded: list[str]) -> list[str]:
    """The header comment's rows of the loaded functions: the payload frame, the box, and each
    loaded part's certified bound over the whole box."""
    if not loaded:
        return []
    spec = form.payload
    bounds = form.certified_loaded(real)
    plain = {"torque": form.certified_error(real), **(form.certified_parts(real) or {})}
    ops = {part: sum(operation_count(form, interp="exact", real=real, part=part).values())
           for part in ("torque", f"torque{LOADED}")}
    rows = [f"payload:      on {spec.frame} (the body of joint {form.joints[spec.joint].name}); the <part>_loaded "
            "functions take it as",
            f"              cstab_<name>_payload; certified over the box mass <= {spec.max_mass:g} kg, |com| <= "
            f"{spec.radius:g} m, inertia of a",
            f"              body within {spec.radius:g} m of its com; torque_loaded {ops[f'torque{LOADED}']} "
            f"operations per call, torque {ops['torque']}",
            "  loaded bounds [the part's measure], and what the box adds to the plain ones:"]
    for part in loaded:
        base = _base(part)
        bound = bounds[base] + rounding(form, real, "exact", part)  # a fitted robot's friction, in the torque
        rows.append(f"  {part}: " + per_joint(form.joints, bound)
                    + f" (+{upward(max(float(np.max(bounds[base] - plain[base])), 0.0))} at most)")
    return rows


def _about(form: Computation, arithmetic: str) -> list[str]:
    """The header comment's first rows: provenance, the program's operations, the pruning."""
    ops = form.counts
    rows = provenance_rows(form)
    rows.append(f"computed:     recursive Newton-Euler for this robot, {ops['multiplications']} multiplications + "
                f"{ops['additions']} additions, {arithmetic}")
    target = "exact (no --max-error)" if form.tolerance_spec == "0" else f"--max-error {form.tolerance_spec}"
    rows.append(f"              {int(form.pruned.sum())} inertial parameters pruned, target {target}")
    return rows


def rounding(form: Computation, real: str, interp: str = "exact", part: str = "torque") -> np.ndarray:
    """(n,) what the header's `part` adds in `real` beyond the form's own certified error in
    that real type (which rounds every operation already): a fitted robot's friction, added to
    the torque (and the loaded torque) alone."""
    if part not in ("torque", "torque" + LOADED):
        return np.zeros(form.dof)
    return friction_rounding(form, real, output_magnitude(form, part.endswith(LOADED)))


def output_magnitude(form: Computation, loaded: bool = False) -> np.ndarray:
    """(n,) bound of |tau| without friction over the state bounds (and `loaded`, the payload box),
    from the program's magnitudes."""
    from .program import magnitudes

    if form.provenance.friction is None:
        return np.zeros(form.dof)
    program = form.loaded["torque"] if loaded else form.program
    bound = magnitudes(program, input_box(form, form.offsets, form.payload if loaded else None)[0])
    fetch = lambda k: 0.0 if k == Program.ZERO else bound[k] if k >= 0 else abs(program.constants[-1 - k])  # noqa: E731
    return np.array([fetch(k) for k in program.outputs.tolist()])


def trig_joints(form, program: Program | None = None) -> list[int]:
    """Joints whose cos or sin the program (the torque's, or a part's) reads: each costs one sincos call."""
    used = _used_inputs(form.program if program is None else program)
    return [i for i, j in enumerate(form.joints) if j.type != "prismatic" and (2 * i in used or 2 * i + 1 in used)]


def operation_count(form, interp: str = "exact", real: str = "float", part: str = "torque") -> dict[str, int]:
    """Operations per call of the emitted cstab_<name>_<part> (the torque by default): the program,
    the sincos calls and the angle offsets' additions."""
    program = _program(form, part)
    ops = program.counts()
    joints = trig_joints(form, program)
    offsets = sum(1 for i in joints if form.offsets[i] != 0.0)
    return {"multiplications": ops["multiplications"] + len(joints) * SINCOS_OPERATIONS[real]["multiplications"],
            "additions": ops["additions"] + offsets + len(joints) * SINCOS_OPERATIONS[real]["additions"]}


def _input_names(form) -> list[str]:
    """C names of the program's 4n inputs: c<i>, s<i> (or q[i]) per joint, then qd[i], qdd[i];
    then a loaded program's 10: the load's mass, com and inertia."""
    n = form.dof
    names = []
    for i, j in enumerate(form.joints):
        names += [f"q[{i}]", "/* unused */"] if j.type == "prismatic" else [f"c{i}", f"s{i}"]
    load = ["load->mass"] + [f"load->com[{k}]" for k in range(3)] + [f"load->inertia[{k}]" for k in range(6)]
    return names + [f"qd[{i}]" for i in range(n)] + [f"qdd[{i}]" for i in range(n)] + load


def _used_inputs(program: Program) -> set[int]:
    args = np.concatenate([program.arg0, program.arg1[program.op != NEG], program.outputs])
    return {int(k) for k in args if 0 <= k < program.n_inputs}


def helpers(form, p: str, real: str, parts=("torque",)) -> str:
    """The header's own sincos, when any part the header holds uses a joint angle."""
    programs = [form.program if part == "torque" else form.parts.get(part) for part in parts]
    used = any(trig_joints(form, prog) for prog in programs if prog is not None)
    return render(f"sincos_{real}.c.in", p=p) if used else ""


def _code(program: Program) -> tuple[list[tuple[int, int, int]], int]:
    """Rows (destination | op << 14, operand, operand) of the compact table, and its slots."""
    slot, count = slots(program)
    if count >= 1 << 14 or len(program.constants) >= 1 << 15:
        raise ValueError("program too large for the compact table")  # 16,384 live values: never seen

    def ref(k: int) -> int:
        return int(slot[k]) if k >= 0 else 0x8000 | (-1 - k)

    rows = []
    for t, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        rows.append((int(slot[program.n_inputs + t]) | (op << 14), ref(a), 0 if op == NEG else ref(b)))
    return rows, count


def tables(form, p: str, name: str, real: str, parts=("torque",)) -> str:
    """The compact evaluation's switch, and each part's table and literals, compiled where
    CSTAB_<NAME>_COMPACT is 1."""
    out = render("compact_switch.c.in", NAME=name)
    for part in parts:
        program = _program(form, part)
        rows, count = _code(program)
        code = ",\n".join(f"    {{{d}u, {a}u, {b}u}}" for d, a, b in rows) if rows else "    {0u, 0u, 0u}"
        values = [literal(v, real) for v in program.constants] or [literal(0.0, real)]
        q = _tagged(p, part)
        out += render("compact_tables.c.in", p=p, q=q, Q=q.upper(), NAME=name, steps=max(len(rows), 1), slots=count,
                      code=code, literals_count=len(values), literals=", ".join(values))
    return out


def _tagged(p: str, part: str) -> str:
    """The prefix of a part's compact tables: p_code for the torque, p_gravity_code, ..."""
    return p if part == "torque" else f"{p}_{part}"


def _program(form, part: str) -> Program:
    """The program of `part`: the torque's, another part's, or (<part>_loaded) one taking the load."""
    if part.endswith(LOADED):
        return form.loaded[part[: -len(LOADED)]]
    return form.program if part == "torque" else form.parts[part]


def _base(part: str) -> str:
    return part.removesuffix(LOADED)


def _targets(part: str, n: int) -> tuple[list[str], list[str]]:
    """(the C lvalue of each program output, the lines after them): a symmetric matrix's upper
    triangle, mirrored into its lower one."""
    p = registry.part(part)
    out = p.output
    if not p.symmetric:
        return [f"{out}[{k}]" for k in range(p.size(n))], []
    upper = [(i, j) for i in range(n) for j in range(i, n)]
    return ([f"{out}[{i * n + j}]" for i, j in upper],
            [f"    {out}[{j * n + i}] = {out}[{i * n + j}];" for i, j in upper if i != j])


def _compact(program: Program, p: str, q: str, names: list[str], used: set[int], targets: list[str]) -> str:
    slot, _ = slots(program)
    inputs = "".join(f"        v[{k}] = {names[k]};\n" for k in sorted(used))
    outputs = []
    for target, k in zip(targets, program.outputs.tolist()):
        if k == Program.ZERO:
            outputs.append(f"        {target} = 0;")
        elif k >= 0:
            outputs.append(f"        {target} = v[{int(slot[k])}];")
        else:
            outputs.append(f"        {target} = {q}_literals[{-1 - k}];")
    steps = "" if program.size else "        (void)t;\n"
    return render("compact.c.in", p=p, q=q, Q=q.upper(), inputs=inputs + steps,
                  outputs="\n".join(outputs) + "\n")


def body(form, part: str, p: str, real: str, name: str) -> str:
    """cstab_<name>_<part>'s body: sin and cos of the angles its program reads (plus the frames'
    offsets), then one operation per line (or, where CSTAB_<NAME>_COMPACT is 1, the same
    operations read from a table), then the part's outputs (the torque's tau, ...)."""
    program = _program(form, part)
    names = _input_names(form)
    used = _used_inputs(program)
    n = form.dof
    lines = []
    trig = trig_joints(form, program)
    for i in trig:
        lines += _sincos(form, p, real, i)
    lines += _unused_arguments(form, part, used, trig)
    if part.endswith(LOADED) and not any(k >= 4 * n for k in used):
        lines.append("    (void)load;")
    operand = _operand(program, names, real)
    targets, after = _targets(_base(part), n)
    lines.append(f"#if CSTAB_{name}_COMPACT")
    lines.append(_compact(program, p, _tagged(p, part), names, used, targets).rstrip("\n"))
    lines.append("#else")
    lines += straight_line(program, operand, p, targets)
    lines.append(f"#endif /* CSTAB_{name}_COMPACT */")
    return "\n".join(lines + after) + "\n"


def straight_line(program: Program, operand, p: str, targets: list[str], early: bool = False) -> list[str]:
    """`program` in float or double C: one `const <p>_real tK = ...;` line per operation (operands
    as `operand` names them), then each output into its target; `early`: each output computed by
    an operation stored right after it, the others (inputs, constants) first, so that the compiler
    need not keep every output live to the end (a frame's pose and Jacobian: 58 values on a 7-joint
    arm, spilled to the stack and read back; the same numbers)."""
    outputs = list(zip(targets, program.outputs.tolist()))
    n = program.n_inputs
    lines, after = [], {}
    if early:
        for target, k in outputs:
            if k >= n:
                after.setdefault(k - n, []).append(target)
            else:
                lines.append(f"    {target} = {0 if k == Program.ZERO else operand(k)};")
    for t, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        expr = f"-{operand(a)}" if op == NEG else f"{operand(a)} {C_OPERATORS[op]} {operand(b)}"
        lines.append(f"    const {p}_real t{t} = {expr};")
        lines += [f"    {target} = t{t};" for target in after.get(t, ())]
    if not early:
        for target, k in outputs:
            lines.append(f"    {target} = {0 if k == Program.ZERO else operand(k)};")
    return lines


def _unused_arguments(form, part: str, used: set[int], trig: list[int], reads=None) -> list[str]:
    """`(void)q;` and the like for the function's arguments its program does not read (`reads`:
    the arguments it has; default the part's inputs)."""
    n = form.dof
    lines = []
    if not trig and not any(2 * i in used for i, j in enumerate(form.joints) if j.type == "prismatic"):
        lines.append("    (void)q;")
    reads = registry.part(_base(part)).inputs if reads is None else reads
    inputs = [(what, start) for what, start in (("qd", 2 * n), ("qdd", 3 * n)) if what in reads]
    for what, start in inputs:
        if not any(start + i in used for i in range(n)):
            lines.append(f"    (void){what};")
    return lines


def _sincos(form, p: str, real: str, i: int) -> list[str]:
    offset = float(form.offsets[i])
    angle = f"q[{i}]" if offset == 0.0 else f"q[{i}] + {literal(offset, real)}" if offset > 0 else \
        f"q[{i}] - {literal(-offset, real)}"
    return [f"    {p}_real c{i}, s{i};", f"    {p}_sincos({angle}, &s{i}, &c{i});"]


def _operand(program: Program, names: list[str], real: str):
    def operand(k: int) -> str:
        if k >= program.n_inputs:
            return f"t{k - program.n_inputs}"
        if k >= 0:
            return names[k]
        text = literal(program.constants[-1 - k], real)
        return f"({text})" if text.startswith("-") else text
    return operand


# --- fixed32: the same programs in int32 (fixed.py) -------------------------------------------
def generate_fixed(form: Computation, name: str, filename: str | None, parts=("torque",)) -> str:
    """The fixed32 header: every array int32 in its documented binary point (CSTAB_<NAME>_<ARRAY>_FRAC:
    real value = integer 2^-FRAC), every operation in integers, no float or double in any function."""
    from .fixed import fixed_plan, formats

    fmt = formats(form)
    p, P = f"cstab_{name}", name.upper()
    asked, parts = parts, [part for part in registry.primitive() if part in parts]
    missing = [part for part in parts if part != "torque" and part not in form.parts]
    if missing:
        raise InputError(f"this computed form was written before cstab compiled its parts ({', '.join(missing)}): "
                         "rebuild it, or give --parts torque")
    if form.loaded:
        raise UnsupportedReal(" fixed32: a payload is computed in float or double (the loaded functions have no "
                              "fixed-point plan); use --real float or double, or build without --payload", "real")
    plans = {part: fixed_plan(form, part) for part in parts}
    rows = _about(form, "straight-line, in 32-bit fixed point;")
    for d in form.dropped:
        rows.append(f"dropped:      {d.name}: {d.reason} (held at {form.reference[d.joint]:g}, exact)")
    rows.append("fixed point:  every value an int32 with its own binary point from its derived bound, products")
    rows.append("              in 64 bits; no overflow anywhere in the ranges and state bounds (proven from")
    rows.append("              the bounds, not sampled); arrays: real value = integer * 2^-FRAC, with")
    rows.append(f"              q FRAC {fmt.q}, qd {fmt.qd}, qdd {fmt.qdd}; " + ", ".join(
        f"{registry.part(part).output} {plans[part].out_frac}" for part in parts) + " (CSTAB_" + P + "_<ARRAY>_FRAC)")
    rows.append("error bound:  certified for fixed32 over the ranges and state bounds, per joint [N·m or N]")
    rows.append("              (pruning + quantization, sine and cosine included, derived, not sampled;")
    rows.append("              inputs rounded to nearest in their binary point):")
    rows.append("  " + per_joint(form.joints, form.certified_error("fixed32")))
    rows.append(f"storage:      no table; {4 * form.stored_numbers} bytes of int32 constants in the code; libm calls: none")
    evaluation = (
        " * tau = rnea(q, qd, qdd), computed in integers only: int32 values, int64 products, shifts.\n"
        f" * Every array is int32 in its binary point CSTAB_{P}_<ARRAY>_FRAC (q, qd, qdd in; tau, g,\n"
        f" * M, cor, C out): real = integer * 2^-FRAC. On a host, CSTAB_{P}_TO_FIXED(x, FRAC) and\n"
        f" * CSTAB_{P}_FROM_FIXED(v, FRAC) convert (macros: they use double only where a host calls\n"
        " * them). The bound holds for q within the ranges listed and |qd|, |qdd| within the state\n"
        " * bounds (a periodic joint at any int32 q: its phase wraps a turn exactly, and its\n"
        " * bound covers every int32); right shifts of negative\n"
        " * values must be arithmetic (checked when compiled).\n"
    )
    macros = "".join([f"#define CSTAB_{P}_Q_FRAC {fmt.q} /* q[i] = round(q_i [rad or m] * 2^{fmt.q}) */\n",
                      f"#define CSTAB_{P}_QD_FRAC {fmt.qd}\n", f"#define CSTAB_{P}_QDD_FRAC {fmt.qdd}\n"]
                     + [f"#define CSTAB_{P}_{_array(part)}_FRAC {plans[part].out_frac}\n" for part in parts]
                     + [f"#define CSTAB_{P}_POW2(frac) ((frac) >= 0 ? (double)(1LL << ((frac) >= 0 ? (frac) : 0)) "
                        f": 1.0 / (double)(1LL << ((frac) >= 0 ? 0 : -(frac)))) /* 2^frac, exact; a FRAC may be < 0 */\n",
                        f"#define CSTAB_{P}_TO_FIXED(x, frac) ((int32_t)((x) * CSTAB_{P}_POW2(frac) + "
                        "((x) < 0 ? -0.5 : 0.5))) /* hosts */\n",
                        f"#define CSTAB_{P}_FROM_FIXED(v, frac) ((double)(v) / CSTAB_{P}_POW2(frac)) /* hosts */\n"])
    bodies = {part: fixed_body(form, part, p, plans[part], fmt) for part in parts}
    programs = [_program(form, part) for part in parts]
    trig = any(trig_joints(form, prog) for prog in programs)
    helper = fixed_sincos(p, fmt) if trig else ""
    return skeleton(form, name, "fixed32", filename, title="computed inverse dynamics, 32-bit fixed point",
                    about=rows, interp="exact", evaluation=evaluation, grid=helper, bodies=bodies,
                    part_bounds=_own(form.certified_parts("fixed32")), macros=macros,
                    fracs=(fmt.q, fmt.qd, fmt.qdd), parts=tuple(asked))


def fixed_sincos(p: str, fmt) -> str:
    """The fixed32 header's integer sincos (templates/sincos_fixed32.c.in) for q's binary point."""
    angle = fmt.angle
    return render("sincos_fixed32.c.in", p=p, frac=fmt.q, m=angle.m, K=angle.K, error=f"{angle.error:.2g}",
                  two_pi=TWO_PI_Q30, s1=SIN_COEF[0], s2=SIN_COEF[1], s3=SIN_COEF[2], s4=SIN_COEF[3],
                  c1=COS_COEF[0], c2=COS_COEF[1], c3=COS_COEF[2], c4=COS_COEF[3], c5=COS_COEF[4])


def _array(part: str) -> str:
    """The ARRAY of a fixed32 header's CSTAB_<NAME>_<ARRAY>_FRAC: the part's output, in capitals."""
    return registry.part(part).output.upper()


def fixed_body(form, part: str, p: str, fixed, fmt, program: Program | None = None, targets=None,
               reads=None) -> str:
    """cstab_<name>_<part>'s body in int32: the integer sincos of the angles its program reads, one
    operation per line with its shifts (fixed.py's plan), the outputs in the array's binary point.
    A frame's part (kinematics/c.py) gives its `program`, output `targets` and arguments `reads`."""
    from .fixed import live

    program = _program(form, part) if program is None else program
    names = _input_names(form)
    needed = live(program, fixed)
    used = set(np.flatnonzero(needed[: program.n_inputs]).tolist())
    alive = needed[program.n_inputs:]
    n = form.dof
    lines = []
    trig = [i for i, j in enumerate(form.joints) if j.type != "prismatic" and (2 * i in used or 2 * i + 1 in used)]
    for i in trig:
        offset = int(fmt.offsets[i])
        # the offset added in 64 bits: every int32 q gives its own angle, none overflows
        angle = f"q[{i}]" if offset == 0 else f"(int64_t)q[{i}] + INT64_C({offset})"
        lines += [f"    int32_t c{i}, s{i};", f"    {p}_sincos({angle}, &s{i}, &c{i});"]
    lines += _unused_arguments(form, part, used, trig, reads)

    def operand(k: int, shift: int = 0) -> str:
        if k < 0:
            return f"INT32_C({int(fixed.const_int[-1 - k]) >> shift})"
        text = f"t{k - program.n_inputs}" if k >= program.n_inputs else names[k]
        return f"({text} >> {shift})" if shift else text

    for t, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        if not alive[t]:
            continue
        # sums, differences and negations in uint32, turned back to int32: the same bits inside the
        # certified box (where nothing overflows, fixed.py), and no undefined behaviour outside it
        if op == NEG:
            expr = f"(int32_t)(0u - (uint32_t){operand(a)})"
        elif op == MUL:
            expr = f"(int32_t)(((int64_t){operand(a)} * {operand(b)}) >> {int(fixed.shift0[t])})"
        else:
            s0, s1 = int(fixed.shift0[t]), int(fixed.shift1[t])
            left = None if s0 < 0 else operand(a, s0)
            right = None if s1 < 0 else operand(b, s1)
            sign = C_OPERATORS[op]
            expr = (f"(int32_t)((uint32_t){left} {sign} (uint32_t){right})" if left and right else left if left else
                    f"(int32_t)(0u - (uint32_t){right})" if right and sign == "-" else right if right else "INT32_C(0)")
        lines.append(f"    const int32_t t{t} = {expr};")
    targets, after = _targets(part, n) if targets is None else (targets, [])
    for target, k, gone in zip(targets, program.outputs.tolist(), fixed.out_dropped):
        if k == Program.ZERO or gone:
            lines.append(f"    {target} = 0;")
        else:
            shift = fixed.operand_frac(k) - fixed.out_frac
            lines.append(f"    {target} = {operand(k, shift)};")
    return "\n".join(lines + after) + "\n"


def native_header(form: Computation, mode: str) -> NativeHeader | None:
    """The header evaluating `mode` (a real type) for forms/native.py: every part the form has a
    program for, the derived parts of these, and their loaded functions (float and double); a fixed32 header takes and gives
    its arrays in their binary points (CSTAB_<NAME>_<ARRAY>_FRAC), converted by its own macros."""
    parts = tuple(part for part in registry.primitive() if part == "torque" or part in form.parts)
    if not REALS[mode].floating:
        if form.loaded:  # no fixed32 header: a payload is computed in float or double
            return None
        fracs = (("q", "Q"), ("qd", "QD"), ("qdd", "QDD")) + tuple((part, _array(part)) for part in parts)
        return NativeHeader("fixed32", "exact", parts, parts, fracs)
    derived = registry.derivable(mode, parts)
    return NativeHeader(mode, "exact", parts + derived,
                        parts + derived + tuple(f"{part}{LOADED}" for part in parts if part in form.loaded))

"""C for the computed form (`cstab build --method compute`): straight-line RNEA, or its compact table."""

from __future__ import annotations

import numpy as np

from ...cgen.header import SINCOS_OPERATIONS, friction_rounding, header_bytes, literal, provenance_rows, skeleton
from ...resources import render
from .computation import Computation, input_box
from .program import C_OPERATORS, NEG, Program, slots


def generate(form: Computation, name: str, real: str, interp: str, filename: str | None) -> str:
    """The header of a computed form: the same skeleton, the body straight-line RNEA."""
    p = f"cstab_{name}"
    ops = form.counts
    rows = provenance_rows(form)
    rows.append(f"computed:     recursive Newton-Euler for this robot, {ops['multiplications']} multiplications + "
                f"{ops['additions']} additions, straight-line;")
    target = "exact (no --max-error)" if form.tolerance_spec == "0" else f"--max-error {form.tolerance_spec}"
    rows.append(f"              {int(form.pruned.sum())} inertial parameters pruned, target {target}")
    for d in form.dropped:
        rows.append(f"dropped:      {d.name}: {d.reason} (held at {form.reference[d.joint]:g}, exact)")
    rows.append(f"error bound:  certified for {real} over the ranges and state bounds, per joint [N·m or N]")
    rows.append("              (pruning + rounding, derived, not sampled):")
    bound = form.certified_error(real) + friction_rounding(form, real, output_magnitude(form))
    rows.append("  " + ", ".join(f"{j.name} {b:.3g}" for j, b in zip(form.joints, bound)))
    rows.append(f"storage:      no table; {header_bytes(form, real)} bytes of {real} constants in the code; libm calls: none")
    evaluation = (
        " * tau = rnea(q, qd, qdd), computed: no table, no interpolation. The error bound\n"
        " * above holds for q within the ranges listed (a periodic joint: within that\n"
        " * turn) and |qd|, |qdd| within the state bounds. Outside the ranges q is not\n"
        f" * clamped but computed as given (cstab_{name}_in_range() says whether q is\n"
        " * inside); the own sine and cosine need |q| < 1e5 rad. With\n"
        f" * CSTAB_{name.upper()}_COMPACT defined as 1 (the default under -Os) the same operations,\n"
        " * in the same order, are read from a table: far less code, slower.\n"
    )
    return skeleton(form, name, real, filename, title="computed inverse dynamics", about=rows, interp="exact",
                    evaluation=evaluation, grid=helpers(form, p, real) + tables(form, p, name.upper(), real),
                    lookup=body(form, p, real, name.upper()))


def output_magnitude(form: Computation) -> np.ndarray:
    """(n,) bound of |tau| without friction over the state bounds, from the program's magnitudes."""
    from .program import magnitudes

    if form.provenance.friction is None:
        return np.zeros(form.dof)
    bound = magnitudes(form.program, input_box(form, form.offsets)[0])
    fetch = lambda k: 0.0 if k == Program.ZERO else bound[k] if k >= 0 else abs(form.program.constants[-1 - k])  # noqa: E731
    return np.array([fetch(k) for k in form.program.outputs.tolist()])


def trig_joints(form) -> list[int]:
    """Joints whose cos or sin the program reads (each costs one sincos call)."""
    used = _used_inputs(form.program)
    return [i for i, j in enumerate(form.joints) if j.type != "prismatic" and (2 * i in used or 2 * i + 1 in used)]


def operation_count(form, interp: str = "exact", real: str = "float") -> dict[str, int]:
    """Operations per call of the emitted cstab_<name>_torque: the program, the sincos calls and
    the angle offsets' additions."""
    ops = form.program.counts()
    joints = trig_joints(form)
    offsets = sum(1 for i in joints if form.offsets[i] != 0.0)
    return {"multiplications": ops["multiplications"] + len(joints) * SINCOS_OPERATIONS[real]["multiplications"],
            "additions": ops["additions"] + offsets + len(joints) * SINCOS_OPERATIONS[real]["additions"]}


def _input_names(form) -> list[str]:
    """C names of the program's 4n inputs: c<i>, s<i> (or q[i]) per joint, then qd[i], qdd[i]."""
    n = form.dof
    names = []
    for i, j in enumerate(form.joints):
        names += [f"q[{i}]", "/* unused */"] if j.type == "prismatic" else [f"c{i}", f"s{i}"]
    return names + [f"qd[{i}]" for i in range(n)] + [f"qdd[{i}]" for i in range(n)]


def _used_inputs(program: Program) -> set[int]:
    args = np.concatenate([program.arg0, program.arg1[program.op != NEG], program.outputs])
    return {int(k) for k in args if 0 <= k < program.n_inputs}


def helpers(form, p: str, real: str) -> str:
    """The header's own sincos, when any joint angle is used."""
    return render(f"sincos_{real}.c.in", p=p) if trig_joints(form) else ""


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


def tables(form, p: str, name: str, real: str) -> str:
    """The compact evaluation's table and literals, compiled where CSTAB_<NAME>_COMPACT is 1."""
    program = form.program
    rows, count = _code(program)
    code = ",\n".join(f"    {{{d}u, {a}u, {b}u}}" for d, a, b in rows) if rows else "    {0u, 0u, 0u}"
    values = [literal(v, real) for v in program.constants] or [literal(0.0, real)]
    return render("compact_tables.c.in", p=p, P=p.upper(), NAME=name, steps=max(len(rows), 1), slots=count,
                  code=code, literals_count=len(values), literals=", ".join(values))


def _compact(form, p: str, names: list[str], used: set[int]) -> str:
    program = form.program
    slot, _ = slots(program)
    inputs = "".join(f"        v[{k}] = {names[k]};\n" for k in sorted(used))
    outputs = []
    for i, k in enumerate(program.outputs.tolist()):
        if k == Program.ZERO:
            outputs.append(f"        tau[{i}] = 0;")
        elif k >= 0:
            outputs.append(f"        tau[{i}] = v[{int(slot[k])}];")
        else:
            outputs.append(f"        tau[{i}] = {p}_literals[{-1 - k}];")
    steps = "" if program.size else "        (void)t;\n"
    return render("compact.c.in", p=p, P=p.upper(), inputs=inputs + steps, outputs="\n".join(outputs) + "\n")


def body(form, p: str, real: str, name: str) -> str:
    """cstab_<name>_torque's body: sin and cos of the angles (plus the frames' offsets), then
    one operation per line (or, where CSTAB_<NAME>_COMPACT is 1, the same operations read
    from a table), then tau."""
    program = form.program
    names = _input_names(form)
    used = _used_inputs(program)
    n = form.dof
    lines = []
    trig = trig_joints(form)
    for i in trig:
        offset = float(form.offsets[i])
        angle = f"q[{i}]" if offset == 0.0 else f"q[{i}] + {literal(offset, real)}" if offset > 0 else \
            f"q[{i}] - {literal(-offset, real)}"
        lines.append(f"    {p}_real c{i}, s{i};")
        lines.append(f"    {p}_sincos({angle}, &s{i}, &c{i});")
    if not trig and not any(2 * i in used for i, j in enumerate(form.joints) if j.type == "prismatic"):
        lines.append("    (void)q;")
    for what, start in (("qd", 2 * n), ("qdd", 3 * n)):
        if not any(start + i in used for i in range(n)):
            lines.append(f"    (void){what};")

    def operand(k: int) -> str:
        if k >= program.n_inputs:
            return f"t{k - program.n_inputs}"
        if k >= 0:
            return names[k]
        text = literal(program.constants[-1 - k], real)
        return f"({text})" if text.startswith("-") else text

    lines.append(f"#if CSTAB_{name}_COMPACT")
    lines.append(_compact(form, p, names, used).rstrip("\n"))
    lines.append("#else")
    for t, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        expr = f"-{operand(a)}" if op == NEG else f"{operand(a)} {C_OPERATORS[op]} {operand(b)}"
        lines.append(f"    const {p}_real t{t} = {expr};")
    for i, k in enumerate(program.outputs.tolist()):
        lines.append(f"    tau[{i}] = {0 if k == Program.ZERO else operand(k)};")
    lines.append(f"#endif /* CSTAB_{name}_COMPACT */")
    return "\n".join(lines) + "\n"

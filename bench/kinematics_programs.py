"""`make bench`'s stand-in for a header's kinematics: a frame's pose, Jacobian and J̇ q̇ programs printed as C.

Until every header carries cstab_<name>_pose, cstab_<name>_jacobian and
cstab_<name>_jacobian_dot_qd (issue 33), section 9 of bench/run.py times the library's own
programs (cstab/forms/computed/kinematics: compile_kinematics) printed here with the computed
form's pieces (c.py: input names, the header's sincos, operands), one C statement per operation,
under the header's declarations:

    void cstab_<name>_pose(int f, const real q[DOF], real T[16]);            4x4, row-major [1, m]
    void cstab_<name>_jacobian(int f, const real q[DOF], real J[6 * DOF]);   rows vx vy vz wx wy wz
    void cstab_<name>_jacobian_dot_qd(int f, const real q[DOF], const real qd[DOF], real a[6]);
                                                                            [m/s², rad/s²]

for the one frame compiled (f is 0). Bench-only: the package writes the real header.
"""

from __future__ import annotations

from cstab.forms.computed import c
from cstab.forms.computed.program import NEG
from cstab.resources import render

SIGNATURES = {  # part -> its arguments after `int f`
    "pose": "const {p}_real q[{n}], {p}_real T[16]",
    "jacobian": "const {p}_real q[{n}], {p}_real J[{m}]",
    "jacobian_dot_qd": "const {p}_real q[{n}], const {p}_real qd[{n}], {p}_real a[6]",
}
OUTPUTS = {"pose": "T", "jacobian": "J", "jacobian_dot_qd": "a"}


def _body(kin, part: str, p: str, real: str) -> list[str]:
    """Frame 0's `part` program: sincos of the angles it reads, one line per operation, its outputs."""
    program = kin.frames[0].programs[part]
    names = c._input_names(kin)
    lines = ["    (void)f;"]
    trig = c.trig_joints(kin, program)
    for i in trig:
        lines += c._sincos(kin, p, real, i)
    used = c._used_inputs(program)
    if not trig and not any(2 * i in used for i, j in enumerate(kin.joints) if j.type == "prismatic"):
        lines.append("    (void)q;")
    if part == "jacobian_dot_qd" and not any(2 * kin.dof + i in used for i in range(kin.dof)):
        lines.append("    (void)qd;")
    operand = c._operand(program, names, real)
    for k, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        expr = f"-{operand(a)}" if op == NEG else f"{operand(a)} {c.C_OPERATORS[op]} {operand(b)}"
        lines.append(f"    const {p}_real t{k} = {expr};")
    out = OUTPUTS[part]
    lines += [f"    {out}[{col}] = {0 if k == program.ZERO else operand(k)};"
              for col, k in enumerate(program.outputs.tolist())]
    return lines


def header(kin, name: str = "arm", real: str = "double") -> str:
    """A header of frame 0's kinematics (the module's docstring); its definitions where
    CSTAB_<NAME>_IMPLEMENTATION is defined."""
    p, n, upper = f"cstab_{name}", kin.dof, name.upper()
    ctype = {"float": "float", "double": "double"}[real]
    out = [f"/* bench stand-in: the kinematics of frame {kin.names[0]} (bench/kinematics_programs.py) */",
           f"#ifndef CSTAB_{upper}_KINEMATICS_H", f"#define CSTAB_{upper}_KINEMATICS_H",
           f"typedef {ctype} {p}_real;", f"#define CSTAB_{upper}_FRAMES 1"]
    for part, args in SIGNATURES.items():
        out.append(f"void {p}_{part}(int f, {args.format(p=p, n=n, m=6 * n)});")
    out += [f"#ifdef CSTAB_{upper}_IMPLEMENTATION", "#include <stdint.h>", render(f"sincos_{real}.c.in", p=p)]
    for part, args in SIGNATURES.items():
        out += [f"void {p}_{part}(int f, {args.format(p=p, n=n, m=6 * n)})", "{", *_body(kin, part, p, real), "}"]
    out += [f"#endif /* CSTAB_{upper}_IMPLEMENTATION */", f"#endif /* CSTAB_{upper}_KINEMATICS_H */", ""]
    return "\n".join(out)

"""The C of a form's frames: pose, Jacobian and J̇ q̇ in every header, one emitter for every family.

Whatever the form (grid, plan, computed), its header's frames are the same programs (build.py),
so this is the one emitter of their C, registered with cgen (`register_frames`, from the computed
family's __init__.py) and called by the header skeleton for any form carrying `kinematics`. Per
frame f (index 0 = the first --frame) and part, a static function of straight-line code (the
computed form's own pieces, c.py: input names, the header's sincos of q + offset, operands; in
int32 with fixed.py's plan for fixed32) and one public dispatcher per part:

    void cstab_<name>_pose(int f, const real q[DOF], real T[16]);
    void cstab_<name>_jacobian(int f, const real q[DOF], real J[6 * DOF]);
    void cstab_<name>_jacobian_dot_qd(int f, const real q[DOF], const real qd[DOF], real a[6]);

(an f outside 0 .. CSTAB_<NAME>_FRAMES - 1 writes zeros). A float or double header wraps its
periodic joints first (the header's own wrap, forms/wrap.py), as Python's evaluation does
(evaluate.py), so that both compute the same numbers. The header comment lists each frame and
its certified bound per output row, rounded up: rotation rows [1], origin [m], Jacobian rows
[m/s or rad/s per unit rate, |qd_j| <= 1], J̇ q̇ [m/s², rad/s²].
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ....cgen.header import SINCOS_OPERATIONS
from ....errors import CstabError, UnsupportedReal
from ....units import upward
from ...parts import FRAME_PARTS
from ..c import (
    _input_names,
    _operand,
    _sincos,
    _unused_arguments,
    _used_inputs,
    fixed_body,
    straight_line,
    trig_joints,
)
from ..program import Program, merged


@dataclass
class FrameSections:
    """What the skeleton puts in a header for its frames."""

    macros: str = ""  # CSTAB_<NAME>_FRAMES, the frames' enum, CSTAB_<NAME>_HAS_<PART>, fixed32 binary points
    helpers: str = ""  # the static per-frame functions
    declarations: list[str] = field(default_factory=list)
    definitions: list[str] = field(default_factory=list)
    rows: list[str] = field(default_factory=list)  # the header comment's rows


def frame_macro(name: str) -> str:
    """A frame name as the tail of a C macro: 'panda_hand_tcp' -> 'PANDA_HAND_TCP'."""
    text = re.sub(r"[^0-9A-Za-z_]", "_", name).upper()
    return "F" + text if text[:1].isdigit() else text


def enum_names(kin) -> list[str]:
    """Each frame's macro tail, made distinct (a second 'A_B' becomes 'A_B_2')."""
    out: list[str] = []
    for name in kin.names:
        tail, k = frame_macro(name), 2
        while tail in out:
            tail, k = f"{frame_macro(name)}_{k}", k + 1
        out.append(tail)
    return out


def operation_count(kin, f: int, part: str, real: str) -> dict[str, int]:
    """Multiplications and additions of one call of frame f's `part`: its program, its sincos calls
    and the angle offsets' additions."""
    program = fused_program(kin.frames[f]) if part == FUSED else kin.frames[f].programs[part]
    if part == FUSED and real == "fixed32":  # the two calls
        one, two = (operation_count(kin, f, x, real) for x in ("pose", "jacobian"))
        return {key: one[key] + two[key] for key in one}
    ops = program.counts()
    joints = trig_joints(kin, program)
    offsets = sum(1 for i in joints if kin.offsets[i] != 0.0)
    return {"multiplications": ops["multiplications"] + len(joints) * SINCOS_OPERATIONS[real]["multiplications"],
            "additions": ops["additions"] + offsets + len(joints) * SINCOS_OPERATIONS[real]["additions"]}


def fused_program(fk) -> Program:
    """A frame's pose and Jacobian as one program (program.merged), made once."""
    found = fk.__dict__.get("_fused")
    if found is None:
        found = merged(fk.programs["pose"], fk.programs["jacobian"])
        fk.__dict__["_fused"] = found
    return found


def _targets(part: str, n: int) -> list[str]:
    p = FRAME_PARTS[part]
    return [f"{p.output}[{k}]" for k in range(p.size(n))]


def _float_body(kin, program: Program, part: str, p: str, real: str, targets=None) -> str:
    """A frame's part in float or double: sincos of the angles it reads, one operation per line
    (into `targets`, default the part's output array)."""
    names = _input_names(kin)
    used = _used_inputs(program)
    trig = trig_joints(kin, program)
    lines = [line for i in trig for line in _sincos(kin, p, real, i)]
    lines += _unused_arguments(kin, part, used, trig, FRAME_PARTS[part].inputs)
    lines += straight_line(program, _operand(program, names, real), p, _targets(part, kin.dof) if targets is None
                           else targets, early=part != "jacobian_dot_qd")
    return "\n".join(lines) + "\n"


# The pose and the Jacobian in one call (libfranka's pose and zeroJacobian, what a Cartesian controller
# asks for together): one sincos per joint and the chain's rotations once, the same numbers bit for bit.
FUSED = "pose_jacobian"
FUSED_ABOUT = ("Frame f's pose (as {name}_pose) and Jacobian (as {name}_jacobian) at q in one call, the same\n"
               "   numbers bit for bit: the joints' sines and cosines and the chain's rotations computed once.")


def _fused(kin, fk, k: int, p: str, P: str, real: str, fixed: bool) -> str:
    """Frame k's static pose_jacobian: the merged program of its pose and Jacobian (program.merged:
    each value computed once), or in fixed32, whose two programs have binary points of their own,
    the two calls."""
    args = f"const {p}_real q[{P}_DOF], {p}_real T[16], {p}_real J[6 * {P}_DOF]"
    if fixed:
        body = f"    {p}_pose_{k}(q, T);\n    {p}_jacobian_{k}(q, J);\n"
    else:
        body = _float_body(kin, fused_program(fk), "pose", p, real, _targets("pose", kin.dof) + _targets("jacobian", kin.dof))
    return f"static void {p}_{FUSED}_{k}({args})\n{{\n{body}}}\n"


def fused_in(parts) -> bool:
    """Whether a header holding `parts` has pose_jacobian: it holds the pose and the Jacobian."""
    return "pose" in parts and "jacobian" in parts


def _dispatcher(kin, name: str, args: str, call: str, outputs, about: str, p: str, P: str,
                wrapped: bool) -> tuple[str, str]:
    """(declaration, definition) of the public cstab_<name>_<name>(f, ...): the header's wrap of q
    (`wrapped`), then frame f's static function called with `call`; another f writes zeros into
    each (array, size) of `outputs`."""
    prelude = f"    {p}_real wrapped[{P}_DOF];\n    q = {p}_wrapped(q, wrapped);\n" if wrapped else ""
    cases = "".join(f"    case {k}: {p}_{name}_{k}({call}); return;\n" for k in range(len(kin.frames)))
    zeros = "".join(f"        for (k = 0; k < {size}; ++k) {array}[k] = 0;\n" for array, size in outputs)
    body = (f"{prelude}    switch (f) {{\n{cases}    default: break;\n    }}\n"
            f"    {{\n        int k;\n{zeros}    }}\n")
    return (f"/* {about}\n   f: {P}_FRAME_<FRAME>; another f writes zeros. */\nvoid {p}_{name}({args});\n",
            f"void {p}_{name}({args})\n{{\n{body}}}\n")


def _arguments(part: str, p: str, P: str, frame_index: bool) -> str:
    fp = FRAME_PARTS[part]
    args = [a.replace("R ", f"{p}_real ") for a in fp.arguments(f"{P}_DOF")]
    return ", ".join(args if frame_index else args[1:])


def sections(form, p: str, P: str, real: str, parts, wrapped: bool, has_sincos: bool, fracs=None) -> FrameSections:
    """The frames' C for a header of `form` (its `kinematics`) in `real`: the parts of FRAME_PARTS
    among `parts`; `wrapped`: the header wraps its periodic joints (p_wrapped); `has_sincos`: it
    has its sincos already (else the frames bring it); `fracs`: a fixed32 header's binary points of
    q, qd, qdd, which the frames' programs must share."""
    kin = form.kinematics
    wanted = [part for part in FRAME_PARTS if part in parts]
    out = FrameSections()
    if kin is None or not wanted:
        return out
    fmt = None
    if real == "fixed32":
        from ..fixed import formats

        fmt = formats(kin)
        if fracs is not None and (fmt.q, fmt.qd) != tuple(fracs[:2]):
            raise CstabError(f"internal error: the frames' binary points of q, qd ({fmt.q}, {fmt.qd}) are not the "
                             f"header's {tuple(fracs[:2])}")
        for f in kin.frames:
            missing = [part for part in wanted if part not in f.fixed]
            if missing:
                raise UnsupportedReal(f" fixed32: frame {f.frame.name}'s {', '.join(missing)} could overflow int32 "
                                      "(no fixed-point plan); use --real float or double, or another --frame", "real")
    tails = enum_names(kin)
    n = kin.dof
    count = (f"#define {P}_FRAMES {len(kin.frames)} /* frames f = 0 .. {P}_FRAMES - 1 of the pose, jacobian and "
             "jacobian_dot_qd */")
    macros = [count,
              "enum { " + ", ".join(f"{P}_FRAME_{t} = {k}" for k, t in enumerate(tails)) + " };"]
    macros += [f"#define {P}_HAS_{part.upper()} 1" for part in wanted]
    fused = fused_in(wanted)
    if fused:
        macros.append(f"#define {P}_HAS_{FUSED.upper()} 1")
    helpers = []
    for k, fk in enumerate(kin.frames):
        for part in wanted:
            program = fk.programs[part]
            if fmt is None:
                body = _float_body(kin, program, part, p, real)
            else:
                plan = fk.fixed[part]
                body = fixed_body(kin, part, p, plan, fmt, program=program, targets=_targets(part, n),
                                  reads=FRAME_PARTS[part].inputs)
                macros.append(f"#define {P}_FRAME_{tails[k]}_{FRAME_PARTS[part].output}_FRAC {plan.out_frac} "
                              f"/* {FRAME_PARTS[part].output}[] of frame {k} = integer * 2^-FRAC */")
            helpers.append(f"static void {p}_{part}_{k}({_arguments(part, p, P, False)})\n{{\n{body}}}\n")
        if fused:
            helpers.append(_fused(kin, fk, k, p, P, real, fmt is not None))
    dispatchers = [(part, _arguments(part, p, P, True), ", ".join([*fp.inputs, fp.output]),
                    [(fp.output, fp.size_text(f"{P}_DOF"))], fp.about.replace("{NAME}", P).replace("{name}", p))
                   for part, fp in ((part, FRAME_PARTS[part]) for part in wanted)]
    if fused:
        dispatchers.append((FUSED, f"int f, const {p}_real q[{P}_DOF], {p}_real T[16], {p}_real J[6 * {P}_DOF]",
                            "q, T, J", [("T", "16"), ("J", f"6 * {P}_DOF")], FUSED_ABOUT.replace("{name}", p)))
    for name, args, call, outputs, about in dispatchers:
        declaration, definition = _dispatcher(kin, name, args, call, outputs, about, p, P, wrapped)
        out.declarations.append(declaration)
        out.definitions.append(definition)
    out.macros = "\n".join(macros) + "\n"
    trig = any(trig_joints(kin, fk.programs[part]) for fk in kin.frames for part in wanted)
    sincos = ""
    if trig and not has_sincos:
        from ....resources import render
        from ..c import fixed_sincos

        sincos = render(f"sincos_{real}.c.in", p=p) if fmt is None else fixed_sincos(p, fmt)
    out.helpers = sincos + "\n".join(helpers)
    out.rows = rows(kin, real, wanted, tails, P)
    return out


def rows(kin, real: str, wanted, tails, P: str) -> list[str]:
    """The header comment's rows: each frame, its operations, its certified bound per output row."""
    n = kin.dof
    out = [f"frames:       {len(kin.frames)}: " + ", ".join(wanted) + " of frame f (cstab_<name>_<part>(f, ...)), "
           "exact programs;",
           f"              certified per row for {real} over the ranges and velocity bounds (the rounding and the",
           "              model's snapped placements, derived, not sampled; rounded up):"]
    for k, fk in enumerate(kin.frames):
        counted = [*wanted, *([FUSED] if fused_in(wanted) else [])]
        ops = ", ".join(f"{part} {sum(operation_count(kin, k, part, real).values())}" for part in counted)
        out.append(f"  [{k}] {fk.frame.name} ({P}_FRAME_{tails[k]}): {ops} operations")
        for part in wanted:
            bound = np.asarray(fk.certified(part, real))
            if part == "pose":
                entries = bound.reshape(4, 4)
                rot = ", ".join(upward(float(entries[r, :3].max())) for r in range(3))
                org = ", ".join(f"{a} {upward(float(entries[r, 3]))}" for r, a in enumerate("xyz"))
                out.append(f"    pose: rotation rows [1] {rot}; origin [m] {org}")
            else:
                per_row = fk.rows(part, real, n)
                unit = "[m/s, rad/s per unit rate]" if part == "jacobian" else "[m/s², rad/s²]"
                out.append(f"    {part} {unit}: " + ", ".join(
                    f"{r} {upward(float(b))}" for r, b in zip(FRAME_PARTS[part].row_names(), per_row)))
    out += ["              body Jacobian: rows vx..vz and wx..wz each turned by R^T (R = T's rotation); a tool",
            "              offset p_t [m] in the frame known at run time: origin + R p_t, v_t = v - (R p_t) x w,",
            "              a_t = a - (R p_t) x dw + w x (w x R p_t) (docs/kinematics.md)"]
    return out

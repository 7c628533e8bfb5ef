"""C for plans (`cstab build --method plan`): basis values, their products, and each coefficient's sum."""

from __future__ import annotations

import numpy as np

from ...cgen import sums
from ...cgen.header import SINCOS_OPERATIONS, literal, provenance_rows, skeleton
from ...cgen.sums import bound_rows, reduction_rows, rounding_bound
from ...errors import UnsupportedReal
from ...reduce.economies import TABULATED
from ...resources import render
from .. import parts as registry
from ..native import NativeHeader
from ..reals import REALS as REAL_TYPES
from ..wrap import angle_size, wrap_of
from .plan import Plan


def generate(plan: Plan, name: str, real: str, interp: str, filename: str | None, parts=None) -> str:
    """The header of a plan: no table, exact sums of basis products; a function for each of `parts`."""
    parts = registry.names() if parts is None else parts
    if not REAL_TYPES[real].supports(plan.kind):
        raise UnsupportedReal(f" {real} is emitted for computed forms only (--method compute, or --max-error's "
                              "choice, which then compiles only those)", "real")
    p = f"cstab_{name}"
    evaluation = (" * tau_i = G_i(q) + sum_j I_ij(q) qdd_j + sum_{j<=k} C_ijk(q) qd_j qd_k, with the\n"
                  " * coefficients computed from the plan (no table: exact sums of basis products, a plan compiled by --max-error).\n"
                  " * Out of range: a revolute joint is evaluated as given (the expansion holds at\n"
                  " * every angle), a prismatic one is clamped to its range, as in Python;\n"
                  f" * cstab_{name}_in_range() says whether q lies in the ranges the error bound\n"
                  " * covers; a periodic joint is wrapped to one turn first (its bound holds up to\n"
                  f" * |q| <= {wrap_of(real).limit:g} rad, cstab_{name}_state_in_range()); dropped joints are not read.\n")
    return skeleton(
        plan, name, real, filename, title="configuration-space table", about=about(plan, real), interp="exact",
        evaluation=evaluation, grid=helpers(plan, p, real), constants=sums.constants(plan, p, real),
        bodies={part: _body(plan, part, p, real) for part in registry.primitive() if part in parts},
        parts=parts,
        part_bounds=part_bounds(plan, real),
    )


def part_bounds(plan: Plan, real: str) -> dict[str, np.ndarray] | None:
    """Part -> (n,) certified bound of the header's part: the plan's, plus the header's rounding in `real`."""
    bounds = plan.certified_parts()
    return None if bounds is None else {part: b + rounding(plan, real, part) for part, b in bounds.items()
                                 if not registry.part(part).derived}


def _body(plan: Plan, part: str, p: str, real: str) -> str:
    """A part's function body: the coefficients it needs from their terms, then the part's sum."""
    if part == "torque":
        return lookup(plan, p, real) + sums.products(plan, p) + sums.torques(plan, p)
    return lookup(plan, p, real, registry.part(part).kinds) + sums.part_body(plan, part, p, real)


def about(t: Plan, real: str) -> list[str]:
    rows = provenance_rows(t)
    kinds = sorted({s for s in t.storage if s})
    rows.append(f"plan:         {t.terms} terms over {len(t.alpha)} basis products (exact trigonometric expansion")
    rows.append(f"              per coefficient, pruned to --max-error {t.tolerance_spec}); values rounded as "
                f"{', '.join(kinds) or '-'}, written here as {real}")
    rows += reduction_rows(t)
    rows.append("error bound:  of the plan (pruning and the values' rounding), per joint [N·m or N]; no interpolation:")
    return rows + bound_rows(t, t.error_bound + rounding(t, real), real, "exact")


def rounding(t: Plan, real: str, part: str = "torque") -> np.ndarray:
    """The plan's `rounding_bound` of `part`: S = the terms of each coefficient, each at most |value|;
    and the basis values' own error where q is read: the header's sincos of an angle of size
    at most a (the ranges' ends, summed along a chain; a periodic joint's wrapped size, and the
    wrap's error added: forms/wrap.py) is off by computation.sincos_error (about (4 + a) u), and each
    step of the recurrence to cos kx, sin kx adds 3 u to it (Chebyshev terms: 3 u a step), so
    a product of basis values is off by at most the sum of its factors' errors (|values| <= 1)."""
    from ..computed.computation import sincos_error

    size = t.coefficient_magnitudes()
    spread = np.bincount(t.term_coefficient, minlength=len(t.ids)).astype(float)
    unit = REAL_TYPES[real].unit
    error = []  # per axis, per basis function: the bound of its value's error
    for b in t.bases:
        joints = [t.joints[j] for j in (b.joints or (b.joint,))]
        # a periodic joint is wrapped first (forms/wrap.py): its |q| is wrap.angle_size, off by wrap's error
        angle = sum(angle_size(j, real) if j.periodic else max(abs(j.lower), abs(j.upper)) for j in joints)
        wrapping = sum(wrap_of(real).error for j in joints if j.periodic)
        k = np.arange(b.size) if b.kind != "trig" else np.array([0] + [m for m in range(1, b.degree + 1) for _ in (0, 1)])
        first = float(sincos_error(real, angle)) + 2 * unit + wrapping if b.kind == "trig" else 4 * unit
        error.append(np.where(k > 0, first + 3 * unit * np.maximum(k - 1, 0), 0.0))
    term_error = np.array([sum(error[a][f] for a, f in enumerate(row) if f) for row in t.alpha]) if len(t.alpha) \
        else np.zeros(0)
    moved = np.zeros(len(t.ids))
    np.add.at(moved, t.term_coefficient, np.abs(t.value) * term_error[t.term_alpha] if len(t.value) else 0.0)
    return rounding_bound(size, spread, t, real, part, moved)


def helpers(plan, p: str, real: str) -> str:
    """Static helpers a plan's torque needs: sincos when any revolute basis is used."""
    trig = any(b.kind == "trig" and b.degree > 0 for b in plan.bases)
    # sin and cos without libm: x = k·π/2 + r, |r| <= π/4 (π/2 in parts), then Cephes' minimax
    # polynomials for sinf/cosf (float) or sin/cos (double) on [-π/4, π/4]
    return render(f"sincos_{real}.c.in", p=p) if trig and len(plan.alpha) else ""


def lookup(plan, p: str, real: str, kinds: tuple[int, ...] | None = None) -> str:
    """Body that fills c[] (tabulated coefficients, canonical order) from the plan's terms: all
    of them, or those of `kinds` (a part's), with only the basis products these read."""
    status = plan.status
    tab = np.flatnonzero(status == TABULATED)
    wanted = [col for col, coef in enumerate(tab) if kinds is None or plan.ids[coef, 0] in kinds]
    if not wanted:
        return "    (void)q;\n"
    lines = [f"    {p}_real c[{len(tab)}];"]
    rows = sorted({int(r) for col in wanted for r in plan.term_alpha[plan.term_coefficient == tab[col]]})
    used_axes = sorted({a for r in rows for a in np.flatnonzero(plan.alpha[r])})
    if not used_axes:
        lines.append("    (void)q;")
    for a in used_axes:
        b = plan.bases[a]
        j, size = b.joint, b.size
        of = " + ".join(f"q[{k}]" for k in b.joints)
        lines.append(f"    {p}_real p{j}[{size}]; /* basis of {of}: {' '.join(b.names())} */")
    for a in used_axes:
        b = plan.bases[a]
        j = b.joint
        lines.append(f"    p{j}[0] = 1;")
        if b.kind == "trig":
            angle = " + ".join(f"q[{k}]" for k in b.joints)
            lines.append(f"    {p}_sincos({angle}, &p{j}[2], &p{j}[1]);")
            for k in range(2, b.degree + 1):
                c, s, pc, ps = 2 * k - 1, 2 * k, 2 * k - 3, 2 * k - 2
                lines.append(f"    p{j}[{c}] = p{j}[{pc}] * p{j}[1] - p{j}[{ps}] * p{j}[2];")
                lines.append(f"    p{j}[{s}] = p{j}[{ps}] * p{j}[1] + p{j}[{pc}] * p{j}[2];")
        else:
            mid, inv = literal(b.lower + b.upper, real), literal(1.0 / (b.upper - b.lower), real)
            lines.append(f"    p{j}[1] = (2 * q[{j}] - {mid}) * {inv};")
            lines.append(f"    if (!(p{j}[1] >= -1)) p{j}[1] = -1; /* clamped to the range, as grids are */")
            lines.append(f"    if (p{j}[1] > 1) p{j}[1] = 1;")
            for k in range(2, b.size):
                lines.append(f"    p{j}[{k}] = 2 * p{j}[1] * p{j}[{k - 1}] - p{j}[{k - 2}];")
    factors = [[f"p{plan.bases[a].joint}[{f}]" for a, f in enumerate(row) if f] for row in plan.alpha]
    names = {}
    for row, fs in enumerate(factors):
        if row not in rows:
            continue
        if len(fs) >= 2:
            names[row] = f"b{row}"
            lines.append(f"    const {p}_real b{row} = {' * '.join(fs)};")
        elif len(fs) == 1:
            names[row] = fs[0]
    for col in wanted:
        coef = tab[col]
        sel = plan.term_coefficient == coef
        parts = []
        for value, row in zip(plan.value[sel], plan.term_alpha[sel]):
            lit = literal(value, real)
            parts.append(lit if row not in names else f"{lit} * {names[row]}")
        name = plan.coefficients.name(*plan.ids[coef])
        lines.append(f"    c[{col}] = " + "\n             + ".join(parts) + f"; /* {name} */")
    return "\n".join(lines) + "\n"


def operation_count(plan, interp: str = "exact", real: str = "float", part: str = "torque") -> dict[str, int]:
    """Multiplications and additions per call of the emitted plan evaluation of `part` (sincos included)."""
    tab = set(np.flatnonzero(plan.status == TABULATED).tolist())
    if part == "torque":
        ops = sums.operation_count(plan)
    else:
        tab = {c for c in tab if plan.ids[c, 0] in registry.part(part).kinds}
        ops = sums.part_operations(plan, part)
    mul, add = ops["multiplications"], ops["additions"]
    rows = sorted({int(r) for c in tab for r in plan.term_alpha[plan.term_coefficient == c]})
    used_axes = sorted({a for r in rows for a in np.flatnonzero(plan.alpha[r])})
    for a in used_axes:
        b = plan.bases[a]
        if b.kind == "trig":
            sincos = SINCOS_OPERATIONS[real]
            mul, add = mul + sincos["multiplications"], add + sincos["additions"] + len(b.joints) - 1  # angle, sincos
            mul, add = mul + 4 * (b.degree - 1), add + 2 * (b.degree - 1)
        else:
            mul, add = mul + 2 + 2 * (b.size - 2), add + 1 + (b.size - 2)
    for row in rows:
        mul += max(0, int(np.count_nonzero(plan.alpha[row])) - 1)
    for coef in tab:
        rows = plan.term_alpha[plan.term_coefficient == coef]
        mul += int(sum(1 for r in rows if plan.alpha[r].any()))
        add += len(rows) - 1
    return {"multiplications": int(mul), "additions": int(add)}


def native_header(plan: Plan, mode: str) -> NativeHeader:
    """The header evaluating `mode` for forms/native.py: in double, every part, the derived ones
    included (and the primitive ones' loaded functions, for a plan built with --payload)."""
    primitive = registry.primitive()
    loaded = tuple(registry.loaded_name(part) for part in registry.loadable()) if plan.payload_basis is not None else ()
    derived = registry.derivable("double", primitive)
    return NativeHeader("double", "exact", primitive + derived, primitive + derived + loaded)

"""What grids and plans share in C: the torque sum tau_i = G_i + sum_j I_ij qdd_j + sum_{j<=k} C_ijk qd_j qd_k,
its rounding bound, and the header comment's reduction and bound rows.

Coefficients come from c[] (tabulated, in canonical order) or from the constants array; the
products qd_j qd_k are computed once. The operation count is taken from the same term list
that is printed, so what is counted is what is emitted.
"""

from __future__ import annotations

import numpy as np

from ..forms import parts as registry
from ..forms.base import Form
from ..forms.reals import REALS as REAL_TYPES
from ..units import per_joint, upward
from ..model.coefficients import C, G, I
from ..reduce.economies import CONSTANT, TABULATED, coefficient_weights, state_bounds
from .header import c_list, friction_rounding, header_bytes, literal


def constants(t: Form, p: str, real: str) -> str:
    """The constants array: coefficients that do not vary with q."""
    idx = np.flatnonzero(t.status == CONSTANT)
    if not len(idx):
        return ""
    names = " ".join(t.coefficients.name(*t.ids[i]) for i in idx)
    values = c_list([t.constant[i] for i in idx], real)
    return (f"\n/* Coefficients that do not vary over the grid: {names} */\n"
            f"static const {p}_real {p}_constants[{len(idx)}] = {{{values}}};\n")


def terms(t: Form) -> list[list[tuple[str, str | None, str]]]:
    """Per torque row: (coefficient expression, multiplier or None, name) of each term."""
    rows: list[list[tuple[str, str | None, str]]] = [[] for _ in range(t.dof)]
    col = const = 0
    for pos, (part, i, j, k) in enumerate(t.ids):
        status = t.status[pos]
        if status == TABULATED:
            source = f"c[{col}]"
            col += 1
        elif status == CONSTANT:
            source = f"@constants[{const}]"
            const += 1
        else:
            continue
        name = t.coefficients.name(part, i, j, k)
        if part == G:
            rows[i].append((source, None, name))
        elif part == I:
            rows[i].append((source, f"qdd[{j}]", name))
            if i != j:
                rows[j].append((source, f"qdd[{i}]", name))
        else:
            rows[i].append((source, f"v{j}_{k}", name))
    return rows


def velocity_products(t: Form) -> list[tuple[int, int]]:
    """(j, k) of the products qd_j qd_k that a live C_ijk multiplies."""
    return sorted({(j, k) for (part, _, j, k), ok in zip(t.ids.tolist(), t.live()) if part == C and ok})


def products(t: Form, p: str) -> str:
    """Velocity products the torques use, computed once; (void) for unused inputs."""
    used = velocity_products(t)
    lines = [f"    const {p}_real v{j}_{k} = qd[{j}] * qd[{k}];" for j, k in used]
    if not used:
        lines.append("    (void)qd;")
    if not np.any(t.live() & (t.ids[:, 0] == I)):
        lines.append("    (void)qdd;")
    return "".join(line + "\n" for line in lines)


def torques(t: Form, p: str) -> str:
    out = []
    for i, row in enumerate(terms(t)):
        if not row:
            out.append(f"    tau[{i}] = 0;")
            continue
        parts = []
        for n, (source, mult, name) in enumerate(row):
            source = source.replace("@", f"{p}_")
            expr = source if mult is None else f"{source} * {mult}"
            lead = f"    tau[{i}] = " if n == 0 else " " * (len(f"tau[{i}]") + 5) + "+ "
            parts.append(f"{lead}{expr}{';' if n == len(row) - 1 else ''} /* {name} */")
        out.append("\n".join(parts))
    return "\n".join(out) + "\n"


def operation_count(t: Form) -> dict[str, int]:
    """Multiplications and additions of the emitted products and torque sums."""
    rows = terms(t)
    count = sum(len(r) for r in rows)
    g_terms = sum(1 for r in rows for _, mult, _ in r if mult is None)
    rows_used = sum(1 for r in rows if r)
    return {"multiplications": len(velocity_products(t)) + count - g_terms, "additions": count - rows_used}


def reduction_rows(t) -> list[str]:
    """Dropped joints and coefficient counts (grids and plans)."""
    rows = [f"dropped:      {d.name}: {d.reason} (bound {upward(np.max(d.bound))})" for d in t.dropped]
    c = t.counts
    return rows + [f"coefficients: {c['kept']} tabulated, {c['constant']} constant, {c['pruned']} pruned"]


def bound_rows(t, bound: np.ndarray, real: str, interp: str) -> list[str]:
    return ["  " + per_joint(t.joints, bound),
            f"              (with this header's own rounding in {real} included)",
            f"storage:      {header_bytes(t, real)} bytes of {real} in this header (the HDF5 table may hold another "
            f"type); evaluation {interp}; libm calls: none"]


def rounding_bound(size: np.ndarray, spread: np.ndarray, t, real: str, part: str = "torque",
                   moved: np.ndarray | None = None) -> np.ndarray:
    """(n,) bound of what computing in `real` adds [N·m or N] (or the part's per-row measure,
    forms/parts.py): every stored number rounds once (relative u) and every
    operation once; a coefficient's value is a sum of at most S weighted numbers (`spread`),
    each at most its largest magnitude (`size`) times the interpolant's overshoot, and the
    part sums its terms: so at most (S + 3 + terms of the row) u per unit of sum_c max|c|
    times its worst multiplier; `moved` (K,) adds what each coefficient's value moves when the
    header's rounding of q moves where it is read (a grid's node coordinate)."""
    unit = REAL_TYPES[real].unit
    if part == "torque":
        weights = coefficient_weights(t)
    else:
        velocity, acceleration = state_bounds(t)
        weights = registry.part(part).weights(t.coefficients, velocity, acceleration)
    terms = (weights > 0).sum(axis=0)  # (n,) terms per row
    magnitude = size @ weights  # (n,) bound of the row without friction
    out = (unit * (spread + 3)[:, None] * size[:, None] * weights).sum(axis=0) + unit * terms * magnitude
    if moved is not None:
        out = out + moved @ weights
    return out + friction_rounding(t, real, magnitude) if part == "torque" else out


# --- the model's parts from the same coefficients (forms/parts.py) --------------------------------
def sources(t: Form, p: str) -> dict[int, str]:
    """Coefficient position -> its C expression: c[col] (tabulated, the col-th in canonical order)
    or p_constants[k]; pruned coefficients have none (they are 0)."""
    out, col, const = {}, 0, 0
    for pos, status in enumerate(t.status.tolist()):
        if status == TABULATED:
            out[pos] = f"c[{col}]"
            col += 1
        elif status == CONSTANT:
            out[pos] = f"{p}_constants[{const}]"
            const += 1
    return out


def columns(t: Form, kinds: tuple[int, ...]) -> tuple[int, int]:
    """[lo, hi): the tabulated columns holding coefficients of `kinds` (contiguous: canonical order
    is G, then I, then C)."""
    tab = t.ids[t.status == TABULATED, 0]
    inside = np.flatnonzero(np.isin(tab, kinds))
    return (int(inside[0]), int(inside[-1]) + 1) if len(inside) else (0, 0)


def part_body(t: Form, part: str, p: str, real: str) -> str:
    """What a part's function does after its coefficients are in c[]: assemble g, M, c or C."""
    n, src = t.dof, sources(t, p)
    ids = t.ids.tolist()
    half = literal(0.5, real)
    lines = []
    if part == "gravity":
        g = {i: src.get(pos) for pos, (kind, i, _, _) in enumerate(ids) if kind == G}
        lines += [f"    g[{i}] = {g[i] or 0};" for i in range(n)]
    elif part == "mass_matrix":
        m = {(i, j): src.get(pos) for pos, (kind, i, j, _) in enumerate(ids) if kind == I}
        for i in range(n):
            for j in range(i, n):
                lines.append(f"    M[{i * n + j}] = {m[i, j] or 0};")
                if i != j:
                    lines.append(f"    M[{j * n + i}] = M[{i * n + j}];")
    else:
        live = [(pos, i, j, k) for pos, (kind, i, j, k) in enumerate(ids) if kind == C and pos in src]
        if not live:
            lines.append("    (void)qd;")
        if part == "coriolis":
            pairs = sorted({(j, k) for _, _, j, k in live})
            lines += [f"    const {p}_real v{j}_{k} = qd[{j}] * qd[{k}];" for j, k in pairs]
            for i in range(n):
                row = [f"{src[pos]} * v{j}_{k}" for pos, r, j, k in live if r == i]
                lines.append(f"    cor[{i}] = " + (" + ".join(row) if row else "0") + ";")
        else:
            entries: dict[tuple[int, int], list[str]] = {}
            for pos, i, j, k in live:
                if j == k:
                    entries.setdefault((i, j), []).append(f"{src[pos]} * qd[{j}]")
                    continue
                lines.append(f"    const {p}_real h{pos} = {half} * {src[pos]}; /* Gamma_{i + 1}{j + 1}{k + 1} */")
                entries.setdefault((i, j), []).append(f"h{pos} * qd[{k}]")
                entries.setdefault((i, k), []).append(f"h{pos} * qd[{j}]")
            for i in range(n):
                for j in range(n):
                    lines.append(f"    C[{i * n + j}] = " + (" + ".join(entries.get((i, j), [])) or "0") + ";")
    return "".join(line + "\n" for line in lines)


def part_operations(t: Form, part: str) -> dict[str, int]:
    """Multiplications and additions of part_body as emitted (the lookup apart)."""
    ids = t.ids.tolist()
    live = [(i, j, k) for (kind, i, j, k), ok in zip(ids, t.live()) if kind == C and ok]
    if part in ("gravity", "mass_matrix"):
        return {"multiplications": 0, "additions": 0}
    if part == "coriolis":
        rows = len({i for i, _, _ in live})
        return {"multiplications": len({(j, k) for _, j, k in live}) + len(live), "additions": len(live) - rows}
    halves = sum(1 for _, j, k in live if j != k)
    terms = len(live) + halves  # C_ijj once, C_ijk (j < k) twice
    entries = len({(i, j) for i, j, _ in live} | {(i, k) for i, _, k in live})
    return {"multiplications": halves + terms, "additions": terms - entries}

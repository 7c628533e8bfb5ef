"""What grids and plans share in C: the torque sum tau_i = G_i + sum_j I_ij qdd_j + sum_{j<=k} C_ijk qd_j qd_k,
its rounding bound, and the header comment's reduction and bound rows.

Coefficients come from c[] (tabulated, in canonical order) or from the constants array; the
products qd_j qd_k are computed once. The operation count is taken from the same term list
that is printed, so what is counted is what is emitted.
"""

from __future__ import annotations

import numpy as np

from ..forms.base import Form
from ..model.coefficients import C, G, I
from ..reduce.economies import CONSTANT, TABULATED, coefficient_weights
from .header import REALS, c_list, friction_rounding, header_bytes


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
    rows = [f"dropped:      {d.name}: {d.reason} (bound {np.max(d.bound):.3g})" for d in t.dropped]
    c = t.counts
    return rows + [f"coefficients: {c['kept']} tabulated, {c['constant']} constant, {c['pruned']} pruned"]


def bound_rows(t, bound: np.ndarray, real: str, interp: str) -> list[str]:
    return ["  " + ", ".join(f"{j.name} {b:.3g}" for j, b in zip(t.joints, bound)),
            f"              (with this header's own rounding in {real} included)",
            f"storage:      {header_bytes(t, real)} bytes of {real} in this header (the HDF5 table may hold another "
            f"type); evaluation {interp}; libm calls: none"]


def rounding_bound(size: np.ndarray, spread: np.ndarray, t, real: str) -> np.ndarray:
    """(n,) bound of what computing in `real` adds [N·m or N]: every stored number rounds once
    (relative u) and every operation once; a coefficient's value is a sum of at most S weighted
    numbers (`spread`), each at most its largest magnitude (`size`) times the interpolant's
    overshoot, and the torque sums its terms: so at most (S + 3 + terms of the row) u per unit
    of sum_c max|c| times its worst multiplier."""
    unit = float(np.finfo(REALS[real][0]).eps) / 2
    weights = coefficient_weights(t)
    terms = (weights > 0).sum(axis=0)  # (n,) terms per torque row
    magnitude = size @ weights  # (n,) bound of |tau| without friction
    return ((unit * (spread + 3)[:, None] * size[:, None] * weights).sum(axis=0) + unit * terms * magnitude
            + friction_rounding(t, real, magnitude))

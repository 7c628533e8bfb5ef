"""The torque sum grids and plans share in C: tau_i = G_i + sum_j I_ij qdd_j + sum_{j<=k} C_ijk qd_j qd_k.

Coefficients come from c[] (tabulated, in canonical order) or from the constants array; the
products qd_j qd_k are computed once. The operation count is taken from the same term list
that is printed, so what is counted is what is emitted.
"""

from __future__ import annotations

import numpy as np

from ..coefficients import C, G, I
from ..form import Form
from ..reduce import CONSTANT, TABULATED
from .header import c_list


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

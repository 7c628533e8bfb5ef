"""C99 single-header generator: generate(table) returns the header text (template in templates/)."""

from __future__ import annotations

import re

import numpy as np

from . import __version__, cgen_compute, cgen_plan
from .coefficients import C, G, I
from .errors import OptionError
from .grid import INTERPOLATIONS
from .reduce import CONSTANT, TABULATED
from .resources import render
from .table import Table

REALS = {"float": (np.float32, ".9g", "f"), "double": (np.float64, ".17g", "")}
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def c_name(text: str) -> str:
    """A lower-case C identifier made from a robot name ('UR5-e' -> 'ur5_e', '2dof' -> 'r2dof')."""
    name = re.sub(r"[^0-9a-zA-Z_]", "_", text).lower().strip("_") or "robot"
    return "r" + name if name[0].isdigit() else name


def check_name(name: str) -> str:
    if not _IDENT.match(name):
        raise OptionError(f"--name {name!r} is not a valid C identifier; try --name {c_name(name)}")
    return name.lower()


def literal(value: float, real: str) -> str:
    """A C constant that round-trips `value` rounded to `real` ("float" or "double")."""
    kind, fmt, suffix = REALS[real]
    text = format(float(kind(value)), fmt)
    if not any(ch in text for ch in ".en"):
        text += ".0"
    return text + suffix


def _c_string(text: str) -> str:
    """A C string literal; bytes outside printable ASCII become octal escapes."""
    out = []
    for byte in text.encode("utf-8"):
        ch = chr(byte)
        out.append("\\" + ch if ch in '"\\' else ch if 32 <= byte < 127 else f"\\{byte:03o}")
    return '"' + "".join(out) + '"'


def _list(values, real: str | None = None) -> str:
    return ", ".join(literal(v, real) if real else str(v) for v in values)


def generate(table: Table, name: str | None = None, real: str = "float", interp: str = "linear",
             filename: str | None = None) -> str:
    """The whole header for `table`: C99, freestanding, byte-reproducible."""
    if real not in REALS:
        raise OptionError(f"--real {real!r}: choose float or double")
    if interp not in INTERPOLATIONS:
        raise OptionError(f"--interp {interp!r}: choose one of {', '.join(INTERPOLATIONS)}")
    name = check_name(name) if name else c_name(table.robot)
    p = f"cstab_{name}"
    P = f"CSTAB_{name.upper()}"
    kind = getattr(table, "kind", "grid")
    if kind == "compute":
        return _generate_compute(table, name, p, P, real, filename)
    is_plan = kind == "plan"
    kept = int((table.status == TABULATED).sum())
    axes = () if is_plan else table.grid.axes
    table_bytes = header_bytes(table, real)
    if is_plan:
        interp = "exact"
    fields = {
        "file": filename or f"{name}.h",
        "title": "configuration-space table",
        "robot": table.robot,
        "version": __version__,
        "about": _about(table, real, interp, table_bytes),
        "NAME": name.upper(),
        "name": name,
        "INTERP": interp.upper(),
        "evaluation": _evaluation(name, {"linear": "multilinear interpolation between grid nodes",
                       "cubic": "tensor-product Catmull-Rom (cubic) interpolation over 4 nodes per axis",
                       "nearest": "nearest grid node, the memo's quantized look-up",
                       "exact": "no table: exact sums of basis products, a plan compiled by --max-error"}[interp],
                                 plan=is_plan),
        "dof": table.dof,
        "table_bytes": table_bytes,
        "real": real,
        "joint_names": ", ".join(_c_string(n) for n in table.joint_names),
        "lower": _list([j.lower for j in table.joints], real),
        "upper": _list([j.upper for j in table.joints], real),
        "periodic": _list([int(j.periodic) for j in table.joints]),
        "grid": cgen_plan.helpers(table, p, real) if is_plan else (
            _grid(table, p, P, real, interp, kept) if kept and axes else ""),
        "constants": _constants(table, p, real),
        "table": "" if is_plan else (_table(table, p, P, real, kept) if kept else ""),
        "in_range": _in_range(table, p),
        "lookup": cgen_plan.lookup(table, p, real, literal) if is_plan else _lookup(p, P, interp, kept, len(axes)),
        "products": _products(table, p),
        "torques": _torques(table, p),
    }
    return render("header.h.in", **fields)


def header_rounding(table, real: str, interp: str) -> np.ndarray:
    """(n,) bound of what computing in `real` adds [N·m or N]: every stored number rounds once
    (relative u) and every operation once; a coefficient's value is a sum of at most S weighted
    numbers (S = 2^r corners, 4^r for cubic, the terms of a plan), each at most its largest
    magnitude times the interpolant's overshoot, and the torque sums its terms: so at most
    (S + 3 + terms of the row) u per unit of sum_c max|c| times its worst multiplier."""
    from .certify import CUBIC_LEBESGUE
    from .reduce import coefficient_weights

    unit = float(np.finfo(REALS[real][0]).eps) / 2
    size = np.zeros(len(table.ids))
    if getattr(table, "kind", "grid") == "plan":
        spread = np.bincount(table.term_coefficient, minlength=len(table.ids)).astype(float)
        np.add.at(size, table.term_coefficient, np.abs(table.value))
    else:
        r = len(table.grid.axes)
        spread = np.full(len(table.ids), float((4 if interp == "cubic" else 2) ** r))
        over = CUBIC_LEBESGUE**r if interp == "cubic" else 1.0
        tab = np.flatnonzero(table.status == TABULATED)
        flat = np.asarray(table.data).reshape(-1, len(tab)) if len(tab) else np.zeros((1, 0))
        size[tab] = over * np.abs(flat).max(axis=0) if flat.size else 0.0
        const = table.status == CONSTANT
        size[const] = np.abs(table.constant[const])
    weights = coefficient_weights(table)
    terms = (weights > 0).sum(axis=0)  # (n,) terms per torque row
    return (unit * (spread + 3)[:, None] * size[:, None] * weights).sum(axis=0) + unit * terms * (size @ weights)


def header_bytes(table, real: str) -> int:
    """Bytes of numbers a header of `table` holds in `real`: tabulated data and constants (grid),
    term values and constants (plan), the program's constants (computed form)."""
    itemsize = np.dtype(REALS[real][0]).itemsize
    kind = getattr(table, "kind", "grid")
    if kind == "compute":
        return int(table.program.constants.size * itemsize)
    if kind == "plan":
        return int((table.terms + table.counts["constant"]) * itemsize)
    return int((table.grid.size * int((table.status == TABULATED).sum()) + table.counts["constant"]) * itemsize)


def _evaluation(name: str, how: str, plan: bool = False) -> str:
    """The header comment's paragraph on how torques are evaluated (tables and plans)."""
    if plan:
        return (" * tau_i = G_i(q) + sum_j I_ij(q) qdd_j + sum_{j<=k} C_ijk(q) qd_j qd_k, with the\n"
                f" * coefficients computed from the plan ({how}).\n"
                " * Out of range: a revolute joint is evaluated as given (the expansion holds at\n"
                " * every angle), a prismatic one is clamped to its range, as in Python;\n"
                f" * cstab_{name}_in_range() says whether q lies in the ranges the error bound\n"
                " * covers; dropped joints are not read. The own sine and cosine need |q| < 1e5 rad.\n")
    return (" * tau_i = G_i(q) + sum_j I_ij(q) qdd_j + sum_{j<=k} C_ijk(q) qd_j qd_k, with the\n"
            f" * coefficients looked up in the table ({how}).\n"
            " * Out of range: a bounded joint outside the table's range is clamped to its\n"
            f" * edge (cstab_{name}_in_range() says whether q is inside); periodic joints\n"
            " * wrap; dropped joints are not read. q must be finite (|q| < 1e6 rad or m).\n")


def _generate_compute(form, name: str, p: str, P: str, real: str, filename: str | None) -> str:
    """The header of a computed form: the same skeleton, the body straight-line RNEA."""
    ops = form.counts
    rows = _provenance_rows(form)
    rows.append(f"computed:     recursive Newton-Euler for this robot, {ops['multiplications']} multiplications + "
                f"{ops['additions']} additions, straight-line;")
    target = "exact (no --max-error)" if form.tolerance_spec == "0" else f"--max-error {form.tolerance_spec}"
    rows.append(f"              {int(form.pruned.sum())} inertial parameters pruned, target {target}")
    for d in form.dropped:
        rows.append(f"dropped:      {d.name}: {d.reason} (held at {form.reference[d.joint]:g}, exact)")
    rows.append(f"error bound:  certified for {real} over the ranges and state bounds, per joint [N·m or N]")
    rows.append("              (pruning + rounding, derived, not sampled):")
    rows.append("  " + ", ".join(f"{j.name} {b:.3g}" for j, b in zip(form.joints, form.certified_error(real))))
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
    fields = {
        "file": filename or f"{name}.h", "title": "computed inverse dynamics", "robot": form.robot,
        "version": __version__,
        "about": "\n".join(f" * {row}".rstrip() for row in rows), "NAME": name.upper(), "name": name,
        "INTERP": "EXACT", "evaluation": evaluation, "dof": form.dof, "table_bytes": header_bytes(form, real),
        "real": real,
        "joint_names": ", ".join(_c_string(n) for n in form.joint_names),
        "lower": _list([j.lower for j in form.joints], real), "upper": _list([j.upper for j in form.joints], real),
        "periodic": _list([int(j.periodic) for j in form.joints]),
        "grid": cgen_compute.helpers(form, p, real) + cgen_compute.tables(form, p, name.upper(), real, literal),
        "constants": "", "table": "",
        "in_range": _in_range(form, p),
        "lookup": cgen_compute.body(form, p, real, literal, name.upper()), "products": "", "torques": "",
    }
    return render("header.h.in", **fields)


def _provenance_rows(t) -> list[str]:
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


def _about(t: Table, real: str, interp: str, table_bytes: int) -> str:
    rows = _provenance_rows(t)
    if getattr(t, "kind", "grid") == "plan":
        kinds = sorted({s for s in t.storage if s})
        rows.append(f"plan:         {t.terms} terms over {len(t.alpha)} basis products (exact trigonometric expansion")
        rows.append(f"              per coefficient, pruned to --max-error {t.tolerance_spec}); values rounded as "
                    f"{', '.join(kinds) or '-'}, written here as {real}")
    else:
        grid = " x ".join(f"{t.joints[a.joint].name}:{a.nodes}" for a in t.grid.axes) or "none"
        rows.append(f"grid:         {grid} = {t.grid.size} nodes")
    for d in t.dropped:
        rows.append(f"dropped:      {d.name}: {d.reason} (bound {np.max(d.bound):.3g})")
    c = t.counts
    rows.append(f"coefficients: {c['kept']} tabulated, {c['constant']} constant, {c['pruned']} pruned")
    certified = getattr(t, "certified", {}).get(interp)
    if getattr(t, "kind", "grid") == "plan":
        rows.append("error bound:  of the plan (pruning and the values' rounding), per joint [N·m or N]; no interpolation:")
    elif certified is not None:
        rows.append(f"error bound:  certified for {interp} interpolation over the ranges and state bounds, per joint")
        rows.append("              [N·m or N] (derived: interpolation, dropped joints, pruning, rounding):")
    else:
        rows.append("error bound:  reduction only, per joint [N·m or N]; interpolation adds to it (not bounded):")
    bound = (t.error_bound if certified is None else certified) + header_rounding(t, real, interp)
    rows.append("  " + ", ".join(f"{j.name} {b:.3g}" for j, b in zip(t.joints, bound)))
    rows.append(f"              (with this header's own rounding in {real} included)")
    rows.append(f"storage:      {table_bytes} bytes of {real} in this header (the HDF5 table may hold another type); "
                f"evaluation {interp}; libm calls: none")
    return "\n".join(f" * {row}".rstrip() for row in rows)


def _grid(t: Table, p: str, P: str, real: str, interp: str, kept: int) -> str:
    """The grid's axes and the helpers the chosen interpolation needs."""
    axes = t.grid.axes
    text = render(
        "grid.c.in", p=p, P=P, axes=len(axes), names=", ".join(t.joints[a.joint].name for a in axes),
        nodes=t.grid.size, coeffs=kept,
        axis_joint=_list([a.joint for a in axes]), axis_nodes=_list([a.nodes for a in axes]),
        axis_stride=_list(t.grid.strides.tolist()), axis_periodic=_list([int(a.periodic) for a in axes]),
        axis_lower=_list([a.lower for a in axes], real), axis_scale=_list([1.0 / a.step for a in axes], real),
    )
    helper = {"linear": "bracket.c.in", "cubic": "cubic.c.in"}.get(interp)
    return text + (render(helper, p=p) if helper else "")


def _constants(t: Table, p: str, real: str) -> str:
    idx = np.flatnonzero(t.status == CONSTANT)
    if not len(idx):
        return ""
    names = " ".join(t.coefficients.name(*t.ids[i]) for i in idx)
    values = _list([t.constant[i] for i in idx], real)
    return f"\n/* Coefficients that do not vary over the grid: {names} */\nstatic const {p}_real {p}_constants[{len(idx)}] = {{{values}}};\n"


def _table(t: Table, p: str, P: str, real: str, kept: int) -> str:
    kind, fmt, suffix = REALS[real]
    idx = np.flatnonzero(t.status == TABULATED)
    names = " ".join(t.coefficients.name(*t.ids[i]) for i in idx)
    rows = t.data.reshape(t.grid.size, kept).astype(kind)
    lines = []
    for row in rows:
        lines.append("    {" + ", ".join(_fast_literal(x, fmt, suffix) for x in row.tolist()) + "},")
    nodes = f"{P}_NODES" if t.grid.axes else "1"
    coeffs = f"{P}_COEFFS" if t.grid.axes else str(kept)
    return (
        f"\n/* The table, one row per grid node (C order, last axis fastest), all of a node's\n"
        f"   coefficients together: {names} */\n"
        f"static const {p}_real {p}_table[{nodes}][{coeffs}] = {{\n" + "\n".join(lines) + "\n};\n"
    )


def _fast_literal(value: float, fmt: str, suffix: str) -> str:
    text = format(value, fmt)
    if "." not in text and "e" not in text and "n" not in text:
        text += ".0"
    return text + suffix


def _in_range(t, p: str) -> str:
    """Body of in_range(): true where every bounded joint the form reads lies in its range."""
    kind = getattr(t, "kind", "grid")
    if kind == "plan":
        bounded = sorted({k for b in t.bases for k in b.joints if not t.joints[k].periodic})
    elif kind == "compute":
        held = {d.joint for d in t.dropped}
        bounded = [i for i, j in enumerate(t.joints) if not j.periodic and i not in held]
    else:
        bounded = [a.joint for a in t.grid.axes if not a.periodic]
    checks = [f"    if (!(q[{j}] >= {p}_lower[{j}] && q[{j}] <= {p}_upper[{j}])) return 0;" for j in bounded]
    body = checks or ["    (void)q;"]
    return "\n".join(body) + "\n    return 1;\n"


def _lookup(p: str, P: str, interp: str, kept: int, axes: int) -> str:
    """Body that points c at (nearest) or fills c with (linear, cubic) the coefficients at q."""
    head = "" if kept and axes else "    (void)q;\n"
    if not kept:
        return head
    if not axes:
        return head + f"    const {p}_real *const c = {p}_table[0];\n"
    if interp == "nearest":
        return head + render("lookup_nearest.c.in", p=p, P=P)
    corners = f"(1u << (2 * {P}_AXES))" if interp == "cubic" else f"(1u << {P}_AXES)"
    return (head + render(f"lookup_{interp}.c.in", p=p, P=P, corners=corners)
            + render("multiply_add.c.in", p=p, P=P, corners=corners))


def _terms(t: Table) -> list[list[tuple[str, str | None, str]]]:
    """Per torque row: (coefficient expression, multiplier or None, name) of each term."""
    rows: list[list[tuple[str, str | None, str]]] = [[] for _ in range(t.dof)]
    col = const = 0
    for pos, (kind, i, j, k) in enumerate(t.ids):
        status = t.status[pos]
        if status == TABULATED:
            source = f"c[{col}]"
            col += 1
        elif status == CONSTANT:
            source = f"@constants[{const}]"
            const += 1
        else:
            continue
        name = t.coefficients.name(kind, i, j, k)
        if kind == G:
            rows[i].append((source, None, name))
        elif kind == I:
            rows[i].append((source, f"qdd[{j}]", name))
            if i != j:
                rows[j].append((source, f"qdd[{i}]", name))
        else:
            rows[i].append((source, f"v{j}_{k}", name))
    return rows


def _products(t: Table, p: str) -> str:
    """Velocity products q̇_j q̇_k the torques use, computed once; (void) for unused inputs."""
    live = t.status != 2
    used = sorted({(j, k) for (kind, _, j, k), ok in zip(t.ids.tolist(), live) if kind == C and ok})
    lines = [f"    const {p}_real v{j}_{k} = qd[{j}] * qd[{k}];" for j, k in used]
    if not used:
        lines.append("    (void)qd;")
    if not np.any(live & (t.ids[:, 0] == I)):
        lines.append("    (void)qdd;")
    return "".join(line + "\n" for line in lines)


def _torques(t: Table, p: str) -> str:
    out = []
    for i, terms in enumerate(_terms(t)):
        if not terms:
            out.append(f"    tau[{i}] = 0;")
            continue
        parts = []
        for n, (source, mult, name) in enumerate(terms):
            source = source.replace("@", f"{p}_")
            expr = source if mult is None else f"{source} * {mult}"
            lead = f"    tau[{i}] = " if n == 0 else " " * (len(f"tau[{i}]") + 5) + "+ "
            parts.append(f"{lead}{expr}{';' if n == len(terms) - 1 else ''} /* {name} */")
        out.append("\n".join(parts))
    return "\n".join(out) + "\n"


def operation_count(t: Table, interp: str, real: str = "float") -> dict[str, int]:
    """Multiplications and additions per call of the emitted cstab_<name>_torque."""
    if getattr(t, "kind", "grid") == "compute":
        return cgen_compute.operation_count(t, real)
    rows = _terms(t)
    terms = sum(len(r) for r in rows)
    g_terms = sum(1 for r in rows for _, mult, _ in r if mult is None)
    rows_used = sum(1 for r in rows if r)
    products = _products(t, "x").count(" = qd[")
    mul = products + (terms - g_terms)
    add = terms - rows_used
    if getattr(t, "kind", "grid") == "plan":
        plan_ops = cgen_plan.operation_count(t, real)
        return {"multiplications": int(mul + plan_ops["multiplications"]),
                "additions": int(add + plan_ops["additions"])}
    r, kept = len(t.grid.axes), int((t.status == TABULATED).sum())
    if kept and r:
        mul += r  # node coordinate u = (q - lower) * scale, per axis
        add += r  # the subtraction q - lower
        if interp == "linear":
            add += r  # t = u - k
            corners = 2**r
            mul += corners * (r + kept)  # corner weight products, then w * row[k]
            add += corners * (r + kept)  # 1 - t (or index adds), then c[k] += ...
        elif interp == "cubic":
            mul += r * 10  # t^2, t^3 and four weights per axis
            add += r * 9
            corners = 4**r
            mul += corners * (r + kept)
            add += corners * (r + kept)
        else:
            add += r  # u + 0.5
    return {"multiplications": int(mul), "additions": int(add)}

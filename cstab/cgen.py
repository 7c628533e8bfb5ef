"""C99 single-header generator: generate(table) returns the header text (template in templates/)."""

from __future__ import annotations

import re
import string

import numpy as np

from . import __version__, cgen_plan
from .coefficients import C, G, I
from .errors import OptionError
from .grid import INTERPOLATIONS
from .reduce import CONSTANT, TABULATED
from .resources import data_dir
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
    is_plan = getattr(table, "kind", "grid") == "plan"
    kept = int((table.status == TABULATED).sum())
    axes = () if is_plan else table.grid.axes
    itemsize = np.dtype(REALS[real][0]).itemsize
    if is_plan:
        table_bytes = (table.terms + table.counts["constant"]) * itemsize
        interp = "exact"
    else:
        table_bytes = (table.grid.size * kept + table.counts["constant"]) * itemsize
    fields = {
        "file": filename or f"{name}.h",
        "robot": table.robot,
        "version": __version__,
        "about": _about(table, real, interp, table_bytes),
        "NAME": name.upper(),
        "name": name,
        "INTERP": interp.upper(),
        "interp_doc": {"linear": "multilinear interpolation between grid nodes",
                       "cubic": "tensor-product Catmull-Rom (cubic) interpolation over 4 nodes per axis",
                       "nearest": "nearest grid node, the memo's quantized look-up",
                       "exact": "no table: exact sums of basis products, a plan compiled by --max-error"}[interp],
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
    template = string.Template((data_dir("templates") / "header.h.in").read_text())
    return template.substitute(fields)


def _about(t: Table, real: str, interp: str, table_bytes: int) -> str:
    rows = [
        f"robot:        {t.robot} ({t.source})",
        f"sha256:       {t.sha256}",
    ]
    if t.parameters:
        rows.append("parameters:   " + ", ".join(f"{k}={v:g}" for k, v in t.parameters.items()))
    if t.locked:
        rows.append("locked:       " + ", ".join(f"{k}={v:g}" for k, v in t.locked.items()))
    rows.append(f"joints:       {t.dof}")
    for i, j in enumerate(t.joints):
        rows.append(f"  [{i}] {j.name} ({j.type}) [{j.lower:.6g}, {j.upper:.6g}]" + (" periodic" if j.periodic else ""))
    if getattr(t, "kind", "grid") == "plan":
        kinds = sorted({s for s in t.storage if s})
        rows.append(f"plan:         {t.terms} terms over {len(t.alpha)} basis products, values as {', '.join(kinds) or '-'}")
        rows.append("              (exact trigonometric expansion per coefficient, pruned to --max-error "
                    f"{t.tolerance_spec})")
    else:
        grid = " x ".join(f"{t.joints[a.joint].name}:{a.nodes}" for a in t.grid.axes) or "none"
        rows.append(f"grid:         {grid} = {t.grid.size} nodes")
    for d in t.dropped:
        rows.append(f"dropped:      {d.name}: {d.reason} (bound {np.max(d.bound):.3g})")
    c = t.counts
    rows.append(f"coefficients: {c['kept']} tabulated, {c['constant']} constant, {c['pruned']} pruned")
    rows.append("error bound:  reduction only, per joint [N·m or N], interpolation adds to it:")
    rows.append("  " + ", ".join(f"{j.name} {b:.3g}" for j, b in zip(t.joints, t.error_bound)))
    rows.append(f"storage:      {table_bytes} bytes of {real}; interpolation {interp}; libm calls: none")
    return "\n".join(f" * {row}".rstrip() for row in rows)


def _grid(t: Table, p: str, P: str, real: str, interp: str, kept: int) -> str:
    axes = t.grid.axes
    names = ", ".join(t.joints[a.joint].name for a in axes)
    out = [
        "",
        f"#define {P}_AXES {len(axes)} /* tabulated joints: {names} */",
        f"#define {P}_NODES {t.grid.size}",
        f"#define {P}_COEFFS {kept} /* tabulated coefficients per node */",
        "",
        f"static const int32_t {p}_axis_joint[{P}_AXES] = {{{_list([a.joint for a in axes])}}};",
        f"static const int32_t {p}_axis_nodes[{P}_AXES] = {{{_list([a.nodes for a in axes])}}};",
        f"static const int32_t {p}_axis_stride[{P}_AXES] = {{{_list(t.grid.strides.tolist())}}};",
        f"static const uint8_t {p}_axis_periodic[{P}_AXES] = {{{_list([int(a.periodic) for a in axes])}}};",
        f"static const {p}_real {p}_axis_lower[{P}_AXES] = {{{_list([a.lower for a in axes], real)}}};",
        f"/* nodes per unit of q: 1 / step [1/rad or 1/m] */",
        f"static const {p}_real {p}_axis_scale[{P}_AXES] = {{{_list([1.0 / a.step for a in axes], real)}}};",
        "",
        f"/* Node coordinate of x on axis a: clamped to [0, nodes - 1], or wrapped to [0, nodes). */",
        f"static {p}_real {p}_position(int a, {p}_real x)",
        "{",
        f"    const {p}_real n = ({p}_real){p}_axis_nodes[a];",
        f"    {p}_real u = (x - {p}_axis_lower[a]) * {p}_axis_scale[a];",
        f"    if ({p}_axis_periodic[a]) {{",
        f"        if (!(u > ({p}_real)-1e7 && u < ({p}_real)1e7)) u = 0; /* NaN or absurd q */",
        f"        u -= ({p}_real)(int32_t)(u / n) * n;",
        "        if (u < 0) u += n;",
        "        if (u >= n) u -= n;",
        "    } else {",
        "        if (!(u >= 0)) u = 0; /* below the range, or NaN */",
        "        if (u > n - 1) u = n - 1;",
        "    }",
        "    return u;",
        "}",
    ]
    if interp == "cubic":
        out += [
            "",
            f"/* Catmull-Rom nodes k[4] and weights w[4] around x on axis a; a bounded axis continues",
            f"   past its ends with quadratic ghost nodes (f[-1] = 3 f[0] - 3 f[1] + f[2]), folded in. */",
            f"static void {p}_cubic(int a, {p}_real x, int32_t k[4], {p}_real w[4])",
            "{",
            f"    const int32_t n = {p}_axis_nodes[a];",
            f"    const {p}_real u = {p}_position(a, x);",
            f"    const int periodic = {p}_axis_periodic[a];",
            "    int32_t k0 = (int32_t)u, i;",
            f"    {p}_real t, t2, t3;",
            "    if (n < (periodic ? 3 : 4)) { /* too few nodes for a cubic: linear */",
            "        int32_t k1 = 0;",
            "        t = 0;",
            "        if (n == 1) {",
            "            k0 = 0;",
            "        } else if (periodic) {",
            "            if (k0 > n - 1) k0 = n - 1;",
            "            k1 = k0 + 1 == n ? 0 : k0 + 1;",
            f"            t = u - ({p}_real)k0;",
            "        } else {",
            "            if (k0 > n - 2) k0 = n - 2;",
            "            k1 = k0 + 1;",
            f"            t = u - ({p}_real)k0;",
            "        }",
            "        k[0] = k[1] = k0;",
            "        k[2] = k[3] = k1;",
            "        w[0] = w[3] = 0;",
            "        w[1] = 1 - t;",
            "        w[2] = t;",
            "        return;",
            "    }",
            "    if (k0 > (periodic ? n - 1 : n - 2)) k0 = periodic ? n - 1 : n - 2;",
            f"    t = u - ({p}_real)k0;",
            "    t2 = t * t;",
            "    t3 = t2 * t;",
            "    w[0] = (-t3 + 2 * t2 - t) / 2;",
            "    w[1] = (3 * t3 - 5 * t2 + 2) / 2;",
            "    w[2] = (-3 * t3 + 4 * t2 + t) / 2;",
            "    w[3] = (t3 - t2) / 2;",
            "    for (i = 0; i < 4; ++i)",
            "        k[i] = k0 - 1 + i;",
            "    if (periodic) {",
            "        for (i = 0; i < 4; ++i) {",
            "            if (k[i] < 0) k[i] += n;",
            "            if (k[i] >= n) k[i] -= n;",
            "        }",
            "        return;",
            "    }",
            "    if (k[0] < 0) {",
            "        w[1] += 3 * w[0];",
            "        w[2] -= 3 * w[0];",
            "        w[3] += w[0];",
            "        w[0] = 0;",
            "        k[0] = 0;",
            "    }",
            "    if (k[3] > n - 1) {",
            "        w[2] += 3 * w[3];",
            "        w[1] -= 3 * w[3];",
            "        w[0] += w[3];",
            "        w[3] = 0;",
            "        k[3] = n - 1;",
            "    }",
            "}",
        ]
    if interp == "linear":
        out += [
            "",
            f"/* Nodes k0, k1 on either side of x on axis a, and the fraction t of the way from k0. */",
            f"static void {p}_bracket(int a, {p}_real x, int32_t *k0, int32_t *k1, {p}_real *t)",
            "{",
            f"    const int32_t n = {p}_axis_nodes[a];",
            f"    const {p}_real u = {p}_position(a, x);",
            "    int32_t k = (int32_t)u;",
            "    if (n == 1) {",
            "        *k0 = *k1 = 0;",
            "        *t = 0;",
            "        return;",
            "    }",
            f"    if ({p}_axis_periodic[a]) {{",
            "        if (k > n - 1) k = n - 1;",
            "        *k1 = k + 1 == n ? 0 : k + 1;",
            "    } else {",
            "        if (k > n - 2) k = n - 2;",
            "        *k1 = k + 1;",
            "    }",
            "    *k0 = k;",
            f"    *t = u - ({p}_real)k;",
            "}",
        ]
    return "\n".join(out) + "\n"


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
    if getattr(t, "kind", "grid") == "plan":
        bounded = [b.joint for b in t.bases if not t.joints[b.joint].periodic]
    else:
        bounded = [a.joint for a in t.grid.axes if not a.periodic]
    checks = [f"    if (!(q[{j}] >= {p}_lower[{j}] && q[{j}] <= {p}_upper[{j}])) return 0;" for j in bounded]
    body = checks or ["    (void)q;"]
    return "\n".join(body) + "\n    return 1;\n"


def _lookup(p: str, P: str, interp: str, kept: int, axes: int) -> str:
    head = "" if kept and axes else "    (void)q;\n"
    if not kept:
        return head
    if not axes:
        return head + f"    const {p}_real *const c = {p}_table[0];\n"
    if interp == "nearest":
        return head + "\n".join([
            f"    const {p}_real *c;",
            "    int32_t node = 0;",
            "    int a;",
            f"    for (a = 0; a < {P}_AXES; ++a) {{",
            f"        int32_t k = (int32_t)({p}_position(a, q[{p}_axis_joint[a]]) + ({p}_real)0.5);",
            f"        if (k >= {p}_axis_nodes[a]) k = {p}_axis_periodic[a] ? 0 : {p}_axis_nodes[a] - 1;",
            f"        node += k * {p}_axis_stride[a];",
            "    }",
            f"    c = {p}_table[node];",
        ]) + "\n"
    if interp == "cubic":
        corners = f"(1u << (2 * {P}_AXES))"
        setup = [
            f"    {p}_real c[{P}_COEFFS];",
            f"    int32_t k[{P}_AXES][4], node[{corners}];",
            f"    {p}_real w[{P}_AXES][4], weight[{corners}];",
            "    uint32_t corner;",
            "    int a, j;",
            f"    for (a = 0; a < {P}_AXES; ++a)",
            f"        {p}_cubic(a, q[{p}_axis_joint[a]], k[a], w[a]);",
            "    /* the 4^AXES nodes around q: index and tensor-product Catmull-Rom weight */",
            f"    for (corner = 0; corner < {corners}; ++corner) {{",
            "        uint32_t rest = corner;",
            "        int32_t n = 0;",
            f"        {p}_real ww = 1;",
            f"        for (a = {P}_AXES - 1; a >= 0; --a) {{",
            "            const uint32_t d = rest & 3u;",
            "            rest >>= 2;",
            f"            n += k[a][d] * {p}_axis_stride[a];",
            "            ww *= w[a][d];",
            "        }",
            "        node[corner] = n;",
            "        weight[corner] = ww;",
            "    }",
        ]
    else:
        corners = f"(1u << {P}_AXES)"
        setup = [
            f"    {p}_real c[{P}_COEFFS];",
            f"    int32_t k0[{P}_AXES], k1[{P}_AXES], node[{corners}];",
            f"    {p}_real t[{P}_AXES], weight[{corners}];",
            "    uint32_t corner;",
            "    int a, j;",
            f"    for (a = 0; a < {P}_AXES; ++a)",
            f"        {p}_bracket(a, q[{p}_axis_joint[a]], &k0[a], &k1[a], &t[a]);",
            "    /* the 2^AXES corners of the cell around q: node index and multilinear weight */",
            f"    for (corner = 0; corner < {corners}; ++corner) {{",
            "        int32_t n = 0;",
            f"        {p}_real w = 1;",
            f"        for (a = 0; a < {P}_AXES; ++a) {{",
            f"            const int high = (int)((corner >> ({P}_AXES - 1 - a)) & 1u);",
            f"            n += (high ? k1[a] : k0[a]) * {p}_axis_stride[a];",
            "            w *= high ? t[a] : 1 - t[a];",
            "        }",
            "        node[corner] = n;",
            "        weight[corner] = w;",
            "    }",
        ]
    kernel = [
        "    /* multiply-adds over each node's row: a plain loop that compilers vectorize",
        "       (the skip of zero weights also keeps GCC -O3 from unroll-and-jamming it) */",
        f"    for (j = 0; j < {P}_COEFFS; ++j)",
        "        c[j] = 0;",
        f"    for (corner = 0; corner < {corners}; ++corner) {{",
        f"        const {p}_real *const row = {p}_table[node[corner]];",
        f"        const {p}_real wc = weight[corner];",
        "        if (wc == 0)",
        "            continue; /* q lies on a face of the cell: this node does not count */",
        f"        for (j = 0; j < {P}_COEFFS; ++j)",
        "            c[j] += wc * row[j];",
        "    }",
    ]
    return head + "\n".join(setup + kernel) + "\n"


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


def operation_count(t: Table, interp: str) -> dict[str, int]:
    """Multiplications and additions per call of the emitted cstab_<name>_torque."""
    terms = sum(len(r) for r in _terms(t))
    g_terms = sum(1 for r in _terms(t) for _, mult, _ in r if mult is None)
    rows_used = sum(1 for r in _terms(t) if r)
    products = _products(t, "x").count(" = qd[")
    mul = products + (terms - g_terms)
    add = terms - rows_used
    if getattr(t, "kind", "grid") == "plan":
        plan_ops = cgen_plan.operation_count(t)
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

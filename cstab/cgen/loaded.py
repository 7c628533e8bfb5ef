"""The loaded functions of a grid's or plan's header: the payload as ten point-mass forms.

A grid or plan built with --payload (forms/payload.py) holds a form per basis point. Its header
is the form's own header, preceded by a header for each point form (prefix cstab_<name>_p<j>,
compiled wherever CSTAB_<NAME>_IMPLEMENTATION is) and followed by a section with the load's
struct, cstab_<name>_payload_in_range() and, for each part, cstab_<name>_<part>_loaded():
the part plus the points' parts weighted by w = Phi^-1 pi(load). A computed form's loaded
functions are its own programs instead (forms/computed/c.py).
"""

from __future__ import annotations

import numpy as np

from ..forms import parts as registry
from ..forms.reals import REALS as REAL_TYPES
from ..units import per_joint
from .header import literal, loaded_bound_text, payload_struct, signature

WEIGHTS_OPERATIONS = {"multiplications": 3 + 3 + 9 + 6 + 100, "additions": 2 + 6 + 3 + 100}  # pi(load), then Phi^-1 pi


def point_name(name: str, j: int) -> str:
    return f"{name}_p{j}"


def sections(form, name: str, real: str, parts, generate, bounds: dict[str, np.ndarray] | None,
             derived=()) -> tuple[str, str]:
    """(the text before the form's own header: its point forms' headers; the text after it: the
    loaded functions), for `parts` (the torque and the others the header holds) and the `derived`
    parts' loaded functions (forms/parts.py derived_loaded), calling those."""
    P = name.upper()
    basis = form.payload_basis
    before = [f"/* cstab_{name}'s payload: ten 1 kg point masses on {basis.spec.frame}, each a {form.kind} of its own "
              f"(cstab_{name}_p0 ... _p9),\n   compiled with cstab_{name}'s implementation. */\n"]
    for j in range(len(basis.forms)):
        macro = f"CSTAB_{point_name(name, j).upper()}_IMPLEMENTATION"
        before.append(f"#if defined(CSTAB_{P}_IMPLEMENTATION) && !defined({macro})\n#define {macro}\n#endif\n")
    for j, point in enumerate(basis.forms):
        before.append(generate(point, point_name(name, j), parts))
    kept = [p for p in registry.loadable() if p in parts]
    derived = [d for d in derived if all(x in kept for x in registry.part(d).depends)]
    return "".join(before), loaded_section(form, name, real, kept, bounds, derived)


def loaded_section(form, name: str, real: str, parts: list[str], bounds, derived=()) -> str:
    p, P = f"cstab_{name}", name.upper()
    basis = form.payload_basis
    n = form.dof
    typedef, in_range, check = payload_struct(p, name, real, basis.spec)
    rows = [f" * Loaded functions of cstab_{name} (cstab build --payload {basis.spec.frame} --payload-mass "
            f"{basis.spec.max_mass:g} --payload-offset {basis.spec.radius:g}):",
            " * each part plus ten point-mass parts weighted by the load (forms/payload.py). Certified over the",
            " * box, this header's rounding included, per row [the part's measure]:"]
    for part in parts:
        text = "not bounded" if bounds is None else per_joint(form.joints, bounds[part])
        rows.append(f" *   {part}_loaded: {text}")
    for part in derived:  # for a physical load (its inertia positive semi-definite): forms/inverse.py
        rows.append(f" *   {part}_loaded: {loaded_bound_text(form, part, None if bounds is None else bounds.get(part))}")
    inverse = basis.inverse
    matrix = ",\n".join("        {" + ", ".join(literal(v, real) for v in row) + "}" for row in inverse)
    declarations, definitions = [], []
    for part in parts:
        loaded = registry.loaded_name(part)
        about = registry.part(part).arguments()
        args = [a.split()[-1].rstrip("[]") for a in about[:-1]]
        out = about[-1].split()[-1].rstrip("[]")
        size = registry.part(part).size(n)
        body = [f"    {p}_real w[10], x[{size}];", "    int i;", f"    {p}_payload_weights(load, w);",
                f"    {p}_{part}({', '.join(args + [out])});"]
        for j in range(len(basis.forms)):
            body += [f"    {p}_p{j}_{part}({', '.join(args + ['x'])});",
                     f"    for (i = 0; i < {size}; ++i)", f"        {out}[i] += w[{j}] * x[i];"]
        declarations.append(f"/* As cstab_{name}_{part}, carrying the load *load on {basis.spec.frame}. */\n"
                            f"{signature(p, loaded, ';')}\n")
        definitions.append(f"{signature(p, loaded, '')}\n{{\n" + "\n".join(body) + "\n}\n")
    for part in derived:  # from the loaded parts above (forms/inverse.py)
        loaded = registry.loaded_name(part)
        declarations.append(f"/* As cstab_{name}_{part}, from the loaded parts: carrying the load *load. */\n"
                            f"{signature(p, loaded, ';')}\n")
        definitions.append(f"{signature(p, loaded, '')}\n{{\n"
                           + registry.part(part).c_body(p, n, REAL_TYPES[real], loaded=True) + "}\n")
    has = "".join(f"#define CSTAB_{P}_HAS_{part.upper()}_LOADED 1\n" for part in (*parts, *derived))
    weights = (
        f"/* w with sum_j w_j (point j's parameters) = the load's: pi = (m, m c, I_c + m (|c|² 1 - c c^T)), w = Phi^-1 pi. */\n"
        f"static void {p}_payload_weights(const {p}_payload *load, {p}_real w[10])\n{{\n"
        f"    static const {p}_real inverse[10][10] = {{\n{matrix}}};\n"
        f"    const {p}_real m = load->mass, cx = load->com[0], cy = load->com[1], cz = load->com[2];\n"
        f"    const {p}_real *i = load->inertia, cc = cx * cx + cy * cy + cz * cz;\n"
        f"    {p}_real pi[10];\n    int r, k;\n"
        "    pi[0] = m;\n    pi[1] = m * cx;\n    pi[2] = m * cy;\n    pi[3] = m * cz;\n"
        "    pi[4] = i[0] + m * (cc - cx * cx);\n    pi[5] = i[1] - m * cx * cy;\n    pi[6] = i[2] + m * (cc - cy * cy);\n"
        "    pi[7] = i[3] - m * cx * cz;\n    pi[8] = i[4] - m * cy * cz;\n    pi[9] = i[5] + m * (cc - cz * cz);\n"
        f"    for (r = 0; r < 10; ++r) {{\n        w[r] = {literal(0.0, real)};\n"
        "        for (k = 0; k < 10; ++k)\n            w[r] += inverse[r][k] * pi[k];\n    }\n}\n"
    )
    return ("\n/*\n" + "\n".join(rows) + "\n */\n"
            f"#ifndef CSTAB_{P}_LOADED_H\n#define CSTAB_{P}_LOADED_H\n#ifdef __cplusplus\nextern \"C\" {{\n#endif\n"
            f"{has}{typedef}\n" + "\n".join(declarations) + in_range
            + f"#ifdef __cplusplus\n}}\n#endif\n#endif /* CSTAB_{P}_LOADED_H */\n\n"
            f"#if defined(CSTAB_{P}_IMPLEMENTATION) && !defined(CSTAB_{P}_LOADED_IMPLEMENTED)\n"
            f"#define CSTAB_{P}_LOADED_IMPLEMENTED\n{weights}\n{check}\n" + "\n".join(definitions)
            + f"#endif /* CSTAB_{P}_IMPLEMENTATION */\n")


def operation_count(form, point_counts: list[dict[str, int]], own: dict[str, int], part: str) -> dict[str, int]:
    """Operations of <part>_loaded: the part, each point's part, the weights, and the weighted sums."""
    size = registry.part(part).size(form.dof)
    points = len(point_counts)
    return {"multiplications": own["multiplications"] + sum(c["multiplications"] for c in point_counts)
            + WEIGHTS_OPERATIONS["multiplications"] + points * size,
            "additions": own["additions"] + sum(c["additions"] for c in point_counts)
            + WEIGHTS_OPERATIONS["additions"] + points * size}

"""Render a report (see measure.py) as an aligned text table like figure 7, markdown, CSV or a plot."""

from __future__ import annotations

import csv
import io
import textwrap

from ...errors import MissingDependency
from ...units import upward
from ..firmware import flash_parts
from .measure import COMPUTED, METHODS, OPTIMIZED, TITLES, title

COLUMNS = (*METHODS, OPTIMIZED, COMPUTED)
PER_M = COLUMNS[:3]  # the tables, one block per resolution
SHARED = COLUMNS[3:]  # the computed forms and the plan: the same at every M, printed once
WIDTH = 100

EQUATIONS = {
    "full_lookup": "F_i(q, qd, qdd)",
    "state_space": "K_i(q,qd) + I_ij(q,qd) qdd_j",
    "configuration_space": "G + I qdd + C qd qd",
    "full_calculation": "RNEA(q, qd, qdd)",
    OPTIMIZED: "sum_t v_t prod phi(q_j)",
    COMPUTED: "RNEA, pruned",
}


def _unit(report: dict) -> str:
    """N·m, or N·m or N where the robot has prismatic joints."""
    return "N·m or N" if any(t == "prismatic" for t in report.get("joint_types", [])) else "N·m"


def _num(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.3g}"
    return f"{x:,}" if abs(x) < 10**12 else f"{x:.3e}"


def rows(result: dict, report: dict) -> list[tuple[str, list[str]]]:
    """(label, one cell per method) rows of one resolution's table."""
    methods = [result["methods"][m] for m in COLUMNS]
    memo = [m["memo"] for m in methods]
    memo[COLUMNS.index(OPTIMIZED)] = {}  # the memo's table for the plan depends on M: its own row says which m
    effort = any(e is not None for e in report["effort_limits"])

    def ops(m, key):
        value = m["operations_per_cycle"]
        return _num(value[key]) if value else "-"

    def rel(m):
        values = [v for v in m["error"]["per_joint_max_relative"] if v is not None]
        return f"{100 * max(values):.3g}%" if values else "-"

    out = [
        ("equation T_i =", [EQUATIONS[m] for m in COLUMNS]),
        ("table dimensions (memo)", [_num(x["table_dimensions"]) if x else "" for x in memo]),
        ("table dimensions (cstab)", [_num(m["table_dimensions"]) for m in methods]),
        ("coefficients per entry (memo)", [_num(x["coefficients_per_entry"]) if x else "" for x in memo]),
        ("coefficients per node (cstab)", ["1 per joint", f"{report['dof'] + 1} per joint",
                                           _num(methods[2]["coefficients_per_entry"]), "-",
                                           f"{methods[4]['terms']:,} terms", "-"]),
        ("entries (memo)", [_num(x["entries"]) if x else "" for x in memo]),
        ("entries (cstab)", [_num(m["entries"]) for m in methods]),
        (f"bytes ({report['real']}, cstab)", [_num(m["bytes"]) for m in methods]),
        ("multiplications/cycle (memo)", [ops(x, "multiplications") if x.get("operations_per_cycle") else "order n^3" for x in memo[:4]] + ["", ""]),
        ("additions/cycle (memo)", [ops(x, "additions") if x.get("operations_per_cycle") else "order n^3" for x in memo[:4]] + ["", ""]),
        ("multiplications/cycle (cstab)", [ops(m, "multiplications") for m in methods]),
        ("additions/cycle (cstab)", [ops(m, "additions") for m in methods]),
        ("interpolation", [m["error"]["interp"] or "exact" for m in methods]),
        (f"certified max error [{_unit(report)}]", [_num(max(m["certified_error"])) if m.get("certified_error") else "-"
                                       for m in methods]),
        (f"RMS torque error [{_unit(report)}]", [_num(m["error"]["rms"]) for m in methods]),
        (f"max torque error [{_unit(report)}]", [_num(m["error"]["max"]) for m in methods]),
    ]
    if effort:
        out.append(("max error / effort limit", [rel(m) for m in methods]))
    cs = methods[2]
    near = cs["error_by_interp"]["nearest"]
    opt = methods[4]
    out.append(("config. space, nearest: max", ["", "", _num(near["max"]), "", "", ""]))
    cubic = cs["error_by_interp"].get("cubic")
    out.append(("config. space, cubic: max", ["", "", _num(cubic["max"]) if cubic else "-", "", "", ""]))
    built = (f"{_seconds(cs['build_seconds'])}, {cs['file_bytes']:,} B" if cs["built"]
             else "lazy, unpruned")
    out.append(("build time, file", ["", "", built, "", _seconds(opt["build_seconds"]),
                                     _seconds(methods[5]["build_seconds"])]))
    out.append(("memo grid for the same error", ["", "", "", "",
                                                 f"m={opt['uniform_equivalent']['sections']}: "
                                                 f"{opt['uniform_equivalent']['ratio_to_plan']:.3g}x", ""]))
    return out


def _seconds(seconds: float) -> str:
    """A measured time [s] in at most 4 characters below 1,000 s (2 decimals, then 1, then none), so
    that a column keeps its width however long or short a build took."""
    decimals = 2 if seconds < 9.995 else 1 if seconds < 99.95 else 0
    return f"{seconds:.{decimals}f} s"


def text(report: dict, markdown: bool = False) -> str:
    """Aligned terminal table (methods as columns, as in figure 7), or GitHub markdown."""
    blocks = [textwrap.fill(f"{report['robot']}: {report['dof']} joints, {report['samples']} seeded random states "
                            f"(seed {report['seed']}) in the joint ranges, velocity limits and acceleration bounds; "
                            f"errors against Pinocchio's rnea", WIDTH)]
    blocks += [_block(report["results"][0], report, SHARED, "any M", markdown)]
    blocks += [_block(result, report, PER_M, f"M = {result['resolution']}", markdown) for result in report["results"]]
    rec = report["recommendation"]
    blocks.append("full look-up and state space are evaluated lazily (only the entries the samples touch),\n"
                  "nearest node; full calculation: operations counted from the emitted C; the published RNEA\n"
                  "count is " + _ops_text(report["results"][0]["methods"]["full_calculation"]["operations_formula"])
                  + " (Luh, Walker & Paul 1980)")
    if "parts" in report:
        blocks.append(parts_text(report))
    m4f = report["cortex_m4f"]
    if not m4f["measured"]:
        blocks.append(textwrap.fill(f"Cortex-M4F: {m4f['reason']}", WIDTH, subsequent_indent="  "))
    else:
        lines = [f"Cortex-M4F (QEMU mps2-an386, arm-none-eabi-gcc -O2, {report['real']}; instructions counted",
                 "under -icount, flash = the header's symbols in the linked image):"]
        for name, m in m4f["forms"].items():
            lines.append(f"  {TITLES[name]}: {m['instructions']:,.0f} instructions per call, {m['flash']:,} B flash "
                         f"({flash_parts(m)}), "
                         f"max |target - host| {m['max_difference']:.3g}")
        blocks.append("\n".join(lines))
    if rec["method"] is None:
        blocks.append(f"recommendation: none ({rec['reason']})")
    else:
        blocks.append(textwrap.fill(
            f"recommendation: {title(rec['method'])}: {_ops_text(rec['operations_per_cycle'])} per call, "
            f"{rec['bytes']:,} bytes of constants, certified max error {upward(max(rec['certified_error']))}, "
            f"measured {rec['max_error_measured']:.3g} [N·m or N]; {rec['reason']}", WIDTH, subsequent_indent="  "))
    return "\n\n".join(blocks)


def _block(result: dict, report: dict, columns: tuple[str, ...], label: str, markdown: bool) -> str:
    """One table: the rows (labels) of `columns`, as aligned text (under 100 columns) or markdown."""
    index = [COLUMNS.index(c) for c in columns]
    part = [(name, [cells[i] for i in index]) for name, cells in rows(result, report) if any(cells[i] for i in index)]
    header = [label] + [TITLES[c] for c in columns]
    if markdown:
        lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        return "\n".join(lines + ["| " + " | ".join([name, *cells]) + " |" for name, cells in part])
    widths = [max(len(r[0]) for r in part + [(header[0], [])])]
    widths += [max(len(header[k + 1]), *(len(r[1][k]) for r in part)) for k in range(len(columns))]

    def line(cells):
        return "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths)))

    return "\n".join([line(header), "  ".join("-" * w for w in widths), *(line([n, *c]) for n, c in part)])


def parts_text(report: dict) -> str:
    """The parts x forms table: operations per call | the largest certified bound per row (x: over
    the part's target), and the form to use per part where it is not the torque's."""
    parts = report["parts"]
    names = list(parts["forms"])
    header = ["part"] + [title(n) for n in names]
    table = []
    for part in parts["targets"]:
        cells = []
        for name in names:
            row = parts["forms"][name][part]
            ops = sum(row["operations"].values())
            bound = row["certified_error"]
            over = bound is not None and any(b > t * (1 + 1e-12) for b, t in zip(bound, parts["targets"][part]))
            cells.append(f"{ops:,} | " + ("-" if bound is None else upward(max(bound), 2) + (" x" if over else "")))
        table.append([part, *cells])
    widths = [max(len(r[k]) for r in [header, *table]) for k in range(len(header))]
    lines = ["parts of the dynamics: operations per call of each C function | largest certified bound per row",
             "(x: over the part's target; mass matrix: sum_j |dM_ij|, Coriolis matrix: sum_j |dC_ij|):",
             "  ".join(h.ljust(w) if k == 0 else h.rjust(w) for k, (h, w) in enumerate(zip(header, widths))),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.ljust(w) if k == 0 else c.rjust(w) for k, (c, w) in enumerate(zip(row, widths))) for row in table]
    best = parts["recommendation"]
    differ = [f"{part}: {title(best[part]) if best[part] else 'none within its target'}"
              for part in best if part != "torque" and best[part] != best["torque"]]
    if differ:
        lines.append(textwrap.fill("per part, where the winner differs from the torque's: " + "; ".join(differ), WIDTH))
    return "\n".join(lines)


def _ops_text(ops: dict) -> str:
    return f"{ops['multiplications']:,} multiplications + {ops['additions']:,} additions"


def csv_text(report: dict) -> str:
    """Long format: resolution, method, quantity, value."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["resolution", "method", "quantity", "value"])
    for result in report["results"]:
        for method in COLUMNS:
            m = result["methods"][method]
            for key in ("table_dimensions", "coefficients_per_entry", "entries", "bytes"):
                w.writerow([result["resolution"], method, key, m[key]])
            for key, value in (m["operations_per_cycle"] or {}).items():
                w.writerow([result["resolution"], method, key, value])
            for key in ("rms", "max"):
                w.writerow([result["resolution"], method, f"error_{key}", m["error"][key]])
            for key, value in m["memo"].items():
                if isinstance(value, (int, float)) or value is None:
                    w.writerow([result["resolution"], method, f"memo_{key}", value])
    return out.getvalue()


def plot(report: dict, path: str) -> None:
    """Storage against max measured error, log axes: one curve per table method over the swept
    resolutions, and one point each for the plan, the full calculation and the recommended
    computed form (the same at every M), each labelled with its operations per call."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise MissingDependency(" needs matplotlib: pip install 'cstab[plot]' (or pip install matplotlib)",
                                "plot") from None
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for method in METHODS[:3]:
        points = [(r["methods"][method]["bytes"], r["methods"][method]["error"]["max"], r["resolution"])
                  for r in report["results"]]
        points = [p for p in points if p[0] > 0 and p[1] > 0]
        if points:
            ax.plot([p[0] for p in points], [p[1] for p in points], "o-", label=TITLES[method])
            for b, e, m in points:
                ax.annotate(f"M={m}", (b, e), textcoords="offset points", xytext=(4, 4), fontsize=8)
    shared = report["results"][0]["methods"]
    floor = []  # forms whose measured error is 0: drawn at the axis' floor, said in the legend
    for method, marker in ((OPTIMIZED, "s"), ("full_calculation", "D"), (COMPUTED, "*")):
        m = shared[method]
        ops = sum((m["operations_per_cycle"] or {}).values())
        x, y = max(m["bytes"], 1), m["error"]["max"]
        label = f"{TITLES[method]} ({ops:,} operations, {m['bytes']:,} B)"
        if y <= 0:
            floor.append((x, label, marker))
            continue
        ax.plot([x], [y], marker, markersize=9, label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    low = ax.get_ylim()[0]
    for x, label, marker in floor:
        ax.plot([x], [low], marker, markersize=9, label=f"{label}: error 0 measured")
    ax.set_xlabel(f"storage [bytes, {report['real']}]")
    ax.set_ylabel(f"max torque error measured [{_unit(report)}]")
    ax.set_title(f"{report['robot']}: storage against error, {report['samples']} seeded states")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)

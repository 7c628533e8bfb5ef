"""`cstab report --error-sweep`: what each error target buys, per form: operations, certified and measured error.

For every target E of the sweep, the computed form and the plan that `build --max-error E
--method compute|plan` would emit are compiled, their operations per call counted from the C
they emit (in --real), their certified bound taken as the header's (header_bound: derived, the
header's rounding included) and their error measured against Pinocchio's rnea at seeded states
of the state box. Layout: schemas/error-sweep.schema.json.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np

from ...cgen import header_bound, operation_count
from ...errors import CstabError, InputError, MissingDependency
from ...model.dynamics import Dynamics
from ...model.sampling import sample_states
from ...reduce.target import Target

FORMS = ("compute", "plan")


def sweep(robot, targets: Sequence[Target], samples: int = 1000, seed: int = 0, real: str = "float",
          progress: Callable[[str], None] | None = None) -> dict:
    """Per target (reduce/target.py) and form: operations per call, certified and measured max error per
    joint. A target of 0 is exact up to `real`'s rounding: its certified error is that rounding."""
    from ...forms.computed.compile import compile_computation
    from ...forms.plan.compile import compile_plan

    q, qd, qdd = sample_states(robot, samples, seed)
    exact = Dynamics(robot).torque(q, qd, qdd)
    rows = []
    for target in targets:
        row = {"target": str(target), "forms": {}}
        for kind in FORMS:
            if progress:
                progress(f"--max-error {target}: {kind}")
            start = time.perf_counter()
            try:
                form = compile_computation(robot, target) if kind == "compute" else compile_plan(robot, target)
            except InputError:  # bad input: not a row of the sweep
                raise
            except CstabError as exc:
                row["forms"][kind] = {"compiled": False, "reason": str(exc)}
                continue
            seconds = time.perf_counter() - start
            mode = real if kind == "compute" else None
            ops = operation_count(form, interp="exact", real=real)
            bound = header_bound(form, interp="exact", real=real)
            measured = np.abs(form.torque(q, qd, qdd, mode, native=False) - exact).max(axis=0)
            row["forms"][kind] = {
                "compiled": True,
                "operations": ops,
                "total_operations": int(sum(ops.values())),
                "certified_error": None if bound is None else [float(b) for b in bound],
                "measured_error": [float(x) for x in measured],
                "target_error": [float(t) for t in form.tolerance],
                "bytes": int(form.bytes),
                "build_seconds": seconds,
            }
        rows.append(row)
    exact_ops = next((r["forms"]["compute"]["total_operations"] for r, t in zip(rows, targets)
                      if r["forms"].get("compute", {}).get("compiled") and t.is_zero), None)
    return {"robot": robot.name, "dof": robot.dof, "real": real, "samples": samples, "seed": seed,
            "exact_operations": exact_ops, "targets": rows}


def text(data: dict, markdown: bool = False) -> str:
    """One row per target and form: operations (and their share of the exact computed form's),
    the largest certified and measured errors, and the largest target."""
    header = ["--max-error", "form", "operations", "of exact", "certified max", "measured max", "target max", "bytes"]
    notes = []
    table = []
    exact = data["exact_operations"]
    for row in data["targets"]:
        for kind, f in row["forms"].items():
            if not f["compiled"]:
                table.append([row["target"], kind, "-", "-", "-", "-", "-", "-"])
                notes.append(f"{kind} at --max-error {row['target']}: not compiled: {f['reason']}")
                continue
            share = f"{f['total_operations'] / exact:.2f}x" if exact else "-"
            cert = "-" if f["certified_error"] is None else f"{max(f['certified_error']):.3g}"
            if f["certified_error"] is not None and not any(f["target_error"]):  # 0: exact up to the rounding
                cert += " (rounding)"
                notes.append(f"{kind} at --max-error {row['target']}: exact up to {data['real']}'s rounding; its "
                             "certified error is the header's rounding alone, which target 0 allows")
            elif f["certified_error"] is not None and any(c > t * (1 + 1e-12) for c, t in
                                                          zip(f["certified_error"], f["target_error"])):
                cert += " (over)"
                notes.append(f"{kind} at --max-error {row['target']}: certified above the target on some joint "
                             f"(build refuses it in {data['real']})")
            table.append([row["target"], kind, f"{f['total_operations']:,}", share, cert,
                          f"{max(f['measured_error']):.3g}", f"{max(f['target_error']):.3g}", f"{f['bytes']:,}"])
    title = (f"{data['robot']}: what each --max-error buys, in {data['real']} (operations counted from the emitted C; "
             f"certified: derived, the header's rounding included; measured at {data['samples']} seeded states "
             "[N·m or N])")
    if markdown:
        lines = [title, "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in table] + ["", *notes])
    widths = [max(len(str(r[k])) for r in [header, *table]) for k in range(len(header))]
    line = lambda cells: "  ".join(str(c).ljust(w) if k < 2 else str(c).rjust(w)  # noqa: E731
                                   for k, (c, w) in enumerate(zip(cells, widths)))
    return "\n".join([title, line(header), "  ".join("-" * w for w in widths), *map(line, table), *notes])


def csv_text(data: dict) -> str:
    """Long format: target, form, quantity, value (schemas/csv.md)."""
    import csv
    import io

    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["target", "form", "quantity", "value"])
    for row in data["targets"]:
        for kind, f in row["forms"].items():
            if not f["compiled"]:
                continue
            w.writerow([row["target"], kind, "operations", f["total_operations"]])
            w.writerow([row["target"], kind, "certified_max", "" if f["certified_error"] is None
                        else max(f["certified_error"])])
            w.writerow([row["target"], kind, "measured_max", max(f["measured_error"])])
    return out.getvalue()


def plot(data: dict, path: str) -> None:
    """Operations per call against the target (left), certified and measured error against the
    target (right), one line per form."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise MissingDependency(" needs matplotlib: pip install 'cstab[plot]' (or pip install matplotlib)",
                                "plot") from None
    fig, (ops_ax, err_ax) = plt.subplots(1, 2, figsize=(10, 4))
    labels = [row["target"] for row in data["targets"]]
    x = np.arange(len(labels))
    for kind, marker, color in (("compute", "o", "C0"), ("plan", "s", "C1")):
        got = [(k, row["forms"][kind]) for k, row in enumerate(data["targets"]) if row["forms"][kind].get("compiled")]
        if not got:
            continue
        ops_ax.plot([k for k, _ in got], [f["total_operations"] for _, f in got], marker + "-", color=color, label=kind)
        err_ax.plot([k for k, f in got if f["certified_error"]], [max(f["certified_error"]) for _, f in got
                                                                  if f["certified_error"]], marker + "-",
                    color=color, label=f"{kind}: certified")
        err_ax.plot([k for k, _ in got], [max(f["measured_error"]) for _, f in got], marker + "--",
                    color=color, alpha=0.6, label=f"{kind}: measured")
    for ax in (ops_ax, err_ax):
        ax.set_xticks(x, labels)
        ax.set_xlabel("--max-error")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    ops_ax.set_ylabel(f"operations per call ({data['real']})")
    err_ax.set_ylabel("max torque error [N·m or N]")
    err_ax.set_yscale("log")
    fig.suptitle(f"{data['robot']}: what each error target buys")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)

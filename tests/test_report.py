"""cstab report: the memo's formulas exactly, measured errors, agreement with cstab eval; the
sweep's text and the plot (the computed forms beside the tables), --plot's suffix checked first."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from conftest import eval_values, robot, run, run_cli

from cstab.analysis.report.measure import memo_formulas, report
from cstab.analysis.report.render import COLUMNS
from cstab.analysis.report.render import text as report_text
from cstab.cgen import operation_count
from cstab.forms.computed.compile import compile_computation
from cstab.forms.plan.compile import compile_plan
from cstab.model.sampling import sample_states
from cstab.reduce.target import Target
from cstab.resources import data_dir

# One worker runs this module (pytest-xdist --dist loadgroup): rod3's and UR5's reports are measured once, not once per
# worker that runs a test of them.
pytestmark = pytest.mark.xdist_group("report")

SCHEMA = json.loads((data_dir("schemas") / "report.schema.json").read_text())


def independent_memo(n: int, m: int) -> dict:
    """Figure 7 and the memo's text, written out again: dims, coefficients/joint, ops/joint."""
    return {
        "full_lookup": (3 * n, 1, 0, n * m ** (3 * n)),
        "state_space": (2 * n, n + 1, n, n * (n + 1) * m ** (2 * n)),
        "configuration_space": (n, n * (n + 1) // 2 + n + 1, n * (n + 1) // 2 + n, n * (n + 1) * (n + 2) // 2 * m**n),
    }


@pytest.mark.parametrize("n", [1, 3, 6])
@pytest.mark.parametrize("m", [4, 16])
def test_formula_columns_equal_the_memo(n, m):
    formulas = memo_formulas(n, m, "double")
    for method, (dims, coeffs, ops, entries) in independent_memo(n, m).items():
        got = formulas[method]
        assert got["table_dimensions"] == dims and got["coefficients_per_entry"] == coeffs
        assert got["entries"] == entries and got["bytes"] == 8 * entries
        assert got["operations_per_cycle"] == {"multiplications": n * ops, "additions": n * ops}
    # the memo's totals: n^2(n+3)/2 operations, [n(n+1)(n+2)/2] m^n entries
    assert formulas["configuration_space"]["operations_per_cycle"]["multiplications"] == n * n * (n + 3) // 2


@pytest.fixture(scope="module")
def rod3_report():
    return report(robot("rod3"), sweep=(4, 8, 16), samples=400, seed=3)


@pytest.fixture(scope="module")
def ur5_report():
    return report(robot("ur5"), sweep=(3, 6), samples=300, seed=4)


def first_max(data) -> float:
    """Worst table error at the coarsest resolution: the plan (1% target) must do far better."""
    return data["results"][0]["methods"]["configuration_space"]["error"]["max"]


@pytest.mark.parametrize("which", ["rod3_report", "ur5_report"])
def test_report_is_valid_and_measured(which, request):
    data = request.getfixturevalue(which)
    jsonschema.validate(data, SCHEMA)
    n = data["dof"]
    emitted = operation_count(compile_computation(robot(data["robot"])), interp="exact", real=data["real"])
    for result in data["results"]:
        methods = result["methods"]
        assert list(methods) == ["full_lookup", "state_space", "configuration_space", "full_calculation",
                                "configuration_space_optimized", "full_calculation_optimized"]
        assert methods["configuration_space_optimized"]["error"]["max"] < first_max(data)
        memo = independent_memo(n, result["resolution"])
        for method, (dims, coeffs, _, entries) in memo.items():
            assert methods[method]["memo"]["table_dimensions"] == dims
            assert methods[method]["memo"]["entries"] == entries
        full = methods["full_calculation"]
        assert np.all(np.array(full["error"]["per_joint_max"]) <= full["certified_error"])  # in --real float
        assert full["operations_formula"]["multiplications"] == 150 * n - 48
        assert full["operations_per_cycle"] == emitted  # counted from the emitted C, not a formula
        pruned = methods["full_calculation_optimized"]
        assert np.all(np.array(pruned["error"]["per_joint_max"]) <= pruned["certified_error"])
        assert methods["configuration_space"]["table_dimensions"] < n  # the base joint is dropped
    from cstab.analysis.firmware import missing_tools

    m4f = data["cortex_m4f"]
    assert m4f["measured"] == (not missing_tools())
    if m4f["measured"]:
        assert set(m4f["forms"]) == {"configuration_space_optimized", "full_calculation_optimized"}
        assert all(f["max_difference"] <= 1e-3 and f["instructions"] > 0 for f in m4f["forms"].values())
        assert all(f["flash_parts"] == ["torque"] for f in m4f["forms"].values())  # what its flash counts, said:
        from cstab.analysis.report.render import text as render_text

        assert render_text(data).count("B flash (torque)") == len(m4f["forms"])
    else:
        assert "not installed" in m4f["reason"]
    rec = data["recommendation"]
    meeting = {k: m for k, m in data["results"][0]["methods"].items() if k.endswith("_optimized")
               and m["certified_error"] is not None and np.all(np.array(m["certified_error"]) <= np.array(
                   data["results"][0]["methods"]["full_calculation_optimized"]["target"]))}
    assert rec["method"] == min(meeting, key=lambda k: sum(meeting[k]["operations_per_cycle"].values()))
    first, last = data["results"][0]["methods"], data["results"][-1]["methods"]
    for method in ("full_lookup", "state_space", "configuration_space"):
        assert last[method]["error"]["max"] < first[method]["error"]["max"]
        assert last[method]["error"]["rms"] < first[method]["error"]["rms"]


def test_configuration_space_error_agrees_with_cstab_eval(fresh_dir, rod3_report):
    """Build the same table with the CLI, evaluate the same states with `cstab eval`, compare."""
    r = robot("rod3")
    q, qd, qdd = sample_states(r, 400, seed=3)
    np.savetxt("states.csv", np.hstack([q, qd, qdd]), delimiter=",", fmt="%.17g")
    res = run_cli("build", "rod3", "--resolution", "16", "--dtype", "float32", "-o", "t.h5", "-q")
    assert res.exit_code == 0, res.output
    from conftest import exact

    ref = exact("rod3", q, qd, qdd)
    section = rod3_report["results"][-1]["methods"]["configuration_space"]
    for interp in ("nearest", "linear"):
        out = run_cli("eval", "t.h5", "--states", "states.csv", "--interp", interp).output
        tau = eval_values(out)
        err = tau - ref
        expected = section["error_by_interp"][interp]
        assert np.abs(err).max() == pytest.approx(expected["max"], rel=1e-9)
        assert np.sqrt(np.mean(err**2, axis=0)) == pytest.approx(expected["per_joint_rms"], rel=1e-9)


def test_cli_formats_and_plot(fresh_dir):
    args = ["report", "rod1", "--sweep", "4,8", "--samples", "50"]
    text = run_cli(*args).output
    assert "full table look-up" in text and "configuration space" in text and "M = 8" in text
    md = run_cli(*args, "--format", "markdown").output
    assert md.count("| M = ") == 2
    csv = run_cli(*args, "--format", "csv").output.splitlines()
    assert csv[0] == "resolution,method,quantity,value"
    res = run_cli(*args, "--format", "json", "--plot", "p.png", "-q")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    jsonschema.validate(data, SCHEMA)
    # the CSV holds, row for row, what the JSON says of every method at every resolution
    expected = set()
    for result in data["results"]:
        for method, m in result["methods"].items():
            if method not in COLUMNS:
                continue
            rows = {k: m[k] for k in ("table_dimensions", "coefficients_per_entry", "entries", "bytes")}
            rows |= dict(m["operations_per_cycle"] or {})
            rows |= {f"error_{k}": m["error"][k] for k in ("rms", "max")}
            rows |= {f"memo_{k}": v for k, v in m["memo"].items() if isinstance(v, (int, float)) or v is None}
            expected |= {(str(result["resolution"]), method, k, v) for k, v in rows.items()}
    got = {(r, m, k, v) for r, m, k, v in (line.split(",") for line in csv[1:])}
    assert {(r, m, k) for r, m, k, _ in got} == {(r, m, k) for r, m, k, _ in expected}
    values = {(r, m, k): v for r, m, k, v in got}
    for r, m, k, v in expected:
        assert values[r, m, k] == ("" if v is None else str(v)) or float(values[r, m, k]) == pytest.approx(v), (r, m, k)
    assert (fresh_dir / "p.png").read_bytes()[:4] == b"\x89PNG"
    res = run_cli(*args, "--plot", "p.png")
    assert res.exit_code == 1 and "--force" in res.output


def test_tables_too_large_to_build_are_measured_lazily():
    """Beyond --max-memory the configuration-space table is evaluated at only the nodes the samples touch."""
    data = report(robot("ur5"), sweep=(3, 6), samples=200, seed=5, max_memory=2**20)
    jsonschema.validate(data, SCHEMA)
    small, big = (r["methods"]["configuration_space"] for r in data["results"])
    assert small["built"] and not big["built"] and big["file_bytes"] is None
    assert big["nodes"] == 6**5 and big["error"]["max"] < small["error"]["max"]
    # the command says so in the configuration-space column (rod3's M = 6 table needs more than 1 KiB)
    assert "lazy, unpruned" not in run_cli("report", "rod3", "--sweep", "6", "--samples", "50").stdout
    text = run_cli("report", "rod3", "--sweep", "6", "--samples", "50", "--max-memory", "1KiB").stdout
    assert "lazy, unpruned" in text
    # and its table keeps within 100 columns, as every report's does (test_report_text_fits_100_columns)
    from cstab.analysis.report.render import text as render

    assert max(len(line) for line in render(data).splitlines()) <= 100


def test_report_text_fits_100_columns(ur5_report):
    from cstab.analysis.report.render import text

    lines = text(ur5_report).splitlines()
    assert max(len(line) for line in lines) <= 100, max(lines, key=len)
    # however long or short a build took (under 1,000 s): its seconds keep within 4 characters
    for seconds, shown in ((987.654, "988 s"), (16.56, "16.6 s"), (0.012345, "0.01 s")):
        timed = copy.deepcopy(ur5_report)
        for result in timed["results"]:
            for m in result["methods"].values():
                if "build_seconds" in m:
                    m["build_seconds"] = seconds
        lines = text(timed).splitlines()
        assert max(len(line) for line in lines) <= 100, max(lines, key=len)
        assert any(shown in line for line in lines if line.startswith("build time, file"))
    assert any(line.startswith("recommendation:") for line in lines)


def test_the_parts_table_counts_each_parts_operations_and_recommends_per_part(rod3_report):
    """parts x forms: each part's operations as its C function is emitted, its certified bound as
    the form gives it, and per part the cheapest form whose bound meets the part's target."""
    from cstab.forms.parts import primitive

    PARTS = primitive()  # the derived parts (M⁻¹, forward dynamics): tests/test_forward_dynamics.py

    parts = rod3_report["parts"]
    assert set(parts["forms"]) == {"configuration_space_optimized", "full_calculation_optimized",
                                   "configuration_space M=4", "configuration_space M=8", "configuration_space M=16"}
    plan = compile_plan(robot("rod3"), Target.parse("1%"))
    for part in PARTS:
        assert parts["forms"]["configuration_space_optimized"][part]["operations"] == \
            operation_count(plan, part, interp="exact", real="float")
        assert parts["forms"]["configuration_space_optimized"][part]["certified_error"] == \
            pytest.approx(plan.certified_parts()[part].tolist(), rel=1e-12)
        meets = [name for name, row in parts["forms"].items() if row[part]["certified_error"] is not None
                 and np.all(np.array(row[part]["certified_error"]) <= np.array(parts["targets"][part]) * (1 + 1e-12))]
        best = min(meets, key=lambda k: sum(parts["forms"][k][part]["operations"].values())) if meets else None
        assert parts["recommendation"][part] == best
    text = report_text(rod3_report)
    assert "parts of the dynamics" in text and all(f"\n{part} " in text for part in PARTS)


def test_error_sweep_reports_operations_certified_and_measured_error_per_target(fresh_dir):
    """report --error-sweep: per target, the computed form and the plan as build emits them: the
    operations counted from their C, a certified bound within the target and above the error
    measured against rnea, and operations that never grow with the target."""
    res = run_cli("report", "rod3", "--error-sweep", "0,1%,10%", "--samples", "200", "--format", "json",
                  "--plot", "s.png")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    jsonschema.validate(data, json.loads((Path(__file__).parent.parent / "schemas" / "error-sweep.schema.json")
                                         .read_text()))
    assert [row["target"] for row in data["targets"]] == ["0", "1%", "10%"]
    assert data["targets"][0]["forms"]["plan"] == {"compiled": False, "reason": "--max-error 0: a plan needs a target "
                                                   "above 0: it stores its coefficients rounded, so it is never exact "
                                                   "(0 is exact up to the real type's rounding: the computed form)"}
    assert data["exact_operations"] == sum(operation_count(compile_computation(robot("rod3")), interp="exact",
                                                           real="float")
                                           .values())
    for kind in ("compute", "plan"):
        rows = [row["forms"][kind] for row in data["targets"] if row["forms"][kind]["compiled"]]
        ops = [f["total_operations"] for f in rows]
        assert ops == sorted(ops, reverse=True)
        for f in rows:
            assert np.all(np.array(f["measured_error"]) <= np.array(f["certified_error"]))
            assert np.all(np.array(f["certified_error"]) <= np.array(f["target_error"]) + 1e-12) or \
                max(f["target_error"]) == 0
    assert (fresh_dir / "s.png").read_bytes()[:4] == b"\x89PNG"
    text = run_cli("report", "rod3", "--error-sweep", "1%", "--samples", "50", ok=True).stdout
    assert "of exact" in text and "compute" in text and "plan" in text
    assert "belong to figure 7" in run_cli("report", "rod3", "--error-sweep", "1%", "--sweep", "4").output


def test_report_sweep_prints_the_forms_that_do_not_depend_on_m_once(fresh_dir):
    out = run_cli("report", "rod3", "--sweep", "2,4", "--samples", "50", "--target", "none", ok=True).stdout
    assert out.count("cstab computed  ") <= 2 and out.count("any M") == 1
    assert out.count("M = 2 ") == 1 and out.count("M = 4 ") == 1
    assert "configuration_space" not in out and "full_calculation" not in out


def test_report_plot_draws_the_computed_forms_beside_the_tables(fresh_dir, monkeypatch):
    import matplotlib.figure

    seen = {}

    def capture(fig, path, *args, **kwargs):
        ax = fig.axes[0]
        seen["labels"] = [t.get_text() for t in ax.get_legend().get_texts()]
        seen["title"] = ax.get_title()

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", capture)
    from cstab.analysis.report import measure, render

    data = measure.report(robot("rod3"), (2, 4), samples=50, target="none")
    render.plot(data, "r.png")
    assert any(label.startswith("cstab computed (") for label in seen["labels"])
    assert any(label.startswith("full calculation (") for label in seen["labels"])
    assert "0 bytes, exact" not in seen["title"]


@pytest.mark.parametrize("plot", ["r", "r.jpg"])
def test_plot_suffix_is_checked_before_any_work(fresh_dir, plot):
    res = run("report", "rod3", "--plot", plot)
    assert res.exit_code == 1 and ".png, .svg, .pdf" in res.output and "Format" not in res.output

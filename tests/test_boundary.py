"""The command line's boundary: a target parsed once into a value, evaluation modes by keyword,
domain errors that cli/ words as options, and options that mean one thing (issues 32 and 36)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import robot, run_cli

from cstab.errors import TargetError
from cstab.reduce.target import EXACT, Target


# --- a target is parsed once -------------------------------------------------------------------
def test_zero_written_as_0_0_0_or_0_percent_gives_the_same_header_bytes():
    headers = {text: run_cli("build", "rod1", "--max-error", text, "-o", "-", "-q", ok=True).output
               for text in ("0", "0.0", "0%")}
    assert len(set(headers.values())) == 1, {k: len(v) for k, v in headers.items()}
    assert "exact (no --max-error)" in headers["0"]


@pytest.mark.parametrize("text", ["0", "0.0", "0%", " 0 ", "0e0"])
def test_every_spelling_of_zero_is_the_exact_target_printed_0(text):
    t = Target.parse(text)
    assert t.is_zero and str(t) == "0" and t.per_joint(robot("rod3"), np.ones(3)).tolist() == [0.0] * 3
    assert str(EXACT) == "0" and EXACT.is_zero


def test_a_target_prints_as_written_and_scales_like_the_certified_grid_needs():
    assert str(Target.parse("1%")) == "1%" and str(Target.parse("1e-9")) == "1e-9"
    assert str(Target.parse("1%").scaled(0.1)) == "0.1%" and str(Target.parse("0.5").scaled(0.1)) == "0.05"
    assert str(Target.share(0.1)) == "0.1%" and str(Target.absolute([1.0, 2.5])) == "1,2.5"


def test_a_percentage_is_of_the_smaller_of_the_effort_limit_and_the_need():
    r = robot("rod3")
    need = np.array([1e6, 1.0, 0.0])  # above every limit, below it, nothing
    limits = np.array([j.effort if j.effort else need[k] for k, j in enumerate(r.joints)])
    expected = 0.02 * np.minimum(limits, np.maximum(need, 1e-12))
    assert np.array_equal(Target.parse("2%").per_joint(r, need), expected)
    assert np.array_equal(Target.parse("0.3").per_joint(r, need), np.full(3, 0.3))


@pytest.mark.parametrize("text, message", [
    ("abc", "--max-error: 'abc' is not a number"), ("nan%", "--max-error: 'nan' is not a finite number"),
    ("-1%", "must be zero or positive (0 is exact up to the real type's rounding)"), ("101%", "above 100%")])
def test_a_bad_target_is_a_target_error_naming_the_quantity_and_value(text, message):
    with pytest.raises(TargetError) as caught:
        Target.parse(text, "max_error")
    assert caught.value.quantity == "max_error" and caught.value.value == text and message in str(caught.value)


# --- an evaluation is (interpolation, real type), taken by keyword ------------------------------
def test_functions_taking_an_interpolation_and_a_real_type_take_both_by_keyword():
    import inspect

    from cstab import cgen

    for fn in (cgen.operation_count, cgen.header_bound, cgen.header_rounding, cgen.header_loaded, cgen.generate):
        params = inspect.signature(fn).parameters
        assert params["interp"].kind is params["real"].kind is inspect.Parameter.KEYWORD_ONLY, fn.__name__


# --- options that mean one thing ---------------------------------------------------------------
def test_parts_and_quantity_accept_both_spellings_of_a_part(fresh_dir):
    run_cli("build", "rod1", "--resolution", "2", "-o", "t.h5", "-q", ok=True)
    dashed = run_cli("eval", "t.h5", "--q", "0.3", "--quantity", "mass-matrix", ok=True).output
    assert run_cli("eval", "t.h5", "--q", "0.3", "--quantity", "mass_matrix", ok=True).output == dashed
    headers = [run_cli("build", "rod1", "--resolution", "2", "--parts", parts, "-o", "-", "-q", ok=True).output
               for parts in ("gravity,mass-matrix", "gravity,mass_matrix")]
    assert headers[0] == headers[1] and "cstab_rod1_mass_matrix(" in headers[0]


@pytest.mark.parametrize("args, message", [
    (("--interp", "cubic"), "--interp cubic: a plan or computed form"),
    (("--tolerance", "5%"), "--tolerance 5%: with --max-error E the pruning budget comes from E"),
])
def test_an_option_a_max_error_build_would_ignore_is_refused(fresh_dir, args, message):
    result = run_cli("build", "rod1", "--max-error", "1%", *args, "-o", "r.h")
    assert result.exit_code == 1 and message in result.output, result.output


def test_fixed32_with_a_plan_says_to_use_the_computed_form(fresh_dir):
    result = run_cli("build", "rod1", "--real", "fixed32", "--method", "plan", "--max-error", "1%", "-o", "r.h")
    assert result.exit_code == 1 and "a plan's sums are float or double; use --method compute" in result.output
    assert "add --max-error" not in result.output


def test_verbose_max_error_build_prints_its_stage_timings(fresh_dir):
    result = run_cli("-v", "build", "rod1", "--max-error", "1%", "-o", "r.h", ok=True)
    for stage in ("loading the robot: ", "choosing the form: ", "compute: compiled and checked in ",
                  "plan: compiled and checked in ", "writing the header: "):
        assert stage in result.output, (stage, result.output)


def test_a_fixed32_build_prints_the_fixed32_bound_of_its_header(fresh_dir):
    from cstab.cgen import header_bound
    from cstab.forms.computed.compile import compile_computation
    from cstab.units import per_joint

    out = run_cli("build", "rod1", "--max-error", "1%", "--real", "fixed32", "-o", "r.h", ok=True).output
    form = compile_computation(robot("rod1"), Target.parse("1%"))
    expected = per_joint(form.joints, header_bound(form, interp="linear", real="fixed32"))
    assert f"fixed32  certified per joint in this header's fixed32 (derived, its rounding included): {expected}" in out


def test_target_zero_is_exact_up_to_the_rounding_everywhere(fresh_dir):
    from cstab.analysis.report.sweep import text

    out = run_cli("build", "rod1", "--max-error", "0", "-o", "r.h", ok=True).output
    assert "chosen: compute" in out and "a plan needs a target above 0" in out and "exceeds the target" not in out
    negative = run_cli("build", "rod1", "--max-error", "-1%", "-o", "r.h")
    assert negative.exit_code == 1 and "zero or positive (0 is exact up to the real type's rounding)" in negative.output
    row = {"compiled": True, "total_operations": 10, "certified_error": [0.00624], "measured_error": [1e-4],
           "target_error": [0.0], "bytes": 8}
    over = dict(row, certified_error=[0.2], target_error=[0.1])
    data = {"robot": "r", "real": "float", "samples": 1, "exact_operations": 10,
            "targets": [{"target": "0", "forms": {"compute": row}}, {"target": "0.1", "forms": {"compute": over}}]}
    lines = text(data).splitlines()
    assert "0.00624 (rounding)" in lines[3] and "0.2 (over)" in lines[4]
    assert any("exact up to float's rounding" in line for line in lines)

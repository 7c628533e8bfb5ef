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

"""Golden headers of every kind (grid nearest/linear/cubic, plan, computed; float and double; with the tip frame's pose, Jacobian and J̇ q̇), each
the reviewed text (UPDATE_GOLDEN=1 rewrites it) and each compiled as strict C99 and as C++17 and
run against the form it was generated from, as cantools compiles its generated-C goldens.

The reviewed text is compared token by token, and a number to within the last bits of a fit:
BLAS chooses its kernels by the processor, so a plan's fitted values (and the header's mark,
a hash of the text) differ in their last digits between machines, never in what is emitted."""

from __future__ import annotations

import copy
import functools
import os
import re
from pathlib import Path

import numpy as np
import pytest
from cbuild import compile_harness, run_parts_harness
from conftest import robot, table

from cstab.cgen import generate
from cstab.forms.computed.compile import compile_computation
from cstab.forms.computed.kinematics import kinematics_for
from cstab.forms.plan.compile import compile_plan
from cstab.model.sampling import sample_states
from cstab.reduce.target import Target

# One worker runs this module (pytest-xdist --dist loadgroup): its rod3 forms are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("golden")

GOLDEN = Path(__file__).parent / "golden"
REL = {"float": 2e-5, "double": 1e-12, "fixed32": 0.0}  # |C - Python| per unit of the largest torque, by real type
NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d*(?:[eE][-+]?\d+)?|\d+[eE][-+]?\d+)f?(?![\w.])")
MARK = re.compile(r"HEADER_[0-9A-F]{12}")
LAST_BITS = {"float": 2.5e-7, "double": 1e-14, "fixed32": 0.0}  # relative; and 1e-12 absolute, noise-level bounds


@functools.cache
def form(kind: str):
    """rod3's form of `kind`, carrying the tip frame as `cstab build` makes it (a copy: conftest's grid stays frameless)."""
    r = robot("rod3")
    if kind == "grid":
        made = copy.copy(table("rod3", ("8",), "0.1%"))
    else:
        made = compile_plan(r, Target.parse("1%")) if kind == "plan" else compile_computation(r, Target.parse("0"))  # exact
    made.kinematics = kinematics_for(r, (), made.kinematics_convention)
    return made


CASES = [("grid", interp, real) for interp in ("nearest", "linear", "cubic") for real in ("float", "double")]
CASES += [(kind, "exact", real) for kind in ("plan", "compute") for real in ("float", "double")]
CASES += [("compute", "exact", "fixed32")]


def _name(kind: str, interp: str, real: str) -> str:
    return f"rod3_{kind}_{interp}_{real}.h" if kind == "grid" else f"rod3_{kind}_{real}.h"


def _text(kind: str, interp: str, real: str) -> str:
    extra = {"interp": interp} if kind == "grid" else {}
    return generate(form(kind), real=real, filename=_name(kind, interp, real), **extra)


@pytest.mark.parametrize("kind,interp,real", CASES)
def test_golden_header_is_the_reviewed_text(kind, interp, real):
    path = GOLDEN / _name(kind, interp, real)
    text = _text(kind, interp, real)
    if os.environ.get("UPDATE_GOLDEN"):
        path.write_text(text)
    assert _agree(text, path.read_text(), real)


def _agree(text: str, golden: str, real: str) -> bool:
    """The same text, but numbers to within their last bits and the header mark left out."""
    text, golden = MARK.sub("HEADER_", text), MARK.sub("HEADER_", golden)
    if NUMBER.split(text) != NUMBER.split(golden):
        return text == golden  # pytest shows the difference
    pairs = [(float(a.rstrip("f")), float(b.rstrip("f"))) for a, b in zip(NUMBER.findall(text), NUMBER.findall(golden))]
    return all(abs(a - b) <= LAST_BITS[real] * max(abs(a), abs(b)) + 1e-12 for a, b in pairs)


def test_golden_texts_agree_only_to_the_last_bits():
    golden = (GOLDEN / _name("plan", "exact", "double")).read_text()
    first = NUMBER.search(golden)
    value = float(first.group())

    def with_first(x: float) -> str:
        return golden[:first.start()] + repr(x) + golden[first.end():]

    assert _agree(golden, golden, "double")
    assert _agree(with_first(value * (1 + 4e-16)), golden, "double")
    assert not _agree(with_first(value * (1 + 1e-9)), golden, "double")
    assert not _agree(golden.replace("c[", "d[", 1), golden, "double")


@pytest.mark.parametrize("lang", ["c", "c++"])
@pytest.mark.parametrize("kind,interp,real", CASES)
def test_golden_header_compiles_strictly_and_computes_what_its_form_computes(tmp_path, kind, interp, real, lang):
    """The golden file itself, not a fresh one, compiled with -Werror and run at seeded states."""
    f = form(kind)
    exe = compile_harness(tmp_path, (GOLDEN / _name(kind, interp, real)).read_text(), "cstab_rod3", f.dof, lang,
                          flags=("-O2",))
    q, qd, qdd = sample_states(robot("rod3"), 40, seed=11)
    if real == "fixed32":  # integer states in, integer torques out: bit for bit the host's fixed32 program
        from cstab.forms.computed.fixed import fixed_plan, formats, to_fixed

        fmt = formats(f)
        ints = [to_fixed(x, k) for x, k in ((q, fmt.q), (qd, fmt.qd), (qdd, fmt.qdd))]
        out = run_parts_harness(exe, *ints, ("torque",))
        q, qd, qdd = (x / 2.0**k for x, k in zip(ints, (fmt.q, fmt.qd, fmt.qdd)))
    else:
        out = run_parts_harness(exe, q, qd, qdd, ("torque",))
    tau = out["torque"] * (2.0 ** -fixed_plan(f, "torque").out_frac if real == "fixed32" else 1.0)
    mode = interp if kind == "grid" else real if kind == "compute" else None
    expected = f.torque(q, qd, qdd, mode)
    scale = np.abs(expected).max()
    assert np.abs(tau - expected).max() <= REL[real] * scale
    assert out["in_range"].all() and out["state_in_range"].all()  # seeded states lie within the ranges and bounds

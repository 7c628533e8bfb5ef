"""Compiled forms kept by what they are made from (cstab/model/memo.py `form`): a second robot object
read the same way gets a copy of the form compiled before, byte for byte, without compiling again;
another robot, another target or a fitted robot compiles its own."""

from __future__ import annotations

import contextlib
import dataclasses

import numpy as np

from cstab.forms.computed import compile as computed_compile
from cstab.forms.computed.compile import compile_computation
from cstab.model import memo
from cstab.model.robots import load_robot
from cstab.reduce.target import Target


@contextlib.contextmanager
def counted():
    """The computed forms actually compiled within (a plain patch: conftest's monkeypatch of cstab
    turns the memo off)."""
    calls = []
    real = computed_compile._attempts
    computed_compile._attempts = lambda *a: calls.append(a) or real(*a)
    try:
        yield calls
    finally:
        computed_compile._attempts = real


def test_the_same_robot_read_twice_compiles_once_and_each_caller_gets_its_own_copy():
    target = Target.parse("1%")
    with counted() as calls:
        first = compile_computation(load_robot("rod1", params=("l=0.41",)), target)
        second = compile_computation(load_robot("rod1", params=("l=0.41",)), target)
    assert len(calls) == 1
    assert second is not first
    q = np.array([[0.3], [-1.1]])
    assert np.array_equal(first.torque(q, q, q), second.torque(q, q, q))
    assert first.certified_error("float").tobytes() == second.certified_error("float").tobytes()
    first.notes = ["changed by its caller"]
    assert compile_computation(load_robot("rod1", params=("l=0.41",)), target).notes != first.notes


def test_another_robot_or_target_compiles_again():
    with counted() as calls:
        compile_computation(load_robot("rod1", params=("l=0.43",)), Target.parse("1%"))
        compile_computation(load_robot("rod1", params=("l=0.43",), ranges=("theta=-1:1",)), Target.parse("1%"))
        compile_computation(load_robot("rod1", params=("l=0.43",)), Target.parse("2%"))
        compile_computation(load_robot("rod1", params=("l=0.44",)), Target.parse("1%"))
    assert len(calls) == 4


def test_a_test_that_patches_cstab_compiles_afresh(monkeypatch):
    """conftest's guard: a patch of cstab turns the memo off for the test (and a plain one does not)."""
    monkeypatch.setenv("CSTAB_UNUSED", "1")
    assert memo.FORMS_KEPT > 0
    monkeypatch.setattr(computed_compile, "ROUNDING_SHARE", computed_compile.ROUNDING_SHARE)
    assert memo.FORMS_KEPT == 0


def test_fingerprint_tells_robots_apart_by_content_and_keeps_no_fitted_robot():
    a, b = load_robot("rod3"), load_robot("rod3")
    assert memo.fingerprint(a) == memo.fingerprint(b)
    assert memo.fingerprint(load_robot("rod3", lock=("theta3=0.5",))) != memo.fingerprint(a)
    assert memo.fingerprint(load_robot("rod3", max_velocity=("theta1=2",))) != memo.fingerprint(a)
    assert memo.fingerprint(dataclasses.replace(a, friction=object())) is None
    assert memo.fingerprint(dataclasses.replace(a, identified=object())) is None

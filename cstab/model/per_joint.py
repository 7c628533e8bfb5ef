"""Parse per-joint option values (`VALUE` or `JOINT=VALUE`) into checked dicts."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from ..errors import InputError, quantity_of


def split_assignment(item: str, option: str, example: str) -> tuple[str | None, str]:
    """`JOINT=VALUE` -> (JOINT, VALUE); a bare `VALUE` -> (None, VALUE)."""
    name, sep, value = item.partition("=")
    if not sep:
        return None, item.strip()
    if not name.strip():
        raise InputError(f" {item!r}: missing joint name before '=' (e.g. {example})", quantity_of(option))
    return name.strip(), value.strip()


LISTED = 10  # joint names an error lists before "and N more"


def suggest(name: str, valid: Sequence[str], what: str = "joints") -> str:
    """'did you mean A or B?' for the closest valid names, else the valid ones (at most LISTED)."""
    import difflib

    inside = [v for v in valid if name.lower() in v.lower()]
    close = (inside + [v for v in difflib.get_close_matches(name, list(valid), n=3, cutoff=0.6)
                       if v not in inside])[:3]
    if close:
        return f"did you mean {' or '.join(close)}?"
    more = len(valid) - LISTED
    return f"valid {what}: " + ", ".join(valid[:LISTED]) + (f" and {more} more (the URDF lists them all)"
                                                             if more > 0 else "")


def check_names(names: Iterable[str], valid: Sequence[str], option: str) -> None:
    """Refuse joint names that the robot does not have: the closest valid ones (did you mean),
    else the valid ones, at most LISTED of them."""
    for name in names:
        if name not in valid:
            raise InputError(f": the robot has no joint {name!r}; {suggest(name, valid)}", quantity_of(option))


def to_float(text: str, option: str) -> float:
    """A finite float from option text, or a one-line InputError."""
    try:
        value = float(text)
    except ValueError:
        raise InputError(f": {text!r} is not a number", quantity_of(option)) from None
    if not math.isfinite(value):
        raise InputError(f": {text!r} is not a finite number", quantity_of(option))
    return value


ALL = "all"  # `all=VALUE`: the value of every joint (unless the robot has a joint of that name)


def per_joint(
    items: Sequence[str], option: str, valid: Sequence[str], example: str
) -> tuple[str | None, dict[str, str]]:
    """Split values of a repeatable option: (value for all joints or None, {joint: value}); a bare
    VALUE and `all=VALUE` are for all joints, a later item overriding an earlier one."""
    default: str | None = None
    named: dict[str, str] = {}
    for item in items:
        name, value = split_assignment(item, option, example)
        if name is None or (name == ALL and ALL not in valid):
            default = value
        else:
            named[name] = value
    check_names(named, valid, option)
    return default, named


def positive_per_joint(
    items: Sequence[str], option: str, valid: Sequence[str], example: str
) -> dict[str, float]:
    """{joint: positive float} for each joint named or covered by a bare value."""
    default, named = per_joint(items, option, valid, example)
    values: dict[str, float] = {}
    for joint in valid:
        text = named.get(joint, default)
        if text is None:
            continue
        value = to_float(text, option)
        if value <= 0:
            raise InputError(f" {joint}={text}: must be positive", quantity_of(option))
        values[joint] = value
    return values


def parse_ranges(items: Sequence[str], valid: Sequence[str]) -> dict[str, tuple[float, float]]:
    """--range JOINT=LO:HI values as {joint: (lo, hi)} [rad or m]."""
    ranges: dict[str, tuple[float, float]] = {}
    for item in items:
        name, value = split_assignment(item, "--range", "elbow_joint=-1.5:1.5")
        lo, sep, hi = value.partition(":")
        if name is None or not sep:
            raise InputError(f" {item!r} must have the form JOINT=LO:HI, e.g. elbow_joint=-1.5:1.5", "range")
        low, high = to_float(lo, "--range"), to_float(hi, "--range")
        if low >= high:
            raise InputError(f" {item!r}: LO must be below HI", "range")
        ranges[name] = (low, high)
    check_names(ranges, valid, "--range")
    return ranges


def parse_locks(items: Sequence[str]) -> dict[str, float]:
    """--lock JOINT=VALUE values as {joint: value} [rad or m]; names checked later."""
    locks: dict[str, float] = {}
    for item in items:
        name, value = split_assignment(item, "--lock", "panda_finger_joint1=0")
        if name is None:
            raise InputError(f" {item!r} must have the form JOINT=VALUE, e.g. panda_finger_joint1=0", "lock")
        locks[name] = to_float(value, "--lock")
    return locks

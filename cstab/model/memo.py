"""Facts about a robot that several forms need, computed once per robot object.

`cstab build --max-error` compiles a computed form and a plan of the same robot and names the
grid it would need; each starts from the same sampled joint effects and the same exact
expansion, which on a big robot take most of the build. A robot is never changed in place
(payloads, fits and locks make new ones), so what is derived from it holds while it lives;
the entries go with it. A plan's exact fit over the same joints as the reduction's expansion
is the same samples solved the same way: it is read back (model.expansion.exact_fit).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Hashable
from typing import TypeVar

T = TypeVar("T")
_ENTRIES: dict[int, dict] = {}


def _entries(robot) -> dict:
    entries = _ENTRIES.get(id(robot))
    if entries is None or entries.get("_model") is not robot.model:
        entries = _ENTRIES[id(robot)] = {"_model": robot.model}
        weakref.finalize(robot, _ENTRIES.pop, id(robot), None)
    return entries


def once(robot, key: Hashable, make: Callable[[], T]) -> T:
    """`make()`, computed the first time `key` is asked of this robot object (and its model)."""
    entries = _entries(robot)
    if key not in entries:
        entries[key] = make()
    return entries[key]


def latest(robot, slot: str, key: Hashable, make: Callable[[], T]) -> T:
    """`make()` for `key`, kept in `slot` of this robot until another key takes it: for large
    results (an expansion's samples) that the next caller most often asks again."""
    entries = _entries(robot)
    held = entries.get(slot)
    if held is None or held[0] != key:
        held = entries[slot] = (key, make())
    return held[1]

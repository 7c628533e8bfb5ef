"""Facts about a robot that several forms need, computed once per robot object.

`cstab build --max-error` compiles a computed form and a plan of the same robot and names the
grid it would need; each starts from the same sampled joint effects and the same exact
expansion, which on a big robot take most of the build. A robot is never changed in place
(payloads, fits and locks make new ones), so what is derived from it holds while it lives;
the entries go with it. A plan's exact fit over the same joints as the reduction's expansion
is the same samples solved the same way: it is read back (model.expansion.exact_fit).

A compiled form is kept by what it is made from (`form`): another robot object read from the same
URDF with the same options (a second `cstab build` in one process, the CLI's commands called from
Python) gets a copy of the form compiled before, not a second compilation. The key is the robot's
content (`fingerprint`: its URDF's sha256, the model as built (`model_key`: inertias, placements,
joint kinds and axes), its joints with their ranges and state bounds, gravity, the payload box) and the compile's arguments; a
fitted robot (friction, identification) and a big one are not kept. Each caller gets its own deep copy: a form
is changed after compiling (its frames, notes) and the kept one must not be.
"""

from __future__ import annotations

import copy
import weakref
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import TypeVar

import numpy as np

T = TypeVar("T")
_ENTRIES: dict[int, dict] = {}
_FORMS: OrderedDict = OrderedDict()
FORMS_KEPT = 16  # compiled forms a process keeps; 0 keeps none
KEPT_JOINTS = 12  # of robots of at most this many joints (an arm's forms take a few MB; a humanoid's far more)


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


def model_key(model) -> tuple:
    """A Pinocchio model's dynamics as a key: its bodies' inertias, its joints' placements, kinds and
    axes (a URDF joint's axis is in its joint model, not in its placement) and names."""
    inertias = np.concatenate([np.asarray(model.inertias[i].toDynamicParameters(), dtype=float)
                               for i in range(model.njoints)])
    placements = np.concatenate([np.asarray(model.jointPlacements[i].homogeneous, dtype=float).ravel()
                                 for i in range(model.njoints)])
    axes = tuple((j.shortname(), tuple(np.asarray(getattr(j.extract(), "axis", ()), dtype=float).tolist()))
                 for j in model.joints)
    return inertias.tobytes(), placements.tobytes(), axes, tuple(model.names)


def fingerprint(robot) -> tuple | None:
    """What a robot's forms are made from, as a key (None: not kept, a fitted robot or one of more
    than KEPT_JOINTS joints): two robot objects with the same fingerprint give the same forms byte
    for byte."""
    if robot.friction is not None or robot.identified is not None or robot.dof > KEPT_JOINTS:
        return None
    spec = robot.payload
    payload = None if spec is None else (spec.frame, spec.joint, np.asarray(spec.rotation, dtype=float).tobytes(),
                                         np.asarray(spec.translation, dtype=float).tobytes(), spec.max_mass,
                                         spec.radius)
    return (robot.name, robot.source, robot.sha256, tuple(sorted(robot.parameters.items())),
            tuple(sorted(robot.locked.items())), robot.joints, np.asarray(robot.gravity, dtype=float).tobytes(),
            model_key(robot.model), payload)


def form(robot, key: Hashable, make: Callable[[], T]) -> T:
    """A copy of the form `make()` compiles for `robot` and `key` (the compile's arguments),
    compiled once per process for robots of the same fingerprint (the last FORMS_KEPT kept)."""
    print_ = fingerprint(robot) if FORMS_KEPT > 0 else None
    if print_ is None:
        return make()
    full = (print_, key)
    if full not in _FORMS:
        made = make()
        _FORMS[full] = copy.deepcopy(made)
        while len(_FORMS) > FORMS_KEPT:
            _FORMS.popitem(last=False)
        return made
    _FORMS.move_to_end(full)
    return copy.deepcopy(_FORMS[full])

"""The one exception family of cstab: every error a user can cause is a CstabError.

The library raises domain errors (what is wrong: a target, a model, a data file, a real type),
each naming the quantity and the value; cstab/cli/ maps them to the options they came from and
to exit codes. A quantity is named as the library's API names it (`max_error`, `lock`, `ranges`),
and the message words it as its option by one spelling rule (`max_error` -> `--max-error`); the
command line words it as the option it came from (`ranges` -> `--range`): the message is the
quantity followed by `detail`. OptionError is the command line's own, raised in cli/ only.
"""

from __future__ import annotations

from collections.abc import Callable


class CstabError(Exception):
    """Base class: a problem with the user's input, described in one line with its fix. With a
    `quantity` (the API's name of the value at fault) the message is quantity + `detail`, and
    `value` is what was given; `option` names the option that is the remedy, where one is."""

    def __init__(self, detail: str = "", quantity: str | None = None, value=None, option: str | None = None):
        self.detail, self.quantity, self.value, self.option = detail, quantity, value, option
        super().__init__(detail if quantity is None else f"{spelled(quantity)}{detail}")

    def worded(self, name_of: Callable[[str], str]) -> str:
        """The message with its quantity named by `name_of` (cli/: the option it came from)."""
        return str(self) if self.quantity is None else f"{name_of(self.quantity)}{self.detail}"


def spelled(quantity: str) -> str:
    """The one spelling rule between an API name and its option: `max_error` <-> `--max-error`."""
    return "--" + quantity.replace("_", "-")


def quantity_of(option: str) -> str:
    """`--max-velocity` -> `max_velocity`: the quantity of an option's value (spelled's inverse)."""
    return option.removeprefix("--").replace("-", "_")


class RobotError(CstabError):
    """The robot argument or its URDF cannot be turned into a supported model."""


class InputError(CstabError):
    """A value given to the library is outside its domain: a number, a name, a shape, a choice."""


class TargetError(InputError):
    """An error target or budget (max_error, tolerance) that is not a number, negative or above 100%."""


class ModelError(CstabError):
    """The robot's dynamics do not allow what was asked (no low-degree expansion, too many joints for one)."""


class IndefiniteMassMatrix(ModelError):
    """A form's mass matrix is not positive definite somewhere, even with every inertia term kept."""


class UnmetTarget(CstabError):
    """A form cannot be compiled within its target: its derived bound, its size (budget) or its
    resolution misses; another form, or a larger target, may not."""


class OutmatchedError(UnmetTarget):
    """A candidate form that provably needs more operations than one already compiled."""


class TooLargeError(CstabError):
    """The table would need more memory than allowed (max_memory)."""


class UnsupportedReal(CstabError):
    """A form or part cannot be emitted or evaluated in the real type asked for (fixed32's limits)."""


class DataError(CstabError):
    """A data file (states, a trajectory, a motion log) cannot be read or does not fit the robot."""


class MissingDependency(CstabError):
    """An optional package (matplotlib for plots) is not installed."""


class RefutedBound(CstabError):
    """The build's own check against Pinocchio found an error above a derived bound: a bug in
    cstab, which a fallback (less pruning) may still build around; `detail` says what missed."""

    def __init__(self, detail: str):
        super().__init__(f"internal error: {detail}; please report it")
        self.detail = detail


class IndefiniteAtSample(RefutedBound):
    """The form's mass matrix is not positive definite at a state its build checked (`smallest`:
    the smallest eigenvalue there [kg·m²]); a fallback (less pruning of M) may build around it."""

    def __init__(self, detail: str, smallest: float):
        super().__init__(detail)
        self.smallest = smallest


class OptionError(CstabError):
    """A command-line option has a bad value or contradicts another (raised in cstab/cli/ only)."""


class TableError(CstabError):
    """A table file is missing, corrupt, of another kind or of a newer schema."""


class OutputError(CstabError):
    """An output file cannot be written where it was asked for."""


class PartError(InputError):
    """A part (forms/parts.py) asked of a header or form that does not compute it. Its quantity is
    `parts` (build --parts; cli/ words it as the option it came from, eval --quantity's too)."""

    def __init__(self, detail: str = "", quantity: str | None = "parts", value=None, option: str | None = None):
        super().__init__(detail, quantity, value, option)


class UnknownPart(PartError):
    """A part name (--parts, eval --quantity, form.part) that no registered part has."""


class GainsError(CstabError):
    """A feedback-gain table (cstab gains) cannot be built as asked: weights, limits, resolution."""


class UnstableGains(GainsError):
    """The closed loop A − B K_table(q) has an eigenvalue with a real part at or above zero at a
    state the build checked: the table is refused."""

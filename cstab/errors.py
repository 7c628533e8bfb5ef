"""The one exception family of cstab: every error a user can cause is a CstabError."""

from __future__ import annotations


class CstabError(Exception):
    """Base class: a problem with the user's input, described in one line with its fix."""


class RobotError(CstabError):
    """The robot argument or its URDF cannot be turned into a supported model."""


class RefutedBound(CstabError):
    """The build's own check against Pinocchio found an error above a derived bound: a bug in
    cstab, which a fallback (less pruning) may still build around; `detail` says what missed."""

    def __init__(self, detail: str):
        super().__init__(f"internal error: {detail}; please report it")
        self.detail = detail


class IndefiniteMassMatrix(RefutedBound):
    """The form's mass matrix is not positive definite at a state its build checked (`smallest`:
    the smallest eigenvalue there [kg·m²]); a fallback (less pruning of M) may build around it."""

    def __init__(self, detail: str, smallest: float):
        super().__init__(detail)
        self.smallest = smallest


class OptionError(CstabError):
    """A command-line option or API argument has a bad value."""


class OutmatchedError(OptionError):
    """A candidate form that provably needs more operations than one already compiled."""


class TooLargeError(OptionError):
    """The table would need more memory than allowed (--max-memory)."""


class TableError(CstabError):
    """A table file is missing, corrupt, of another kind or of a newer schema."""


class OutputError(CstabError):
    """An output file cannot be written where it was asked for."""


class PartError(CstabError):
    """A part (forms/parts.py) asked of a header or form that does not compute it."""


class UnknownPart(PartError):
    """A part name (--parts, eval --quantity, form.part) that no registered part has."""

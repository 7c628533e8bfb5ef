"""Where a long computation is: named stages, their progress and their wall time.

The library marks its long stages (`with stage("joint effects", robot.dof): ... say_done(j, n)`)
and says nothing by default; a caller that wants to show them (the command line: a status line
on a terminal, each stage's time with -v) installs a reporter with `reporting`. Times are
measured wall-clock seconds, never part of a result.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager


class Reporter:
    """What a caller does with the stages: nothing, unless a subclass says otherwise."""

    def begin(self, path: tuple[str, ...], total: int | None) -> None:
        """Stage `path` (its label last, the enclosing stages' before it) starts: `total` steps, or None."""

    def advance(self, path: tuple[str, ...], done: int, total: int) -> None:
        """Stage `path` has done `done` of `total` steps."""

    def end(self, path: tuple[str, ...], seconds: float) -> None:
        """Stage `path` ended after `seconds` [s] (wall clock)."""


_reporter = Reporter()
_open: list[str] = []


@contextmanager
def reporting(reporter: Reporter) -> Iterator[Reporter]:
    """Send the stages run inside to `reporter`."""
    global _reporter
    before, _reporter = _reporter, reporter
    try:
        yield reporter
    finally:
        _reporter = before


@contextmanager
def stage(label: str, total: int | None = None) -> Iterator[None]:
    """A named stage of `total` steps (None: not counted), reported as it begins and ends."""
    _open.append(label)
    path = tuple(_open)
    start = time.perf_counter()
    _reporter.begin(path, total)
    try:
        yield
    finally:
        _open.pop()
        _reporter.end(path, time.perf_counter() - start)


def say_done(done: int, total: int) -> None:
    """The innermost open stage has done `done` of `total` steps."""
    if _open:
        _reporter.advance(tuple(_open), done, total)

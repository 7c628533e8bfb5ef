"""What every subcommand shares at run time: the stderr context, -v/-q, one-line errors, JSON output.

Library errors (CstabError) become click errors here, at the command-line boundary only.
"""

from __future__ import annotations

import functools
import json
import math
import sys

import click

from ..errors import CstabError, spelled
from ..reduce.stages import Reporter


class Context:
    """Options every subcommand shares: how much to say on stderr."""

    def __init__(self, verbose: int = 0, quiet: bool = False):
        self.verbose = verbose
        self.quiet = quiet

    def info(self, message: str) -> None:
        if not self.quiet:
            click.echo(message, err=True)

    def debug(self, message: str) -> None:
        if self.verbose and not self.quiet:
            click.echo(message, err=True)

    def warn(self, message: str) -> None:
        click.echo(f"warning: {message}", err=True)

    def progress(self, label: str, total: int | None = None):
        """(update(done, total), close()): a progress bar on stderr, drawn only on a terminal and
        when not quiet; it is created at the first update, when the total is known (a later
        update may raise the total)."""
        if self.quiet or not sys.stderr.isatty():
            return None, lambda: None
        state: dict = {"bar": None, "done": 0}

        def update(done: int, total_now: int) -> None:
            if state["bar"] is None:
                state["bar"] = click.progressbar(length=max(1, total_now or total or 1), label=label,
                                                 file=sys.stderr)
                state["bar"].__enter__()
            elif total_now and total_now != state["bar"].length:  # the work grew (a table refined)
                state["bar"].length = total_now
            state["bar"].update(done - state["done"])
            state["done"] = done

        def close() -> None:
            if state["bar"] is not None:
                state["bar"].__exit__(None, None, None)

        return update, close

    def stages(self) -> StageReporter:
        """A reporter of the library's stages (reduce.stages.reporting) for this command."""
        return StageReporter(self)


class StageReporter(Reporter):
    """The library's stages (reduce/stages.py) on stderr: a status line with each stage and its
    progress on a terminal (not with -q), and with -v each stage's wall time as it ends."""

    def __init__(self, ctx: Context):
        self.ctx = ctx
        self.live = not ctx.quiet and sys.stderr.isatty()

    def _status(self, text: str) -> None:
        if self.live:
            click.echo(f"\r{text[:150]}\033[K", nl=False, err=True)

    def begin(self, path: tuple[str, ...], total: int | None) -> None:
        self._status(f"{path[-1]} ...")

    def advance(self, path: tuple[str, ...], done: int, total: int) -> None:
        self._status(f"{path[-1]}: {done}/{total}")

    def end(self, path: tuple[str, ...], seconds: float) -> None:
        self._status("")
        if self.live:
            click.echo("\r", nl=False, err=True)
        self.ctx.debug(f"{'  ' * (len(path) - 1)}{path[-1]}: {seconds:.2f} s")
        if len(path) > 1:
            self._status(f"{path[-2]} ...")


def option_of(quantity: str) -> str:
    """The option of the running command that a library quantity came from (`ranges` -> `--range`,
    `max_error` -> `--max-error`), else the quantity by the one spelling rule (errors.spelled)."""
    ctx = click.get_current_context(silent=True)
    for param in ctx.command.params if ctx is not None else ():
        if param.name == quantity and isinstance(param, click.Option):
            return max(param.opts, key=len)
    return spelled(quantity)


def said(exc: CstabError) -> str:
    """A library error as the command line says it: its quantity named as the option it came from."""
    return exc.worded(option_of)


def library_errors(func):
    """Turn CstabError into a one-line click error (exit 1) at this boundary only."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except CstabError as exc:
            raise click.ClickException(said(exc)) from None

    return wrapper


EXACT_INTEGERS = 2**53  # larger integers do not survive a JavaScript (double) JSON reader


def _tidy(value):
    """Floats to 15 significant digits (0.35, not 0.35000000000000003), integers beyond 2^53 as
    floats, recursively; NaN and infinities as null."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return float(value) if abs(value) > EXACT_INTEGERS else value
    if isinstance(value, float):
        return float(f"{value:.15g}") if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _tidy(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_tidy(v) for v in value]
    return value


def to_json(data) -> str:
    """The JSON cstab prints for people and programs (report, simulate, inspect, build --summary json)."""
    return json.dumps(_tidy(data), indent=2)

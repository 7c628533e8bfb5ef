"""What every subcommand shares: the stderr context, verbosity, one-line errors, robot and table options.

The group (cli.py) imports the command modules, and they import this module, never the group.
"""

from __future__ import annotations

import functools
import json
import math
import sys

import click

from .errors import CstabError


class Context:
    """Options every subcommand shares: how much to say on stderr."""

    def __init__(self, verbose: int, quiet: bool):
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
        when not quiet; it is created at the first update, when the total is known."""
        if self.quiet or not sys.stderr.isatty():
            return None, lambda: None
        state: dict = {"bar": None, "done": 0}

        def update(done: int, total_now: int) -> None:
            if state["bar"] is None:
                state["bar"] = click.progressbar(length=max(1, total_now or total or 1), label=label,
                                                 file=sys.stderr)
                state["bar"].__enter__()
            state["bar"].update(done - state["done"])
            state["done"] = done

        def close() -> None:
            if state["bar"] is not None:
                state["bar"].__exit__(None, None, None)

        return update, close


def verbosity_options(func):
    """-v/-q, accepted after the subcommand as well as before it."""

    def set_verbose(ctx: click.Context, _param, value: int) -> None:
        if value:
            ctx.find_object(Context).verbose += value

    def set_quiet(ctx: click.Context, _param, value: bool) -> None:
        if value:
            ctx.find_object(Context).quiet = True

    func = click.option("-q", "--quiet", is_flag=True, expose_value=False, callback=set_quiet,
                        help="Say nothing on stderr but errors and warnings.")(func)
    return click.option("-v", "--verbose", count=True, expose_value=False, callback=set_verbose,
                        help="Say more on stderr (timings, effects).")(func)


def library_errors(func):
    """Turn CstabError into a one-line click error (exit 1) at this boundary only."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except CstabError as exc:
            raise click.ClickException(str(exc)) from None

    return wrapper


def _complete_robot(ctx, param, incomplete):
    from .robots import complete_robot

    return complete_robot(ctx, param, incomplete)


def robot_options(func):
    """Options that choose and shape the robot, shared by build and report."""
    decorators = [
        click.argument("robot", shell_complete=_complete_robot),
        click.option("--param", "params", multiple=True, metavar="NAME=VALUE",
                     help="Parameter of a built-in model, e.g. m2=1.5 (see `cstab robots`)."),
        click.option("--lock", multiple=True, metavar="JOINT=VALUE",
                     help="Fix a joint at VALUE [rad or m], removing it from the model."),
        click.option("--range", "ranges", multiple=True, metavar="JOINT=LO:HI",
                     help="Range of JOINT [rad or m] for tables and error bounds, instead of its URDF limits."),
        click.option("--max-velocity", multiple=True, metavar="[JOINT=]V",
                     help="Velocity bound [rad/s or m/s] for error bounds; default: URDF limits."),
        click.option("--max-acceleration", multiple=True, metavar="[JOINT=]A",
                     help="Acceleration bound [rad/s² or m/s²]; default 10."),
    ]
    for decorator in reversed(decorators):
        func = decorator(func)
    return func


# Options that more than one command takes: each declared once here, its default from one place.
def tolerance_option(what: str = "Per-joint budget for dropped joints and coefficients"):
    from .build import DEFAULT_TOLERANCE

    return click.option("--tolerance", default=DEFAULT_TOLERANCE, show_default=True, metavar="T",
                        help=f"{what}: N·m (or N), or a percentage of each joint's effort limit (or of the "
                             "torque it needs, where smaller).")


def max_memory_option(what: str = "Refuse builds that need more memory than this"):
    from .build import DEFAULT_MAX_MEMORY

    return click.option("--max-memory", default=f"{DEFAULT_MAX_MEMORY / 2**30:g}GiB", show_default=True, metavar="SIZE",
                        help=f"{what} (e.g. 512MiB, 16GiB).")


def max_error_option(what: str, default: str | None):
    return click.option("--max-error", default=default, show_default=default is not None, metavar="E",
                        help=f"{what}: N·m (or N) per joint, or a percentage (e.g. 1%) of each joint's effort "
                             "limit, or of the torque it needs where smaller.")


def real_option(what: str):
    return click.option("--real", type=click.Choice(["float", "double"]), default="float", show_default=True,
                        help=what)


def force_option(what: str):
    return click.option("--force", is_flag=True, help=what)


DEFAULT_MAX_ERROR = "1%"  # of report and simulate, whose forms need a target


def table_options(func):
    """Options of the table engine, shared by build and report."""
    decorators = [
        click.option("--resolution", multiple=True, metavar="[JOINT=]M",
                     help="Sections per joint (the memo's m), default 16; repeat as JOINT=M per joint."),
        tolerance_option(),
        max_memory_option(),
        click.option("--threads", type=click.IntRange(min=1), default=None,
                     help="Threads for Pinocchio's parallel RNEA; default: all cores."),
    ]
    for decorator in reversed(decorators):
        func = decorator(func)
    return func


def parse_size(text: str, option: str) -> int:
    """'256KiB', '1.5GiB', '1000' -> bytes."""
    from .errors import OptionError

    units = {"": 1, "b": 1, "k": 1000, "kb": 1000, "kib": 1024, "m": 1000**2, "mb": 1000**2,
             "mib": 1024**2, "g": 1000**3, "gb": 1000**3, "gib": 1024**3, "tib": 1024**4}
    raw = text.strip().lower().replace(" ", "")
    number = raw.rstrip("abgikmt")
    suffix = raw[len(number):]
    try:
        value = float(number)
    except ValueError:
        value = -1.0
    if suffix not in units or value <= 0:
        raise OptionError(f"{option} {text!r}: give a size such as 512MiB or 2GiB")
    return int(value * units[suffix])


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

"""`cstab report`: figure 7 of the memo measured on a robot, and a recommendation."""

from __future__ import annotations

import click

from ..errors import OptionError, TargetError
from ..reduce.target import Target
from .context import library_errors, to_json
from .options import (
    DEFAULT_MAX_ERROR,
    DEFAULT_REPORT_RESOLUTION,
    RobotSpec,
    format_option,
    given,
    max_error_option,
    max_memory_option,
    parse_size,
    plot_options,
    real_option,
    resolution_option,
    robot_options,
    seed_option,
    tolerance_option,
    verbosity_options,
)


@click.command(short_help="Figure 7 measured on ROBOT, and a recommendation.")
@robot_options
@resolution_option(f"Sections per joint for a single resolution (default {DEFAULT_REPORT_RESOLUTION}: seconds on a "
                   "laptop; larger M on request); JOINT=M overrides one joint.")
@click.option("--sweep", default=None, metavar="M1,M2,...",
              help="Several resolutions, e.g. 4,8,16,32 (instead of --resolution M).")
@click.option("--error-sweep", default=None, metavar="E1,E2,...",
              help="Instead of figure 7: what each --max-error buys, e.g. 0,0.1%,1%,5%,10%: operations per call, "
                   "certified and measured error of the computed form and the plan per target (--plot draws them).")
@click.option("--samples", type=click.IntRange(min=1), default=1000, show_default=True,
              help="Seeded random states at which every method's error is measured.")
@seed_option("Seed of the random states.")
@real_option("Number type for the storage and operation columns.", ("float", "double"))
@tolerance_option("Reduction budget of the configuration-space table (as for build)")
@max_error_option("Target of cstab's plan and computed form (as for build --max-error)", DEFAULT_MAX_ERROR)
@max_memory_option("Configuration-space tables needing more are not built but evaluated lazily")
@click.option("--target", type=click.Choice(["cortex-m4f", "none"]), default="cortex-m4f", show_default=True,
              help="Run the forms' headers on an emulated Cortex-M4F (where arm-none-eabi-gcc and qemu are "
                   "installed; skipped with the reason if it fails or takes over 2 minutes a form), or none.")
@format_option(("text", "markdown", "csv", "json"))
@plot_options("Also draw storage against error")
@verbosity_options
@click.pass_obj
@library_errors
def report(ctx, robot: RobotSpec, resolution, sweep, error_sweep, samples, seed, real, tolerance, max_error, max_memory,
           target, fmt, plot, force) -> None:
    """Figure 7 of the memo, measured on ROBOT: storage, operations and error of the four methods.

    Full table look-up (over q, qd, qdd), state space (over q, qd), configuration space
    (cstab's table over q) and full calculation (cstab's exact computed RNEA), and two more
    columns: the plan and the pruned computed form that `build --max-error` compiles; then
    the parts of the dynamics per form, and a recommendation. Errors are measured against
    RNEA at --samples seeded states; tables too large to build are evaluated lazily, only
    where the samples need them.

    \b
    Examples:
      cstab report rod3
      cstab report ur5 --sweep 4,8,16 --plot ur5.png
      cstab report ur5 --format json > ur5.json
      cstab report ur5 --error-sweep 0,0.1%,1%,5%,10% --plot ur5_sweep.png
    """
    from ..analysis.report import measure as engine
    from ..analysis.report import render

    if sweep and resolution:
        raise OptionError("give either --sweep or --resolution, not both")
    if error_sweep is not None:
        clash = [f"--{name.replace('_', '-')}" for name in ("sweep", "resolution", "max_error", "target", "tolerance",
                                                             "max_memory") if given(name)]
        if clash:
            raise OptionError(f"--error-sweep compiles the computed form and the plan per target; {', '.join(clash)} "
                              "belong to figure 7's report")
        _error_sweep(ctx, robot, error_sweep, samples, seed, real, fmt, plot, force)
        return
    plain, overrides = [], []
    for item in resolution:
        (overrides if "=" in item else plain).append(item)
    try:
        resolutions = [int(x) for x in sweep.split(",")] if sweep else [int(x) for x in plain] or [DEFAULT_REPORT_RESOLUTION]
    except ValueError:
        raise OptionError(f"--sweep {sweep!r}: give whole numbers separated by commas, e.g. 4,8,16") from None
    if plot is not None:
        from ..files.output import check_figure

        check_figure(plot, force)
    bot = robot.load(ctx)
    steps = 2 * len(resolutions) + 1
    progress, close = _counted(ctx, f"report {bot.name}", steps)

    try:
        data = engine.report(bot, resolutions, samples, seed, real, tolerance, overrides, progress=progress,
                             max_error=max_error, max_memory=parse_size(max_memory, "--max-memory"), target=target)
    finally:
        close()
    _print(ctx, data, render, fmt, plot, force)


def parse_targets(text: str) -> list[Target]:
    """--error-sweep '0,0.1%,1%' -> its targets (reduce/target.py), each read as --max-error is."""
    items = [x.strip() for x in text.split(",") if x.strip()]
    if not items:
        raise OptionError(f"--error-sweep {text!r}: give targets separated by commas, e.g. 0,0.1%,1%,5%")
    try:
        return [Target.parse(x, "error_sweep") for x in items]
    except TargetError as exc:
        raise OptionError(exc.worded(lambda _: "--error-sweep")) from None


def _error_sweep(ctx, robot: RobotSpec, targets: str, samples: int, seed: int, real: str, fmt: str, plot, force) -> None:
    """report --error-sweep: the table (or JSON, CSV) of analysis/report/sweep.py, and its plot."""
    from ..analysis.report import sweep as engine

    items = parse_targets(targets)
    if plot is not None:
        from ..files.output import check_figure

        check_figure(plot, force)
    bot = robot.load(ctx)
    steps = 2 * len(items)
    progress, close = _counted(ctx, f"error sweep {bot.name}", steps)

    try:
        data = engine.sweep(bot, items, samples, seed, real, progress)
    finally:
        close()
    _print(ctx, data, engine, fmt, plot, force)


def _print(ctx, data: dict, render, fmt: str, plot, force: bool) -> None:
    """The plot (where asked) and the report on stdout, by `render`'s plot, text and csv_text."""
    if plot is not None:
        from ..files.output import write_figure

        write_figure(plot, force, lambda file: render.plot(data, file))
        ctx.info(f"wrote {plot}")
    if fmt == "json":
        click.echo(to_json(data))
    elif fmt == "csv":
        click.echo(render.csv_text(data), nl=False)
    else:
        click.echo(render.text(data, markdown=fmt == "markdown"))


def _counted(ctx, label: str, steps: int):
    """(progress(message), close()): a progress bar of `steps` steps, each message said with -v."""
    update, close = ctx.progress(label, steps)
    state = {"done": 0}

    def progress(message: str) -> None:
        state["done"] += 1
        ctx.debug(message)
        if update:
            update(state["done"], steps)

    return progress, close

"""The analysis subcommands (report, simulate): parse options, call the library, print."""

from __future__ import annotations

from pathlib import Path

import click

from .cli_options import (DEFAULT_MAX_ERROR, force_option, library_errors, max_error_option, max_memory_option,
                          parse_size, real_option, robot_options, to_json, tolerance_option, verbosity_options)
from .errors import OptionError


def plot_options(what: str):
    """--plot FILE and --force, for the commands that can draw a figure."""

    def decorate(func):
        func = force_option("Overwrite an existing --plot file.")(func)
        return click.option("--plot", type=click.Path(dir_okay=False, path_type=Path), default=None,
                            help=f"{what}: a .png, .svg or .pdf file.")(func)

    return decorate


@click.command(short_help="Figure 7 measured on ROBOT, and a recommendation.")
@robot_options
@click.option("--resolution", "resolution", multiple=True, metavar="[JOINT=]M",
              help="Sections per joint for a single resolution (default 16); JOINT=M overrides one joint.")
@click.option("--sweep", default=None, metavar="M1,M2,...",
              help="Several resolutions, e.g. 4,8,16,32 (instead of --resolution M).")
@click.option("--samples", type=click.IntRange(min=1), default=1000, show_default=True,
              help="Seeded random states at which every method's error is measured.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the random states.")
@real_option("Number type for the storage and operation columns.")
@tolerance_option("Reduction budget of the configuration-space table (as for build)")
@max_error_option("Target of cstab's plan and computed form (as for build --max-error)", DEFAULT_MAX_ERROR)
@max_memory_option("Configuration-space tables needing more are not built but evaluated lazily")
@click.option("--format", "fmt", type=click.Choice(["text", "markdown", "csv", "json"]), default="text",
              show_default=True)
@plot_options("Also draw storage against error")
@verbosity_options
@click.pass_obj
@library_errors
def report(ctx, robot, params, lock, ranges, max_velocity, max_acceleration, resolution, sweep, samples, seed,
           real, tolerance, max_error, max_memory, fmt, plot, force) -> None:
    """Figure 7 of the memo, measured on ROBOT: storage, operations and error of the four methods.

    Full table look-up (over q, qd, qdd), state space (over q, qd), configuration space
    (cstab's table over q) and full calculation (Pinocchio's RNEA), and a fifth column:
    configuration_space_optimized, the plan `build --max-error` compiles. Errors are measured
    against RNEA at --samples seeded states; tables too large to build are evaluated
    lazily, only where the samples need them.

    \b
    Examples:
      cstab report rod3
      cstab report ur5 --sweep 4,8,16 --plot ur5.png
      cstab report ur5 --format json > ur5.json
    """
    from . import report as engine
    from . import report_format
    from .robots import load_robot

    if sweep and resolution:
        raise OptionError("give either --sweep or --resolution, not both")
    plain, overrides = [], []
    for item in resolution:
        (overrides if "=" in item else plain).append(item)
    try:
        resolutions = [int(x) for x in sweep.split(",")] if sweep else [int(x) for x in plain] or [16]
    except ValueError:
        raise OptionError(f"--sweep {sweep!r}: give whole numbers separated by commas, e.g. 4,8,16") from None
    if plot is not None:
        from .output import check_figure

        check_figure(plot, force)
    bot = load_robot(robot, params, lock, ranges, max_velocity, max_acceleration)
    for message in bot.warnings:
        ctx.warn(message)
    steps = 2 * len(resolutions) + 1
    update, close = ctx.progress(f"report {bot.name}", steps)
    state = {"done": 0}

    def progress(message: str) -> None:
        state["done"] += 1
        ctx.debug(message)
        if update:
            update(state["done"], steps)

    try:
        data = engine.report(bot, resolutions, samples, seed, real, tolerance, overrides, progress=progress,
                             max_error=max_error, max_memory=parse_size(max_memory, "--max-memory"))
    finally:
        close()
    if plot is not None:
        from .output import write_figure

        write_figure(plot, force, lambda file: report_format.plot(data, file))
        ctx.info(f"wrote {plot}")
    if fmt == "json":
        click.echo(to_json(data))
    elif fmt == "csv":
        click.echo(report_format.csv_text(data), nl=False)
    else:
        click.echo(report_format.text(data, markdown=fmt == "markdown"))


@click.command(short_help="Closed-loop tracking with a table as inverse system.")
@robot_options
@click.option("--table", "table_path", type=click.Path(path_type=Path), default=None,
              help="Table, plan or computed form to use as the inverse system; default: the form "
                   "`build --max-error` chooses.")
@max_error_option("Target of the form compiled when no --table is given", DEFAULT_MAX_ERROR)
@click.option("--trajectory", type=click.Path(path_type=Path), default=None,
              help="CSV of desired q(t): rows t, q1..qn [, qd1..qdn, qdd1..qddn] (no header); "
                   "default: minimum-jerk moves of every joint out and back.")
@click.option("--speed", type=float, default=1.0, show_default=True,
              help="Speed factor of the built-in moves (2 = twice as fast).")
@click.option("--dt", type=float, default=1e-3, show_default=True, help="Control period [s].")
@click.option("--substeps", type=click.IntRange(1, 100), default=4, show_default=True,
              help="RK4 integration steps per control period.")
@click.option("--omega", type=float, default=20.0, show_default=True,
              help="Closed-loop bandwidth [rad/s]: pd servo frequency and the inverse controllers' double pole.")
@click.option("--payload", type=float, default=0.0, show_default=True, help="Unmodelled mass on the last link [kg].")
@click.option("--viscous", type=float, default=0.0, show_default=True, help="Unmodelled viscous friction [N·m·s/rad].")
@click.option("--coulomb", type=float, default=0.0, show_default=True, help="Unmodelled Coulomb friction [N·m].")
@click.option("--controllers", default=",".join(["pd", "feedforward", "inverse", "exact"]), show_default=True,
              help="Comma-separated subset of pd, feedforward, inverse, exact.")
@click.option("--format", "fmt", type=click.Choice(["text", "json", "csv"]), default="text", show_default=True)
@plot_options("Desired vs actual positions per joint and controller")
@verbosity_options
@click.pass_obj
@library_errors
def simulate(ctx, robot, params, lock, ranges, max_velocity, max_acceleration, table_path, max_error, trajectory,
             speed, dt, substeps, omega, payload, viscous, coulomb, controllers, fmt, plot, force) -> None:
    """Closed-loop tracking with the table as inverse system (memo figures 4, 9, 10).

    Pinocchio's forward dynamics (aba) plays the arm. On the same trajectory it runs pd
    (figure 4: independent servos, gains from the inertia at a nominal pose), feedforward
    (figure 9: table torque plus small PD), inverse (figure 10: errors fed into the table
    inverse, fixed gains with a double pole at -omega) and exact (figure 10 with rnea).
    --payload and friction make the arm differ from the model, so feedback has work to do.

    \b
    Examples:
      cstab simulate ur5
      cstab simulate ur5 --speed 2 --payload 1 --plot ur5_tracking.png
      cstab simulate ur5 --table ur5.h5 --format json
    """
    from . import simulate as sim
    from . import simulate_report as rep
    from .robots import load_robot

    chosen = [c.strip() for c in controllers.split(",") if c.strip()]
    for c in chosen:
        if c not in sim.CONTROLLERS:
            raise OptionError(f"--controllers: {c!r} is not one of {', '.join(sim.CONTROLLERS)}")
    if not (dt > 0 and omega > 0):
        raise OptionError("--dt and --omega must be positive")
    if plot is not None:
        from .output import check_figure

        check_figure(plot, force)
    bot = load_robot(robot, params, lock, ranges, max_velocity, max_acceleration)
    for message in bot.warnings:
        ctx.warn(message)
    if table_path is not None:
        from .hdf5 import read

        table = read(table_path)
    else:
        from .choose import choose

        table, _ = choose(bot, max_error, None)
        ctx.info(f"no --table: using the {table.kind} form chosen for --max-error {max_error}")
    traj = sim.from_csv(trajectory, bot, dt) if trajectory else sim.point_to_point(bot, speed, dt)
    plant = sim.make_plant(bot, payload, viscous, coulomb)
    update, close = ctx.progress(f"simulating {bot.name}", len(chosen))
    try:
        results = rep.run_all(bot, table, traj, plant, chosen, progress=update, omega=omega, substeps=substeps)
    finally:
        close()
    setup = {"robot": bot.name, "table": str(table_path) if table_path else f"{table.kind} --max-error {max_error}",
             "trajectory": str(trajectory) if trajectory else f"point-to-point, speed {speed:g}",
             "duration": float(traj.t[-1] - traj.t[0]), "dt": dt, "substeps": substeps, "omega": omega,
             "payload": payload, "viscous": viscous, "coulomb": coulomb, "joints": bot.joint_names}
    if plot is not None:
        from .output import write_figure

        write_figure(plot, force, lambda file: rep.plot(results, bot, traj, file))
        ctx.info(f"wrote {plot}")
    if fmt == "json":
        click.echo(to_json({"setup": setup} | rep.public(results)))
    elif fmt == "csv":
        click.echo(rep.csv_text(results, bot), nl=False)
    else:
        click.echo(rep.text(results, bot, setup))
    failed = [name for name in ("feedforward", "inverse") if name in results and results[name]["diverged"]]
    if failed:
        raise OptionError(f"the {' and '.join(failed)} controller{'s' if len(failed) > 1 else ''} diverged with "
                          f"{setup['table']} as inverse system (tracking error beyond 10 joint ranges or speed beyond "
                          "100 velocity limits); check the table was built for this robot and its error bound")

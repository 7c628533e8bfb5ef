"""`cstab excite`: an excitation trajectory to record a fit's log on the robot, or that log simulated."""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import OptionError
from .context import library_errors
from .options import (
    RobotSpec,
    force_option,
    given,
    load_option,
    output_option,
    payload_option,
    renamed_option,
    robot_options,
    seed_option,
    verbosity_options,
)


def _friction(ctx, param, value: str | None) -> tuple[float, float]:
    if value is None:
        return 0.0, 0.0
    try:
        viscous, coulomb = (float(x) for x in value.split(","))
    except ValueError:
        raise click.BadParameter(f"{value!r}: give VISCOUS,COULOMB, e.g. 0.5,1.0 [N·m·s/rad, N·m]") from None
    return viscous, coulomb


@click.command(short_help="An excitation trajectory for ROBOT (or its motion log, simulated).")
@robot_options
@output_option("The CSV to write ('-': stdout).", required=True)
@click.option("--seconds", type=float, default=12.0, show_default=True, help="Duration [s].")
@click.option("--rate", type=float, default=500.0, show_default=True, help="Samples per second [Hz].")
@seed_option("Seed of the amplitudes and phases.")
@click.option("--harmonics", type=int, default=5, show_default=True, help="Sinusoids per joint.")
@click.option("--simulate", is_flag=True,
              help="Write the motion log the robot's model would record along the trajectory (t, q, qd, qdd, "
                   "tau), for `cstab fit --data`.")
@click.option("--noise", type=float, default=0.01, show_default=True,
              help="With --simulate: Gaussian torque noise, a share of each joint's RMS torque.")
@click.option("--friction", default=None, callback=_friction, metavar="VISCOUS,COULOMB",
              help="With --simulate: friction added on every joint [N·m·s/rad, N·m].")
@load_option("With --simulate: the robot carries this load on --payload LINK: mass [kg], com [m] in LINK's "
             "frame, optionally the inertia about the com [kg·m²] (a log for `cstab fit --payload LINK`).")
@payload_option("With --load: the link or frame the load rides on; default: the last joint's own frame.")
@renamed_option("--payload-frame", "--payload-frame is now --payload: give --payload {value} --load MASS,CX,CY,CZ")
@force_option("Overwrite an existing output file.")
@verbosity_options
@click.pass_obj
@library_errors
def excite(ctx, robot: RobotSpec, output: Path, seconds, rate, seed, harmonics, simulate, noise, friction, load,
           payload, force) -> None:
    """Write an excitation trajectory for ROBOT: t, q, qd, qdd over time [s, rad or m, /s,
    /s²], a sum of sinusoids per joint within 70% of each joint's range, velocity limit and
    acceleration bound. Play it on the real robot and record t, q, qd and the joint torques:
    that log is what `cstab fit --data` takes (schemas/motion-log.md).

    With --simulate, write that log as ROBOT's own model would record it (its friction, plus
    --friction, and --noise on the torques): a log to try `cstab fit` on, whose answer is
    known. The trajectory also plays in `cstab simulate --trajectory`.

    \b
    Examples:
      cstab excite ur5 -o ur5_traj.csv
      cstab excite ur5 --simulate --noise 0.01 --friction 0.5,1 -o ur5_log.csv
      cstab fit ur5 --data ur5_log.csv --max-error 1% -o ur5_fit.h
      cstab excite ur5 --simulate --load 2,0,0,0.05 --payload tool0 -o carrying.csv
    """
    from ..files.output import check_target, write_text
    from ..fit.excitation import (
        excitation,
        log_text,
        simulated_torques,
        trajectory_text,
        with_friction,
    )

    if not simulate and (given("noise") or given("friction") or load is not None):
        raise OptionError("--noise, --friction and --load shape a simulated log: add --simulate")
    if payload is not None and load is None:
        raise OptionError("--payload places --load: give --load MASS,CX,CY,CZ too")
    if str(output) != "-":
        check_target(output, force)
    bot = robot.load(ctx)
    t, q, qd, qdd = excitation(bot, seconds, rate, seed, harmonics)
    if simulate:
        truth = with_friction(bot, *friction) if any(friction) else bot
        if load is not None:
            from dataclasses import replace

            from ..model.payload import attached, payload_spec

            spec = payload_spec(bot, payload or bot.model.names[bot.model.njoints - 1])
            truth = replace(truth, model=attached(truth, spec, load))
        tau, _ = simulated_torques(truth, q, qd, qdd, noise, seed)
        text = log_text(truth, t, q, qd, qdd, tau, noise, seed)
    else:
        text = trajectory_text(bot, t, q, qd, qdd, seed)
    if str(output) == "-":
        click.echo(text, nl=False)
        return
    write_text(output, text, force)
    what = "simulated log" if simulate else "trajectory"
    ctx.info(f"wrote    {output}: {what} of {bot.name}, {len(t):,} rows over {seconds:g} s")


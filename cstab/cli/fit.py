"""`cstab fit`: identify a robot's parameters and friction from its recorded motion, then compile the
fitted robot as `build` does."""

from __future__ import annotations

from pathlib import Path

import click

from ..fit.motion import DEFAULT_WINDOW
from .build import Destination, emit
from .context import library_errors
from .options import (
    OutputSpec,
    RobotSpec,
    TableSpec,
    compile_options,
    payload_option,
    robot_options,
    verbosity_options,
)


@click.command(short_help="Fit ROBOT to a log of its motion; compile the fitted robot.")
@robot_options
@click.option("--data", "data", required=True, type=click.Path(dir_okay=False, path_type=Path), metavar="LOG.csv",
              help="The recorded motion: columns t, q1..qn, qd1..qdn, tau1..taun and optionally qdd1..qddn [s, "
                   "rad or m, /s, N·m or N, /s²], named by an optional header row (without one: t, q, qd[, qdd], "
                   "tau in order); lines starting with # are comments. `cstab excite --simulate` writes one.")
@click.option("--holdout", type=float, default=0.3, show_default=True,
              help="Share of the log, at its end, held out of the fit to measure its prediction.")
@click.option("--window", type=float, default=DEFAULT_WINDOW, show_default=True, metavar="SECONDS",
              help="Savitzky-Golay window [s] for accelerations when the log has no qdd columns.")
@payload_option("Fit only a payload carried on LINK (a link or frame on the last moving body): its mass, com and "
                "inertia, the rest of ROBOT held as it is (ROBOT may itself be a fitted robot); OUT is ROBOT "
                "carrying it.")
@compile_options
@verbosity_options
@click.pass_obj
@library_errors
def fit(ctx, robot: RobotSpec, data: Path, holdout: float, window: float, payload, table: TableSpec, out: OutputSpec,
        max_error, budget, method) -> None:
    """Identify ROBOT's inertial parameters and joint friction (viscous, Coulomb, offset) from
    a log of its own motion, then compile the fitted robot as `build` does and write it.

    ROBOT (a URDF, a name or a built-in model) is the prior: its structure, and the values
    kept where the data say nothing. Only identifiable combinations are fitted; every body
    stays physically consistent, so the mass matrix stays positive definite. The summary
    gives the residual RMS per joint on the fitted and the held-out data, the prior's and
    plain least squares' on the held-out data, beside the form's certified error. The
    fitted robot's HDF5 file is itself a ROBOT for build, report and simulate.

    \b
    Examples:
      cstab fit panda --lock panda_finger_joint1=0 --lock panda_finger_joint2=0 --data log.csv -o panda_fit.h5
      cstab fit ur5 --data ur5_log.csv --max-error 1% -o ur5_fit.h     # firmware, with friction
      cstab inspect panda_fit.h5
      cstab report panda_fit.h5
      cstab fit ur5 --data carrying.csv --payload tool0 -o ur5_loaded.h5   # the payload only
    """
    from ..fit.identify import fit as identify
    from ..fit.motion import read_log

    fmt = Destination.format_of(out, max_error, method, budget, table.tolerance)
    prior = robot.load(ctx)
    target = Destination.named(out, fmt, prior, stem=f"{prior.name}_fit")
    log = read_log(data, prior, window)
    if payload is not None:
        from ..fit.payload import fit_payload
        from ..model.payload import payload_spec

        spec = payload_spec(prior, payload)
        ctx.info(f"fitting a payload on {payload} of {prior.name} to {data}: {len(log):,} rows; {log.filtering}")
        fitted, _ = fit_payload(prior, spec, log, holdout, prior_spec=robot.prior(), progress=ctx.debug)
    else:
        ctx.info(f"fitting {prior.name} to {data}: {len(log):,} rows; {log.filtering}")
        fitted, _ = identify(prior, log, holdout, prior_spec=robot.prior(), progress=ctx.debug)
        warn_if_another_robot(ctx, prior, fitted.identified.rms)
    emit(ctx, fitted, target, table, max_error, budget, method)


MISMATCH = 20.0  # the prior's held-out residual over the fit's, beyond which the log may be another robot's


def warn_if_another_robot(ctx, prior, rms: dict) -> None:
    """Warn where the prior misses the held-out data by far more than the fit does: a log of
    another robot (or joints in another order) fits too, but the prior says it is not this one."""
    ratio = [p / max(f, 1e-12) for p, f in zip(rms["prior_held_out"], rms["held_out"])]
    worst = max(range(len(ratio)), key=ratio.__getitem__)
    if ratio[worst] > MISMATCH:
        j = prior.joints[worst]
        ctx.warn(f"the prior {prior.name} misses the held-out data by {rms['prior_held_out'][worst]:.3g} RMS on "
                 f"{j.name} where the fit misses by {rms['held_out'][worst]:.3g} ({ratio[worst]:.0f}x): the log may be "
                 "of another robot, or its joints in another order")

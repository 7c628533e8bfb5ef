"""`cstab simulate`: closed-loop tracking with a form as the inverse system (memo figures 4, 9, 10)."""

from __future__ import annotations

import math
from pathlib import Path

import click

from ..errors import OptionError
from .context import library_errors, to_json
from .options import (
    DEFAULT_MAX_ERROR,
    MotionSpec,
    PlantSpec,
    RobotSpec,
    format_option,
    frame_option,
    gains_file_option,
    given,
    max_error_option,
    motion_options,
    plant_form_option,
    plant_options,
    plot_options,
    renamed_option,
    robot_options,
    verbosity_options,
)

STABLE_OMEGA_DT = 0.5  # a sampled PD double pole at -omega is stable for omega * dt < 1; half that, kept
HALVINGS = 10  # without --dt and with --gains: the default period halved up to this many times (1 ms -> ~1 us)


@click.command(short_help="Closed-loop tracking with a table as inverse system.")
@robot_options
@click.option("--table", "table_path", type=click.Path(path_type=Path), default=None,
              help="Table, plan or computed form to use as the inverse system; default: the form "
                   "`build --max-error` chooses.")
@max_error_option("Target of the form compiled when no --table is given", DEFAULT_MAX_ERROR)
@motion_options
@plant_options
@click.option("--controllers", default=",".join(["pd", "feedforward", "inverse", "exact"]), show_default=True,
              help="Comma-separated subset of pd, feedforward, inverse, exact, cartesian, cartesian-exact, and with "
                   "--gains lqr, scheduled (--gains alone adds both). cartesian: Cartesian impedance on a circle of "
                   "5 cm at the form's first frame (its pose, Jacobian, J̇ q̇ and torque); cartesian-exact: the same "
                   "from Pinocchio.")
@gains_file_option("A table from `cstab gains`: adds lqr (figure 9: the form's feedforward plus the constant LQR gain "
                   "of the nominal pose) and scheduled (the same feedforward plus K(q) looked up in the table).")
@click.option("--load-known", is_flag=True,
              help="Run the model-based controllers again with their inverse system knowing the --load "
                   "(figure 10 with a known load: the form's torque_loaded, built with --payload on the last joint; "
                   "rnea with the load for exact), and print both cases.")
@renamed_option("--payload-known", "--payload-known is now --load-known (the load's mass is --load MASS)", flag=True)
@frame_option("With --controllers cartesian(-exact): the frame (or link) whose origin tracks the circle, one the "
              "--table carries; default: the form's first frame (built here: the tip).")
@plant_form_option("A form (HDF5, from `cstab build`) whose forward dynamics plays the arm instead of Pinocchio's "
                   "aba: each controller runs on both plants, side by side (<controller>@plant), with how far the "
                   "form's motion strays from Pinocchio's (its M, c and g factorised, forms/inverse.py).")
@format_option(("text", "json", "csv"))
@plot_options("Tracking error (actual - desired position) per joint and controller, against time")
@verbosity_options
@click.pass_obj
@library_errors
def simulate(ctx, robot: RobotSpec, table_path, max_error, motion: MotionSpec, plant: PlantSpec, controllers,
             gains_path, load_known, frames, plant_path, fmt, plot, force) -> None:
    """Closed-loop tracking with the table as inverse system (memo figures 4, 9, 10).

    Pinocchio's forward dynamics (aba) plays the arm. On the same trajectory it runs pd
    (figure 4: independent servos, gains from the inertia at a nominal pose), feedforward
    (figure 9: table torque plus small PD), inverse (figure 10: errors fed into the table
    inverse, fixed gains with a double pole at -omega) and exact (figure 10 with rnea).
    --load and friction make the arm differ from the model, so feedback has work to do.

    cartesian runs Cartesian impedance (tau = J^T (K e + D (xd_d - J qd)) + the form's torque
    of the task acceleration J^+ (xdd_d - J̇ q̇), with null-space damping on a redundant arm)
    along one lap of a circle of 5 cm in the base x-y plane at the form's first frame (the
    tool: build --frame NAME; default the tip), 2 s a lap at --speed 1, from the
    best-conditioned of seeded start poses; cartesian-exact the same from Pinocchio. They
    print the tool's position [m] and orientation [rad] tracking error and the torques.

    \b
    Examples:
      cstab simulate ur5
      cstab simulate ur5 --speed 2 --load 1 --plot ur5_tracking.png
      cstab simulate ur5 --table ur5.h5 --format json
      cstab simulate ur5 --load 3 --load-known           # unknown and known load, side by side
      cstab simulate ur5 --gains ur5_gains.h5            # lqr and scheduled beside the others
      cstab simulate ur5 --controllers cartesian,cartesian-exact
      cstab simulate ur5 --controllers cartesian --frame wrist_3_link   # the circle at another frame
      cstab simulate ur5 --plant ur5.h5                  # the form's forward dynamics as the arm, beside aba
    """
    from ..analysis.simulate import cartesian as cart
    from ..analysis.simulate import closed_loop as sim
    from ..analysis.simulate import render as rep

    trajectory, speed, dt, substeps, omega = motion.trajectory, motion.speed, motion.dt, motion.substeps, motion.omega

    chosen = [c.strip() for c in controllers.split(",") if c.strip()]
    if gains_path is not None and not given("controllers"):
        chosen += list(sim.GAIN_CONTROLLERS)
    known = sim.CONTROLLERS + cart.CARTESIAN + sim.GAIN_CONTROLLERS
    for c in chosen:
        if c not in known:
            raise OptionError(f"--controllers: {c!r} is not one of {', '.join(known)}")
        if c in sim.GAIN_CONTROLLERS and gains_path is None:
            raise OptionError(f"--controllers {c}: give a gains table with --gains G.h5 (cstab gains ROBOT -o G.h5)")
    if frames and not any(c in cart.CARTESIAN for c in chosen):
        raise OptionError(f"--frame goes with --controllers {' or '.join(cart.CARTESIAN)} (the frame on the circle)")
    if len(frames) > 1:
        raise OptionError(f"--frame {', '.join(frames)}: the circle is at one frame; give one --frame")
    if not (dt > 0 and omega > 0):
        raise OptionError("--dt and --omega must be positive")
    if omega * dt > STABLE_OMEGA_DT:
        raise OptionError(f"--dt {dt:g}: the controllers' sampled double pole at -omega ({omega:g} rad/s) is unstable "
                          f"from omega * dt = 1 on (the arm's inertia varies: cstab keeps omega * dt <= "
                          f"{STABLE_OMEGA_DT:g}); the largest dt is {STABLE_OMEGA_DT / omega:.3g} s, or lower --omega")
    if plot is not None:
        from ..files.output import check_figure

        check_figure(plot, force)
    if load_known and not plant.load > 0:
        raise OptionError("--load-known tells the controllers the --load mass: give --load MASS (MASS > 0 kg)")
    bot = robot.load(ctx)
    if frames:
        from ..forms.computed.kinematics import requested

        if requested(bot, frames) is None:
            raise OptionError("--frame none: the cartesian controllers need a frame")
    gains = None
    if gains_path is not None:
        gains, dt = _gains(gains_path, bot, dt, ctx, chosen=not given("dt"))
    traj = sim.from_csv(trajectory, bot, dt) if trajectory else sim.point_to_point(bot, speed, dt)
    if table_path is not None:
        from ..files.hdf5 import read

        table = read(table_path)
        if table.sha256 != bot.sha256 and table.joint_names == bot.joint_names and not force:  # (names: run_all)
            def named(name, parameters, source, sha):
                values = ", ".join(f"{k}={v:g}" for k, v in parameters.items())
                return f"{name}{f' ({values})' if values else ''} ({source}, sha256 {sha[:12]}…)"

            raise OptionError(f"--table {table_path} was built for {named(table.robot, table.parameters, table.source, table.sha256)}, "
                              f"not for {named(bot.name, bot.parameters, bot.source, bot.sha256)}: its dynamics are "
                              "another arm's; --force uses it anyway")
        if load_known and table.payload is None:
            raise OptionError(f"--load-known: --table {table_path} takes no load; build it with --payload LINK "
                              "(a frame on the last moving body) --max-error E")
    else:
        from dataclasses import replace

        from ..forms.choose import choose
        from ..model.payload import payload_spec

        if load_known:  # the form takes the load on the last joint's own frame, the box up to the plant's mass
            bot = replace(bot, payload=payload_spec(bot, bot.model.names[bot.model.njoints - 1], plant.load))
        table, _ = choose(bot, max_error, None)
        ctx.info(f"no --table: using the {table.kind} form chosen for --max-error {max_error}"
                 + (f", with the load as an input on {table.payload.frame}" if load_known else ""))
    path = _path(table, table_path, bot, speed, dt, frames[0] if frames else None) \
        if any(c in cart.CARTESIAN for c in chosen) else None
    arm = sim.make_plant(bot, plant.load, plant.viscous, plant.coulomb)
    arms = {"": arm}
    if plant_path is not None:
        from ..files.hdf5 import read

        plays = read(plant_path)
        if plays.sha256 != bot.sha256 and not force:
            raise OptionError(_built_for_another("--plant", plant_path, plays, bot) + "; --force uses it anyway")
        arms[sim.PLANT] = sim.form_plant(arm, plays, bot, plant.load)
    load = sim.plant_load(table.payload, plant.load) if load_known else None
    if load is not None and not table.payload_in_range(load):
        ctx.warn(table.payload.describe(load))
    update, close = ctx.progress(f"simulating {bot.name}")  # run_all gives the total, +load runs included
    results, on_form = {}, {}
    try:
        joint = [c for c in chosen if c not in cart.CARTESIAN]
        tool = [c for c in chosen if c in cart.CARTESIAN]
        for suffix, body in arms.items():
            ran = len(results) + len(on_form)  # the bar goes on counting: each run's total after the last

            def counted(done, total, ran=ran):
                if update is not None:
                    update(ran + done, ran + total)
            out = sim.run_all(bot, table, traj, body, joint, progress=counted, load=load, omega=omega,
                              substeps=substeps, gains=gains) if joint else {}
            if tool:
                more = len(out)
                out |= cart.run_all(bot, table, path, body, tool, load=load, omega=omega, substeps=substeps,
                                    progress=lambda done, total, more=more: counted(more + done, more + total))
            if suffix:
                on_form = {name + suffix: res for name, res in out.items()}
            else:
                results = out
    finally:
        close()
    deviation = sim.plant_deviation(results, on_form)
    results = {k: v for pair in zip(results.items(), on_form.items()) for k, v in pair} if on_form else results
    setup = {"robot": bot.name, "table": str(table_path) if table_path else f"{table.kind} --max-error {max_error}",
             "trajectory": str(trajectory) if trajectory else f"point-to-point, speed {speed:g}",
             "duration": float(traj.t[-1] - traj.t[0]), "dt": dt, "substeps": substeps, "omega": omega,
             "payload": plant.load, "viscous": plant.viscous, "coulomb": plant.coulomb, "joints": bot.joint_names,
             "payload_known": (f"{plant.load:g} kg on {table.payload.frame}" if load_known else None),
             "cartesian_path": None if path is None else cart.describe(path, speed),
             "plant": str(plant_path) if plant_path else None, "plant_deviation": deviation or None}
    if plot is not None:
        from ..files.output import write_figure

        write_figure(plot, force, lambda file: rep.plot(results, bot, traj, file, path))
        ctx.info(f"wrote {plot}")
    if fmt == "json":
        click.echo(to_json({"setup": setup} | rep.public(results)))
    elif fmt == "csv":
        click.echo(rep.csv_text(results, bot), nl=False)
    else:
        click.echo(rep.text(results, bot, setup))
    failed = [name for name in results if name.removesuffix(sim.PLANT).removesuffix(sim.KNOWN) in (
                  "feedforward", "inverse", "cartesian", *sim.GAIN_CONTROLLERS)
              and results[name]["diverged"]]
    if failed:
        raise OptionError(f"the {' and '.join(failed)} controller{'s' if len(failed) > 1 else ''} diverged with "
                          f"{setup['table']} as inverse system (tracking error beyond 10 joint ranges or speed beyond "
                          "100 velocity limits); check the table was built for this robot and its error bound")


def _path(table, table_path, bot, speed: float, dt: float, frame: str | None):
    """The cartesian controllers' circle at `frame` (default the form's first frame); a form read
    from --table must carry it, the one compiled here gets it (default the tip frame)."""
    from ..analysis.simulate import cartesian as cart

    if table.kinematics is None:
        if table_path is not None:
            raise OptionError(f"--controllers cartesian: --table {table_path} carries no frames; build it with "
                              f"--frame {frame or 'NAME'} (the tool frame; by default the tip), not --frame none")
        from ..forms.computed.kinematics import kinematics_for

        table.kinematics = kinematics_for(bot, (frame,) if frame else None, table.kinematics_convention)
    if frame is not None and frame not in table.frame_names:
        raise OptionError(f"--frame {frame}: --table {table_path} carries {', '.join(table.frame_names)}; build it "
                          f"with --frame {frame}")
    return cart.circle(bot, frame or table.frame_names[0], speed, dt)


def _built_for_another(option: str, path: Path, table, bot) -> str:
    """The refusal of a file (`option` PATH) built for another robot than `bot`: whose it is, by sha256."""
    return (f"{option} {path} was built for {table.robot} (sha256 {table.sha256[:12]}…), not for this {bot.name} "
            f"(sha256 {bot.sha256[:12]}…)")


def _gains(path: Path, bot, dt: float, ctx, chosen: bool):
    """((K0, K(q)), dt) of --gains for the lqr and scheduled controllers, refusing another robot's
    table, a file that is no gains table, and a control period at which the LQR loop, sampled, is
    unstable at the nominal pose; without --dt (`chosen`), the longest 1 ms / 2^k at which it is
    stable, said on stderr."""
    from ..analysis.simulate import closed_loop as sim
    from ..files.hdf5 import read
    from ..forms.gains.lqr import sampled_radius, stable_period
    from ..forms.gains.table import GainTable
    from ..reduce.economies import reference_values

    table = read(path)
    if not isinstance(table, GainTable):
        raise OptionError(f"--gains {path}: no gains table (`cstab gains ROBOT -o FILE.h5` makes one)")
    if table.sha256 != bot.sha256:
        raise OptionError(_built_for_another("--gains", path, table, bot))
    nominal, lookup = sim.table_gains(table, bot)
    radius = sampled_radius(bot, reference_values(bot), nominal, dt)
    if radius < 1:
        return (nominal, lookup), dt
    period, shorter = stable_period(bot, reference_values(bot), nominal, dt, HALVINGS)
    if chosen and shorter < 1:
        ctx.info(f"--dt {period:g}: the default {dt:g} s halved {round(math.log2(dt / period))} times, the longest "
                 f"period at which the LQR loop held over each one is stable at the nominal pose (spectral radius "
                 f"{shorter:.3g}; {radius:.3g} at {dt:g} s)")
        return (nominal, lookup), period
    advice = (f"--dt {period:g} is the longest dt/2^k at which it is stable" if shorter < 1 else
              f"it is at no dt/2^k down to {period:.2g} s")
    raise OptionError(f"--dt {dt:g}: the LQR loop held over each control period is unstable at the nominal pose "
                      f"(spectral radius {radius:.3g} >= 1): {advice}; or build the gains with a smaller --torque-share")

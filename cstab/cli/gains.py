"""`cstab gains`: the memo's configuration-indexed feedback gains (figure 9), as HDF5 or a C header."""

from __future__ import annotations

import os
from pathlib import Path

import click

from ..errors import OptionError
from .context import library_errors
from .options import (
    GainsSpec,
    RobotSpec,
    force_option,
    gains_options,
    name_option,
    output_option,
    real_option,
    resolution_option,
    robot_options,
    verbosity_options,
)


@click.command(short_help="The LQR feedback gain K(q) of ROBOT, tabulated on the configuration.")
@robot_options
@gains_options
@resolution_option("Sections per tabulated joint (the memo's m), JOINT=M for one; default: the fewest nodes that "
                   "keep each row of K within 5% of its largest entry at held-out states (measured), up to 131,072.")
@output_option("Output file: .h, .hpp or .c for a C header, .h5 or .hdf5 for HDF5.", required=True)
@real_option("Number type of a C header (cstab_<name>_gains_real).", ("float", "double"))
@name_option("C prefix of a header, cstab_<name>_gains; default: the robot's name.")
@force_option("Overwrite an existing output file.")
@verbosity_options
@click.pass_obj
@library_errors
def gains(ctx, robot: RobotSpec, weights: GainsSpec, resolution, output: Path, real, name, force) -> None:
    """The LQR gain K(q) (n x 2n) of ROBOT linearised at rest at q, tabulated over the joints the
    mass matrix M(q) and the gravity stiffness dg/dq depend on, for the control law
    tau = tau_ff + K(q) [q_d - q; qd_d - qd] (the memo's feedback at the actuators, figure 9, with
    the gains indexed on the configuration).

    Bryson's weights: Q = diag(1/e_q², 1/e_qd²) from --position-error and --velocity-error,
    R = diag(1/(share·effort)²) from --torque-share. The build measures the table against the
    exact LQR gain at held-out states (each row's error as a share of its largest entry; measured,
    not certified) and checks that the closed loop A - B K_table(q) is stable there; a table where
    it is not is refused. Before tabulating it says the nodes, the memory and the time they take.

    \b
    Examples:
      cstab gains ur5 -o ur5_gains.h
      cstab gains rod3 -o rod3_gains.h5 --resolution 8
      cstab gains double_pendulum --effort all=5 -o dp_gains.h5 --position-error 0.005
      cstab simulate ur5 --gains ur5_gains.h5 --load 1
    """
    one_blas_thread()
    from ..cgen.header import c_name
    from ..files.output import check_target, write_text
    from ..forms.gains import c, hdf5
    from ..forms.gains.build import build_gains
    from ..forms.gains.table import nodes
    from .build import output_format

    if str(output) == "-":
        raise OptionError("-o -: give a file name (.h or .h5)")
    fmt = output_format(output, None)
    check_target(output, force)
    bot = robot.load(ctx)
    w = weights.weights(bot)
    update, close = ctx.progress(f"solving Riccati equations for {bot.name}")
    try:
        table = build_gains(bot, w, resolution, progress=update, say=ctx.info, explain=ctx.debug)
    finally:
        close()
    if fmt == "c":
        write_text(output, c.generate(table, name or c_name(bot.name), real, output.name), force)
    else:
        hdf5.write(table, output, force)
    m = table.measured
    grid = " x ".join(f"{bot.joints[a.joint].name}:{a.nodes}" for a in table.grid.axes) or "no joint"
    dropped = ", ".join(d.name for d in table.dropped) or "none"
    click.echo(f"wrote {output}: K(q) {bot.dof} x {2 * bot.dof} over {grid} = {nodes(table.grid.size)} "
               f"(not read: {dropped})")
    click.echo(f"measured at {m['states']} held-out states (not certified): each row within "
               f"{100 * max(m['row_error']):.3g}% of its largest entry of the exact LQR gain (target "
               f"{100 * m['target']:g}%); closed loop stable at every one, slowest eigenvalue's real part "
               f"{m['margin']:.3g} 1/s")
    if max(m["row_error"]) <= m["target"]:
        return
    if "budget" in m:
        ctx.warn(f"the table misses the {100 * m['target']:g}% target: it needs more than the {nodes(m['budget'])} "
                 "cstab chooses without --resolution; give a finer --resolution (JOINT=M) for a larger table")
    elif "finest" in m:
        ctx.warn(f"the table misses the {100 * m['target']:g}% target with every axis at the {m['finest']} sections "
                 "cstab chooses at most without --resolution; give a finer --resolution (JOINT=M)")
    else:
        ctx.warn(f"the table misses the {100 * m['target']:g}% target at --resolution {' '.join(resolution)}: "
                 "give a finer one, or none to let cstab choose")


BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")


def one_blas_thread() -> None:
    """The build's Riccati solves are of 2n x 2n matrices, where OpenBLAS's threads only cost (its
    small triangular solves ran 7 times slower on two busy cores): one thread, unless the user set
    the number. Before SciPy loads its BLAS, which it does when the robot is loaded."""
    if not any(name in os.environ for name in BLAS_THREADS):
        os.environ["OPENBLAS_NUM_THREADS"] = "1"

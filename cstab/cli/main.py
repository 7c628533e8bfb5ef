"""The `cstab` group and its exit-code policy; the commands are added by the package (cli/__init__.py).

Exit codes: 0 success, 1 error (bad input, failed build), 2 usage error, 130 interrupted.
"""

from __future__ import annotations

import os
import signal
import sys

import click

from ..version import __version__
from .context import Context
from .options import verbosity_options

EXIT_CODES = "Exit codes: 0 success, 1 error, 2 usage error, 130 interrupted."


@click.group(context_settings={"help_option_names": ["-h", "--help"]}, epilog=EXIT_CODES)
@click.version_option(__version__, prog_name="cstab")
@verbosity_options
@click.pass_context
def cli(ctx: click.Context) -> None:
    """Configuration-space tables for robot inverse dynamics (Horn & Raibert, 1977).

    T_i = G_i(q) + sum_j I_ij(q) qdd_j + sum_{j<=k} C_ijk(q) qd_j qd_k: the coefficients
    depend on the configuration q only, so cstab tabulates them over q.

    \b
    Typical use:
      cstab robots                       list the robots cstab knows by name
      cstab build ur5 --max-error 1% -o ur5.h5   the fewest operations within 1%, certified (HDF5)
      cstab build ur5 --max-error 1% -o ur5.h    the same as a C header for firmware
      cstab build ur5 -o ur5_grid.h5     the memo's table of G, I, C (the M that fits 64 MiB)
      cstab inspect ur5.h5               what a file holds
      cstab report ur5                   store or compute? the memo's figure 7 for this robot
      cstab excite ur5 -o traj.csv       the motion to record for a fit (--simulate: its log)
      cstab fit ur5 --data log.csv       identify the robot from its own motion (parameters, friction)
      cstab eval ur5.h5 --q ... --qd ... --qdd ...

    Shell completion (bash): eval "$(_CSTAB_COMPLETE=bash_source cstab)"
    (zsh: zsh_source, fish: fish_source).
    """
    ctx.ensure_object(Context)


def main() -> None:
    """Console entry point: SIGTERM cleans up like Ctrl-C; Ctrl-C exits 130."""
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    try:
        try:
            code = cli.main(prog_name="cstab", standalone_mode=False)
        except SystemExit:  # click exits 1 when stdout's reader went away (EPIPE)
            if type(sys.stdout).__name__.endswith("PacifyFlushWrapper"):  # `cstab robots | head -1`: not an error
                sys.exit(0)
            raise
    except click.exceptions.Abort:
        click.echo("cstab: interrupted", err=True)
        sys.exit(130)
    except KeyboardInterrupt:
        click.echo("cstab: interrupted", err=True)
        sys.exit(130)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except BrokenPipeError:  # `cstab robots | head -1`: the reader has all it wanted
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        sys.exit(0)
    except Exception as exc:  # a bug, not bad input: one line, details with CSTAB_DEBUG=1
        if os.environ.get("CSTAB_DEBUG"):
            raise
        click.echo(f"cstab: internal error: {exc.__class__.__name__}: {exc} "
                   "(please report it; CSTAB_DEBUG=1 shows the traceback)", err=True)
        sys.exit(1)
    sys.exit(code if isinstance(code, int) else 0)

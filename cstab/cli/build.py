"""`cstab build`: tabulate or compile a robot and write HDF5 or a C header."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import click

from ..errors import OptionError
from ..forms.reals import REALS
from ..reduce.stages import reporting, stage
from .context import library_errors, to_json
from .options import (
    OutputSpec,
    PayloadOptions,
    RobotSpec,
    TableSpec,
    compile_options,
    given,
    parse_size,
    payload_options,
    robot_options,
    verbosity_options,
)

SUFFIXES = {".h": "c", ".hpp": "c", ".hh": "c", ".c": "c", ".h5": "hdf5", ".hdf5": "hdf5"}
STDOUT = Path("-")


def output_format(output: Path | None, fmt: str | None) -> str:
    """The output's format from --format and the file's suffix, refusing unknown or contradicting ones."""
    if output == STDOUT:
        if fmt == "hdf5":
            raise OptionError("-o -: an HDF5 table cannot be written to stdout; give a file name such as -o arm.h5")
        return "c"
    implied = SUFFIXES.get(output.suffix.lower()) if output is not None else None
    if output is not None and implied is None:
        raise OptionError(f"-o {output}: unknown suffix {output.suffix or '(none)'!r}; use .h, .hpp or .c for a C header, "
                          ".h5 or .hdf5 for an HDF5 table")
    if fmt is not None and implied is not None and fmt != implied:
        raise OptionError(f"--format {fmt} contradicts -o {output} (a {implied} file name)")
    return fmt or implied or "hdf5"


@click.command(short_help="Tabulate or compile ROBOT; write HDF5 or a C header.")
@robot_options
@compile_options
@payload_options
@verbosity_options
@click.pass_obj
@library_errors
def build(ctx, robot: RobotSpec, table: TableSpec, out: OutputSpec, max_error, budget, method,
          payload: PayloadOptions) -> None:
    """Tabulate G, I, C of ROBOT over its configuration space, or compile it to an error
    target (--max-error), and write HDF5 or a C header.

    ROBOT is a URDF file, an example-robot-data name (ur5, panda, ...) or a built-in
    model (rod1, rod3); `cstab robots` lists them. Joints the dynamics do not depend on
    are dropped (base axis parallel to gravity, symmetric last link, or measured), and
    coefficients whose worst-case torque fits the per-joint --tolerance budget are
    pruned or stored as constants. With --max-error, the plan or the computed RNEA,
    whichever needs fewer operations. The summary gives the error bound per joint.

    \b
    Examples:
      cstab build rod3 -o rod3.h5
      cstab build ur5 --resolution 8 -o ur5.h5
      cstab build ur5 --max-error 1% -o ur5.h          # firmware: fewest operations within 1%
      cstab build panda --lock panda_finger_joint1=0 --lock panda_finger_joint2=0 --max-error 1% -o panda.h
      cstab build ur5 --max-error 1% --payload tool0 --payload-mass 5 -o ur5.h   # + torque_loaded(..., load)
    """
    fmt = Destination.format_of(out, max_error, method, budget, table.tolerance)
    if payload.link is not None:
        check_payload_method(max_error, method, out)
    with reporting(ctx.stages()):  # the library's long stages: a status line on a terminal, times with -v
        with stage("loading the robot"):
            bot = payload.attach(robot.load(ctx))
        emit(ctx, bot, Destination.named(out, fmt, bot), table, max_error, budget, method)


def check_payload_method(max_error, method: str, out: OutputSpec) -> None:
    """--payload goes with a form in float or double: refuse what cannot carry it."""
    if method == "grid" and max_error is not None:
        raise OptionError("--payload with --method grid --max-error: a certified grid and ten more for the payload's "
                          "point masses would be far larger still; give --resolution M without --max-error, or "
                          "--method plan or compute")
    if not REALS[out.real].floating:
        raise OptionError("--payload: the loaded functions are computed in float or double; use --real float or "
                          "double, or build without --payload")


@dataclass(frozen=True)
class Destination:
    """Where a form goes and in which format, checked before any work is done."""

    output: Path
    fmt: str
    out: OutputSpec

    @staticmethod
    def format_of(out: OutputSpec, max_error, method: str, budget, tolerance=None) -> str:
        """The output's format; refuses options that it would ignore."""
        fmt = output_format(out.output, out.fmt)
        if fmt == "c" and given("dtype"):
            raise OptionError("--dtype sets an HDF5 table's number type; a C header's is --real")
        if fmt == "hdf5" and given("real") and max_error is None and method not in ("plan", "compute"):
            raise OptionError("--real sets a C header's number type; an HDF5 table's is --dtype")
        if fmt == "hdf5" and given("interp"):
            raise OptionError("--interp is compiled into C headers; an HDF5 table is interpolated at eval "
                              "(--interp there)")
        if fmt == "hdf5" and given("parts"):
            raise OptionError("--parts chooses a C header's functions; an HDF5 file holds every part "
                              "(eval --quantity reads any)")
        if budget is not None and max_error is None:
            raise OptionError("--budget goes with --max-error")
        compiled = method in ("plan", "compute") or (max_error is not None and method == "auto")  # no grid
        if compiled and given("interp"):
            raise OptionError(f"--interp {out.interp}: a plan or computed form (--max-error, --method plan or "
                              "compute) has no interpolation, it evaluates its sums exactly; drop --interp, or build "
                              "a grid (--method grid)")
        if max_error is not None and given("tolerance"):
            raise OptionError(f"--tolerance {tolerance}: with --max-error E the pruning budget comes from E; drop "
                              "--tolerance (it is a grid's budget without --max-error)")
        real = REALS[out.real]
        if given("real") and method in ("grid", "plan") and not real.supports(method):
            raise OptionError(f"--real {out.real} is emitted for computed forms only: a {method}'s sums are float or "
                              "double; use --method compute (or auto, which then compiles only those)")
        if given("real") and max_error is None and method == "auto" and not real.supports("grid"):  # auto: a grid
            raise OptionError(f"--real {out.real} is emitted for computed forms only: add --max-error E (or "
                              "--method compute)")
        return fmt

    @classmethod
    def named(cls, out: OutputSpec, fmt: str, bot, stem: str | None = None) -> "Destination":
        """The output file for robot `bot` (default: STEM.h5 or STEM.h here, STEM the robot's name);
        an existing file without --force is refused before the work, not after it."""
        from ..files.output import check_target

        output = out.output
        if output is None:
            from ..cgen import c_name

            stem = out.name or (c_name(stem or bot.name) if fmt == "c" else stem or bot.name)
            output = Path(f"{stem}.h" if fmt == "c" else f"{stem}.h5")
        if output != STDOUT:
            check_target(output, out.force)
        return cls(output, fmt, out)


def emit(ctx, bot, target: Destination, table: TableSpec, max_error, budget, method: str) -> None:
    """Compile `bot` as build does (a grid, or the form --max-error and --method choose), write it
    to `target` and print what was built."""
    from ..forms.grid import build as engine

    output, fmt, out = target.output, target.fmt, target.out
    from ..forms.computed.kinematics import requested

    requested(bot, out.frames)  # before the form: a misspelt --frame costs nothing
    if method == "grid" and max_error is not None:
        _certified_grid(ctx, bot, target, table, max_error)
        return
    if max_error is not None or method in ("plan", "compute"):
        from ..forms.choose import choose, describe

        if table.resolution:
            raise OptionError("--resolution applies to grid tables only, not to --max-error plans or computed forms")
        with stage("choosing the form"):
            form, candidates = choose(bot, max_error, parse_size(budget, "--budget") if budget else None, method,
                                      out.real)
        for c in candidates:
            if c.seconds is not None:
                ctx.debug(f"  {c.method}: compiled and checked in {c.seconds:.2f} s"
                          + ("" if c.reason is None else " (not a candidate)"))
        _write_and_summarize(ctx, form, output, fmt, out, bot, describe(candidates, out.real, max_error))
        return
    update, close = ctx.progress(f"tabulating {bot.name}")
    try:
        form, report = engine.build(
            bot, table.resolution, table.tolerance, out.dtype if fmt == "hdf5" else "float64",
            table.max_memory_bytes, table.threads, progress=update,
            before_compute=lambda nbytes: _check_output_size(ctx, output, fmt, nbytes),
            max_size=table.max_size_bytes, number_bytes=HEADER_NUMBER_BYTES[out.real] if fmt == "c" else None,
        )
    finally:
        close()
    ctx.debug(f"{report.rnea_calls:,} RNEA evaluations in {report.rnea_seconds:.2f} s")
    _write_and_summarize(ctx, form, output, fmt, out, bot)
    if report.chosen_resolution is not None and not ctx.quiet and out.summary != "json":
        from ..units import human_size, upward

        mode = out.interp if fmt == "c" else "linear"
        bound = form.certified_error(mode)
        said = ("" if bound is None else
                f", certified within {upward(max(bound))} N·m or N ({mode}, the largest joint's)")
        ctx.info(f"resolution M = {report.chosen_resolution}: the largest (up to 32) whose file fits --max-size "
                 f"{human_size(table.max_size_bytes)}{said}; set it with --resolution M. For a small certified form "
                 "(a plan or computed RNEA), build with --max-error 1%.")


def _certified_grid(ctx, bot, target: Destination, table: TableSpec, max_error) -> None:
    """--method grid --max-error E: the grid whose certified bound (in the header's --interp) meets E."""
    from ..forms.grid import build as engine

    output, fmt, out = target.output, target.fmt, target.out
    if table.resolution:
        raise OptionError("--method grid --max-error E derives M from E; give --resolution without --max-error")
    update, close = ctx.progress(f"tabulating {bot.name}")
    try:
        form, report = engine.certified_build(
            bot, max_error, out.interp, out.dtype if fmt == "hdf5" else "float64", table.max_memory_bytes,
            table.threads, progress=update, before_compute=lambda nbytes: _check_output_size(ctx, output, fmt, nbytes))
    finally:
        close()
    _write_and_summarize(ctx, form, output, fmt, out, bot)
    if not ctx.quiet and out.summary != "json":
        ctx.info(f"resolution M = {report.chosen_resolution}: derived so that the certified {out.interp} bound meets "
                 f"--max-error {max_error} on every joint")


HEADER_NUMBER_BYTES = {"float": 16, "double": 26}  # a number printed in a C header, with its comma and space
MAX_HEADER_OPERATIONS = 250_000  # straight-line operations of the torque: a line of C each; compilers take
# minutes for every 100,000 (a plan of a 6-joint chain's exact expansion reached 10 MB of C)
MAX_HEADER_TABLE = 256 * 2**20  # [bytes] of numbers in a C header: beyond this no firmware build is practical


def _check_header_operations(form, real: str, interp: str) -> None:
    """Refuse, before writing it, a header whose torque is too long a program to compile."""
    from ..cgen import operation_count

    ops = sum(operation_count(form, interp=interp if interp in form.modes else "exact", real=real).values())
    if ops > MAX_HEADER_OPERATIONS:
        raise OptionError(f"a C header of this {form.kind} would be {ops:,} operations of straight-line code "
                          f"(about {ops * 40 / 2**20:.0f} MiB of C; limit {MAX_HEADER_OPERATIONS:,}), more than a "
                          "compiler builds in minutes: use --method compute, or write HDF5 (-o NAME.h5)")


def _check_output_size(ctx, output: Path, fmt: str, nbytes: int) -> None:
    """Before the grid is computed: room on disk, and a C header small enough to compile; then
    says (with -v) that the grid is being computed."""
    from ..files.output import check_space
    from ..units import human_size

    if fmt == "c" and nbytes // 2 > MAX_HEADER_TABLE:  # nbytes counts float64; a header holds float
        raise OptionError(
            f"a C header for this grid would hold up to {human_size(nbytes // 2)} of numbers (limit "
            f"{human_size(MAX_HEADER_TABLE)}); compile a plan with --max-error, or lower --resolution"
        )
    check_space(output, nbytes * (4 if fmt == "c" else 1))  # C text: about 4 characters per byte
    ctx.debug(f"computing the grid: up to {human_size(nbytes)} of coefficients")


def _write_and_summarize(ctx, table, output: Path, fmt: str, out: OutputSpec, bot, choice=()) -> None:
    """Write a form as HDF5 or C, then print what was built (and, after a choice, the candidates)."""
    from ..files.summary import summary as summary_data
    from ..files.summary import summary_text

    name, real, interp, force, summary = out.name, out.real, out.interp, out.force, out.summary
    from ..forms.computed.kinematics import kinematics_for

    with stage("compiling the frames' kinematics"):  # in the form's own body frames, once per robot
        table.kinematics = kinematics_for(bot, out.frames, table.kinematics_convention)
    for note in table.notes:
        ctx.warn(note)
    if fmt == "c":
        from ..cgen import c_name, generate, header_bytes
        from ..files.output import write_text

        if name is None and c_name(bot.name) != bot.name:
            what = "is not a C identifier" if c_name(bot.name) != bot.name.lower() else "is not lower case"
            ctx.warn(f"robot name {bot.name!r} {what}; the header uses prefix cstab_{c_name(bot.name)} "
                     "(set --name to choose)")
        filename = f"{name or c_name(bot.name)}.h" if output == STDOUT else output.name
        _check_header_operations(table, real, interp)
        with stage("writing the header"):
            text = generate(table, name=name, real=real, interp=interp, filename=filename, parts=out.parts)
        if real not in ("float", "double"):  # the summary's bounds are the form's in float and double
            from ..cgen import header_bound
            from ..units import per_joint

            bound = header_bound(table, interp=interp, real=real)
            if bound is not None:
                choice = [*choice, f"{real:<8} certified per joint in this header's {real} (derived, its rounding "
                                   f"included): {per_joint(table.joints, bound)} [N·m or N]"]
        if output == STDOUT:  # the header is the result: the summary goes to stderr
            click.echo(text, nl=False)
            if summary == "json":
                click.echo(to_json(summary_data(table)), err=True)
            elif not ctx.quiet:
                click.echo("\n".join([summary_text(table), *choice]), err=True)
            return
        write_text(output, text, force)
        choice = [*choice, f"header   {header_bytes(table, real):,} bytes of numbers as {real} (-o {output.name}, "
                           f"--real {real})"]
    else:
        from ..files.hdf5 import write

        write(table, output, force)
    if summary == "json":
        click.echo(to_json(summary_data(table) | {"output": str(output)}))
    elif not ctx.quiet:
        click.echo(summary_text(table))
        for line in choice:
            click.echo(line)
        click.echo(f"wrote    {output}")

"""The table subcommands (robots, build, inspect, eval): parse options, call the library, print."""

from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path

import click
import numpy as np

from .cli_options import (force_option, library_errors, max_error_option, parse_size, real_option, robot_options,
                          table_options, to_json, verbosity_options)
from .errors import OptionError
from .grid import INTERPOLATIONS

FORMATS = ("hdf5", "c")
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


def _given(name: str) -> bool:
    """Did the user set option `name` on the command line (not by its default)?"""
    source = click.get_current_context().get_parameter_source(name)
    return source is not None and source.name not in ("DEFAULT", "DEFAULT_MAP")


@click.command(short_help="List the robots cstab knows by name.")
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="text, or json with each built-in model's parameters.")
@library_errors
def robots(fmt: str) -> None:
    """List the robots that can be named (a URDF path works too).

    Built-in models take --param NAME=VALUE; the others are example-robot-data's URDFs
    (file stems and its loader names; robot_descriptions' NAME_description works too).

    \b
    Examples:
      cstab robots
      cstab robots --format json | jq 'keys'
    """
    from .robots import robot_names
    from .rods import rod_models

    names = robot_names()
    if fmt == "json":
        models = rod_models()
        out = {
            name: {"description": desc}
            | ({"parameters": {p.name: {"default": p.default, "unit": p.unit, "doc": p.doc}
                               for p in models[name].params.values()}} if name in models else {})
            for name, desc in names.items()
        }
        click.echo(json.dumps(out, indent=2))
        return
    width = max(len(n) for n in names)
    for name, desc in names.items():
        click.echo(f"{name:<{width}}  {desc}")
    for model in rod_models().values():
        params = ", ".join(f"{p.name}={p.default:g} [{p.unit}]" for p in model.params.values())
        click.echo(f"\n{model.name} parameters: {params}")


@click.command(short_help="Tabulate or compile ROBOT; write HDF5 or a C header.")
@robot_options
@table_options
@click.option("-o", "--output", type=click.Path(dir_okay=False, allow_dash=True, path_type=Path), default=None,
              help="Output file: .h, .hpp or .c for a C header, .h5 or .hdf5 for HDF5; '-' writes a C header to "
                   "stdout; default ROBOT.h5 (or NAME.h with --format c) here.")
@click.option("--format", "fmt", type=click.Choice(FORMATS), default=None,
              help="hdf5 or c (a single-header C99 library); default: from the -o suffix, else hdf5.")
@click.option("--dtype", type=click.Choice(["float32", "float64"]), default="float64", show_default=True,
              help="Number type of an HDF5 table.")
@real_option("Number type of a C header (cstab_<name>_real).")
@click.option("--name", default=None, help="C prefix of a header; default: the robot's name.")
@click.option("--interp", type=click.Choice(INTERPOLATIONS), default="linear", show_default=True,
              help="Interpolation compiled into a C header.")
@force_option("Overwrite an existing output file.")
@max_error_option("Emit the form with the fewest operations whose torque error provably stays within E", None)
@click.option("--budget", default=None, metavar="SIZE",
              help="With --max-error: refuse plans larger than SIZE (e.g. 256KiB), saying what fits.")
@click.option("--method", type=click.Choice(["auto", "grid", "plan", "compute"]), default="auto", show_default=True,
              help="The form to emit. auto: with --max-error the plan or the computed RNEA, whichever needs fewer "
                   "operations per call; without it a grid. compute without --max-error: exact RNEA.")
@click.option("--summary", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="How to print what was built (json: as `cstab inspect --format json`).")
@verbosity_options
@click.pass_obj
@library_errors
def build(ctx, robot, params, lock, ranges, max_velocity, max_acceleration, resolution, tolerance,
          max_memory, threads, output, fmt, dtype, real, name, interp, force, max_error, budget, method,
          summary) -> None:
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
    """
    from . import build as engine
    from .output import check_target
    from .robots import load_robot

    fmt = output_format(output, fmt)
    if fmt == "c" and _given("dtype"):
        raise OptionError("--dtype sets an HDF5 table's number type; a C header's is --real")
    if fmt == "hdf5" and _given("real") and max_error is None and method not in ("plan", "compute"):
        raise OptionError("--real sets a C header's number type; an HDF5 table's is --dtype")
    if fmt == "hdf5" and _given("interp"):
        raise OptionError("--interp is compiled into C headers; an HDF5 table is interpolated at eval (--interp there)")
    bot = load_robot(robot, params, lock, ranges, max_velocity, max_acceleration)
    for message in bot.warnings:
        ctx.warn(message)
    if output is None:
        from .cgen import c_name

        stem = name or (c_name(bot.name) if fmt == "c" else bot.name)
        output = Path(f"{stem}.h" if fmt == "c" else f"{stem}.h5")
    if output != STDOUT:
        check_target(output, force)  # before the work, not after it
    if budget is not None and max_error is None:
        raise OptionError("--budget goes with --max-error")
    if max_error is not None or method in ("plan", "compute"):
        from .choose import choose, describe

        if resolution:
            raise OptionError("--resolution applies to grid tables only, not to --max-error plans or computed forms")
        table, candidates = choose(bot, max_error, parse_size(budget, "--budget") if budget else None, method, real)
        _write_and_summarize(ctx, table, output, fmt, name, real, interp, force, summary, bot,
                             describe(candidates, real))
        return
    update, close = ctx.progress(f"tabulating {bot.name}")
    try:
        table, report = engine.build(
            bot, resolution, tolerance, dtype if fmt == "hdf5" else "float64",
            parse_size(max_memory, "--max-memory"), threads, progress=update,
            before_compute=lambda nbytes: _check_output_size(output, fmt, nbytes),
        )
    finally:
        close()
    ctx.debug(f"{report.rnea_calls:,} RNEA evaluations in {report.rnea_seconds:.2f} s")
    _write_and_summarize(ctx, table, output, fmt, name, real, interp, force, summary, bot)


MAX_HEADER_TABLE = 256 * 2**20  # [bytes] of numbers in a C header: beyond this no firmware build is practical


def _check_output_size(output: Path, fmt: str, nbytes: int) -> None:
    """Before the grid is computed: room on disk, and a C header small enough to compile."""
    from .output import check_space, human_size

    if fmt == "c" and nbytes // 2 > MAX_HEADER_TABLE:  # nbytes counts float64; a header holds float
        raise OptionError(
            f"a C header for this grid would hold up to {human_size(nbytes // 2)} of numbers (limit "
            f"{human_size(MAX_HEADER_TABLE)}); compile a plan with --max-error, or lower --resolution"
        )
    check_space(output, nbytes * (4 if fmt == "c" else 1))  # C text: about 4 characters per byte


def _write_and_summarize(ctx, table, output, fmt, name, real, interp, force, summary, bot, choice=()) -> None:
    """Write a form as HDF5 or C, then print what was built (and, after a choice, the candidates)."""
    from .summary import summary as summary_data
    from .summary import summary_text

    if fmt == "c":
        from .cgen import c_name, generate, header_bytes
        from .output import write_text

        if name is None and c_name(bot.name) != bot.name:
            ctx.warn(f"robot name {bot.name!r} is not a C identifier; the header uses prefix "
                     f"cstab_{c_name(bot.name)} (set --name to choose)")
        filename = f"{name or c_name(bot.name)}.h" if output == STDOUT else output.name
        text = generate(table, name=name, real=real, interp=interp, filename=filename)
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
        from .hdf5 import write

        write(table, output, force)
    if summary == "json":
        click.echo(to_json(summary_data(table) | {"output": str(output)}))
    elif not ctx.quiet:
        click.echo(summary_text(table))
        for line in choice:
            click.echo(line)
        click.echo(f"wrote    {output}")


@click.command(short_help="Summarize a table, plan or computed form.")
@click.argument("table", type=click.Path(path_type=Path))
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True,
              help="text, or json (schemas/inspect.schema.json).")
@library_errors
def inspect(table: Path, fmt: str) -> None:
    """Summarize TABLE (an HDF5 file from `cstab build`): robot, grid or form, dropped joints,
    coefficients, error bound, bytes.

    \b
    Examples:
      cstab inspect ur5.h5
      cstab inspect ur5.h5 --format json
    """
    from .hdf5 import read
    from .summary import summary, summary_text

    t = read(table)
    click.echo(to_json(summary(t)) if fmt == "json" else summary_text(t))


def _vector(text: str | None, option: str, n: int) -> np.ndarray:
    if text is None:
        if option == "--q":
            raise OptionError(f"{option} is missing: give {n} comma-separated values")
        return np.zeros(n)  # --qd and --qdd default to rest
    try:
        values = np.array([float(x) for x in text.split(",")])
    except ValueError:
        raise OptionError(f"{option} {text!r}: not a comma-separated list of numbers") from None
    if values.size != n:
        raise OptionError(f"{option} has {values.size} values but the table has dof={n} joints")
    return values


def _read_states(path: Path, n: int) -> np.ndarray:
    text = sys.stdin.read() if str(path) == "-" else _read_text(path)
    rows = [r for r in csv.reader(io.StringIO(text)) if r and any(c.strip() for c in r)
            and not r[0].lstrip().startswith("#")]
    if rows and not _numeric(rows[0]):  # a header row naming the columns
        rows = rows[1:]
    states = np.empty((len(rows), 3 * n))
    for line, row in enumerate(rows, start=1):
        if len(row) != 3 * n:
            raise OptionError(
                f"{path}:{line}: {len(row)} values but a state of dof={n} needs {3 * n} "
                f"(q1..q{n}, qd1..qd{n}, qdd1..qdd{n})"
            )
        try:
            states[line - 1] = [float(c) for c in row]
        except ValueError:
            raise OptionError(f"{path}:{line}: not all values are numbers") from None
    return states


def _numeric(row: list[str]) -> bool:
    try:
        [float(c) for c in row]
    except ValueError:
        return False
    return True


def _outside(t, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> int:
    """How many states lie outside the joint ranges (bounded joints) or the velocity and
    acceleration bounds, where a form's error bound does not hold."""
    lower = np.array([j.lower for j in t.joints])
    upper = np.array([j.upper for j in t.joints])
    bounded = ~np.array([j.periodic for j in t.joints])
    vel = np.array([j.velocity for j in t.joints])
    acc = np.array([j.acceleration for j in t.joints])
    out = ((q < lower) | (q > upper)) & bounded | (np.abs(qd) > vel) | (np.abs(qdd) > acc)
    return int(out.any(axis=1).sum())


def _read_text(path: Path) -> str:
    try:
        return path.read_text()
    except FileNotFoundError:
        raise OptionError(f"{path}: no such file") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise OptionError(f"{path}: cannot be read ({exc.__class__.__name__})") from None


@click.command(name="eval", short_help="Torques from a table at given states.")
@click.argument("table", type=click.Path(path_type=Path))
@click.option("--q", "q", metavar="Q1,...,Qn", help="Joint positions [rad or m], all joints.")
@click.option("--qd", metavar="V1,...,Vn", help="Joint velocities [rad/s or m/s]; default 0.")
@click.option("--qdd", metavar="A1,...,An", help="Joint accelerations [rad/s² or m/s²]; default 0.")
@click.option("--states", type=click.Path(path_type=Path), default=None,
              help="CSV, one state per row: q1..qn, qd1..qdn, qdd1..qddn; a first row of column names and "
                   "lines starting with # are skipped ('-': stdin).")
@click.option("--interp", type=click.Choice(INTERPOLATIONS), default="linear", show_default=True,
              help="How a grid table interpolates between nodes (plans and computed forms are exact).")
@click.option("--format", "fmt", type=click.Choice(["csv", "json"]), default="csv", show_default=True)
@library_errors
def eval_(table: Path, q, qd, qdd, states, interp: str, fmt: str) -> None:
    """Torques [N·m or N] from TABLE: one CSV row of n torques per state, on stdout.

    \b
    Examples:
      cstab eval ur5.h5 --q 0,-1,1,0,1,0                  # gravity torques (qd, qdd default 0)
      cstab eval ur5.h5 --q 0,-1,1,0,1,0 --qd 0,1,0,0,0,0 --qdd 1,0,0,0,0,0
      cstab eval ur5.h5 --states states.csv --interp nearest
    """
    from .hdf5 import read

    t = read(table)
    n = t.dof
    if states is not None:
        if q or qd or qdd:
            raise OptionError("give either --states or --q/--qd/--qdd, not both")
        data = _read_states(states, n)
    else:
        data = np.concatenate([_vector(q, "--q", n), _vector(qd, "--qd", n), _vector(qdd, "--qdd", n)])[None]
    if not np.all(np.isfinite(data)):
        raise OptionError("the states contain NaN or infinity")
    q, qd, qdd = data[:, :n], data[:, n : 2 * n], data[:, 2 * n :]
    outside = _outside(t, q, qd, qdd)
    if outside:
        click.echo(f"warning: {outside} of {len(data)} states lie outside the joint ranges or the velocity and "
                   "acceleration bounds; the error bound does not cover them", err=True)
    tau = t.torque(q, qd, qdd, interp=interp)
    if fmt == "json":
        click.echo(json.dumps({"joints": t.joint_names, "interp": interp, "torque": tau.tolist()}))
    else:
        for row in tau:
            click.echo(",".join(repr(float(x)) for x in row))

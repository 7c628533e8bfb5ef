"""Every command-line option, declared once, with its default from one place; and the parameter
objects the commands receive instead of long argument lists.

A command stacks the decorators it takes. Groups of options that travel together arrive as
one object: `robot_options` gives `robot: RobotSpec`, `table_options` gives `table: TableSpec`.
Values are parsed by functions told the option's name, so errors name the option.

An option name means one thing in every command that takes it (tests/test_options.py checks
the declarations agree). The options more than one command takes:

    --payload LINK        the link or frame on the last moving body a load rides on (build,
                          fit, excite); never the load itself: eval and simulate refuse it,
                          and numbers given to it are refused with their --load spelling
    --load MASS,...       the load's values: MASS,CX,CY,CZ[,IXX,IXY,IYY,IXZ,IYZ,IZZ], mass
                          [kg], com [m] in LINK's frame, inertia about the com [kg·m²] (eval,
                          excite --simulate); simulate takes MASS alone, and places it
    --payload-mass MAX,   the box a form built with --payload LINK is certified over (build):
    --payload-offset R    loads up to MAX kg, com within R m of LINK's origin
    --max-error E         a torque error target: N·m (or N) per joint, or a percentage of
                          each joint's effort limit (or of the torque it needs, where smaller)
    --tolerance T         the per-joint budget of dropped joints and coefficients, as E
    --budget SIZE         with --max-error: the largest plan accepted (e.g. 256KiB)
    --method              the form to emit: auto, grid, plan, compute
    --resolution [J=]M    sections per joint of a table (the memo's m), JOINT=M for one
    --max-memory SIZE     the memory a table's build may use
    --max-size SIZE       without --resolution: the largest file a grid may be
    --threads N           threads of Pinocchio's parallel RNEA
    --real                the number type of a C header (report: of its columns)
    --dtype               the number type of an HDF5 table
    --interp              how a grid interpolates between nodes (eval: as --mode for grids)
    --name NAME           the C prefix of a header
    --parts PART,...      the functions a header holds
    --plant FORM.h5       simulate: a form whose forward dynamics plays the arm beside Pinocchio's aba
    --tau T1,...,Tn       joint torques [N·m or N] a part reads (eval --quantity forward-dynamics)
    --frame NAME          a frame or link of the robot (repeatable): build compiles its pose,
                          Jacobian and J̇ q̇ into every form (default: the chain's tip;
                          `--frame none`: no frames); eval evaluates one of the form's;
                          simulate's cartesian controllers track their circle at one
    --summary             how build prints what it built: text or json
    --format              what the command prints or writes: its own choices, listed in --help
    -o/--output FILE      the file written ('-': stdout, where the command allows it)
    --force               overwrite an existing output or --plot file (simulate: also use a
                          --table built for another arm)
    --plot FILE           a figure: a .png, .svg or .pdf file
    --seed N              the seed of what the command draws at random
    ROBOT's options       --param, --lock, --range, --max-velocity, --max-acceleration,
                          --effort, --repair-inertia, --fixed-base: the model (robot_options)
    -v/--verbose          say more on stderr (timings, effects)
    -q/--quiet            say nothing on stderr but errors and warnings

Spellings whose meaning moved are hidden options that refuse them with the new spelling (a
usage error, exit 2), never misread: `--payload 2,0,0,0.05` (the load's values, now --load),
excite's `--payload-frame LINK` (now --payload LINK), simulate's `--payload-known` (now
--load-known); see `_payload` and `renamed_option`.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from pathlib import Path

import click

from ..errors import InputError, OptionError, TargetError
from ..forms.grid.axes import INTERPOLATIONS
from ..forms.grid.build import (
    DEFAULT_MAX_MEMORY,
    DEFAULT_MAX_SIZE,
    DEFAULT_TOLERANCE,
    MAX_AUTO_SECTIONS,
)
from ..forms.reals import REALS as REAL_TYPES
from ..reduce.target import Target

DEFAULT_MAX_ERROR = "1%"  # of report and simulate, whose forms need a target
DEFAULT_REPORT_RESOLUTION = 8  # report's configuration-space table: seconds, not minutes, on a laptop
REALS = tuple(REAL_TYPES)  # --real's choices: float, double, fixed32 (forms/reals.py)
METHODS = ("auto", "grid", "plan", "compute")


def parse_size(text: str, option: str) -> int:
    """'256KiB', '1.5GiB', '1000' -> bytes."""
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


class TargetType(click.ParamType):
    """An error target or budget (--max-error, --tolerance): parsed here, once, into a Target
    (reduce/target.py) that the library takes; `0`, `0.0` and `0%` are the same exact target."""

    name = "target"

    def convert(self, value, param, ctx):
        if isinstance(value, Target):
            return value
        try:
            return Target.parse(value, param.name if param is not None else "max_error")
        except TargetError as exc:  # said as the library's other errors are: one line, exit 1
            raise click.ClickException(exc.worded(lambda _: param.opts[0] if param is not None else "")) from None


TARGET = TargetType()


def given(name: str) -> bool:
    """Did the user set option `name` on the command line (not by its default)?"""
    source = click.get_current_context().get_parameter_source(name)
    return source is not None and source.name not in ("DEFAULT", "DEFAULT_MAP")


def _stack(func, decorators):
    for decorator in reversed(decorators):
        func = decorator(func)
    return func


def _packed(names: tuple[str, ...], into: str, make):
    """A decorator that takes the keyword arguments `names` out of a command's call and passes
    them as one object `into`=make(**values)."""

    def decorate(func):
        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            kwargs[into] = make(**{n: kwargs.pop(n) for n in names})
            return func(*args, **kwargs)

        return wrapper

    return decorate


# --- the robot -------------------------------------------------------------------------------
@dataclass(frozen=True)
class RobotSpec:
    """ROBOT and the options that shape it (build, report, simulate)."""

    name: str
    params: tuple[str, ...]
    lock: tuple[str, ...]
    ranges: tuple[str, ...]
    max_velocity: tuple[str, ...]
    max_acceleration: tuple[str, ...]
    effort: tuple[str, ...]
    repair_inertia: bool
    fixed_base: bool

    def _options(self) -> dict:
        return {"effort": self.effort, "repair_inertia": self.repair_inertia, "fixed_base": self.fixed_base}

    def load(self, ctx):
        """The Robot (or a fitted robot's file, identify.load_any), its warnings said on stderr."""
        from ..fit.identify import load_any

        bot = load_any(self.name, self.params, self.lock, self.ranges, self.max_velocity, self.max_acceleration,
                       **self._options())
        for message in bot.warnings:
            ctx.warn(message)
        return bot

    def prior(self) -> dict:
        """This robot as the prior of a fit: how to rebuild it."""
        from ..fit.identify import prior_spec

        return prior_spec(self.name, self.params, self.lock, self.ranges, self.max_velocity, self.max_acceleration,
                          **self._options())


def _complete_robot(ctx, param, incomplete):
    from ..model.robots import complete_robot

    return complete_robot(ctx, param, incomplete)


ROBOT_OPTIONS = ("robot", "params", "lock", "ranges", "max_velocity", "max_acceleration", "effort", "repair_inertia",
                 "fixed_base")


def robot_options(func):
    """ROBOT, --param, --lock, --range, --max-velocity, --max-acceleration, --effort, --repair-inertia,
    --fixed-base, as `robot: RobotSpec`."""
    return _stack(_packed(ROBOT_OPTIONS, "robot", lambda robot, **rest: RobotSpec(robot, **rest))(func), [
        click.argument("robot", shell_complete=_complete_robot),
        click.option("--param", "params", multiple=True, metavar="NAME=VALUE",
                     help="Parameter of a built-in model, e.g. m2=1.5 (see `cstab robots`)."),
        click.option("--lock", multiple=True, metavar="JOINT=VALUE",
                     help="Fix a joint at VALUE [rad or m], removing it from the model."),
        click.option("--range", "ranges", multiple=True, metavar="JOINT=LO:HI",
                     help="Range of JOINT [rad or m] for tables and error bounds, instead of its URDF limits."),
        click.option("--max-velocity", multiple=True, metavar="[JOINT=]V",
                     help="Velocity bound [rad/s or m/s] for error bounds, JOINT=V or all=V (e.g. all=10); "
                          "default: URDF limits."),
        click.option("--max-acceleration", multiple=True, metavar="[JOINT=]A",
                     help="Acceleration bound [rad/s² or m/s²]; default 10."),
        click.option("--effort", multiple=True, metavar="[JOINT=]E",
                     help="Effort limit [N·m or N] a percentage target is of, JOINT=E or all=E (e.g. all=2.5), "
                          "instead of the URDF's."),
        click.option("--repair-inertia", is_flag=True,
                     help="Replace each inertia that breaks the triangle inequality (or is not positive "
                          "semi-definite) by the nearest consistent one, saying what changed; bounds are then "
                          "against the repaired model (e.g. cstab build allegro_right_hand --repair-inertia)."),
        click.option("--fixed-base", is_flag=True,
                     help="Compile a floating-base robot (legs, a humanoid) with its base bolted to the world at "
                          "its reference pose: torques of the robot hanging from its base (e.g. cstab build solo12 "
                          "--fixed-base)."),
    ])


# --- options that more than one command takes ----------------------------------------------
NUMBER = re.compile(r"\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*")
LOAD_VALUES = "MASS,CX,CY,CZ[,IXX,IXY,IYY,IXZ,IYZ,IZZ]"  # --load's metavar where it takes a whole load


def _numbers(text: str) -> bool:
    """Is `text` a number or comma-separated numbers: a load's values, not a link's name?"""
    return all(NUMBER.fullmatch(part) for part in text.split(","))


def _payload(what: str | None, refusal: str | None = None):
    """--payload LINK, declared once: shown and passed on with `what`; hidden and refused with
    `refusal` without it. Numbers given to it are a load's values in any command: a usage
    error says so, and their --load spelling where the command takes --load (an old command
    line is not misread as a link)."""

    def check(ctx: click.Context, _param, value: str | None) -> str | None:
        if value is None or ctx.resilient_parsing:  # (shell completion parses without acting)
            return value
        if _numbers(value):
            if any("--load" in getattr(p, "opts", ()) for p in ctx.command.params):
                raise click.UsageError(f"--payload names the link a load rides on; give the load itself as --load "
                                       f"{value.replace(' ', '')}", ctx)
            raise click.UsageError(f"--payload {value}: --payload names the link a load rides on (a link or frame on "
                                   "the last moving body, e.g. tool0), not the load's values", ctx)
        if refusal is not None:
            raise click.UsageError(f"--payload {value}: {refusal}", ctx)
        return value

    return click.option("--payload", default=None, metavar="LINK", callback=check, help=what, hidden=what is None,
                        expose_value=what is not None)


def payload_option(what: str):
    """--payload LINK: the link or frame on the last moving body a load rides on (build, fit, excite)."""
    return _payload(what)


def no_payload_option(refusal: str):
    """--payload for a command whose load rides on no link the user names (eval, simulate): hidden,
    and refused when given, with `refusal` (or, for numbers, their --load spelling)."""
    return _payload(None, refusal)


class LoadType(click.ParamType):
    """--load: a load's values, parsed here into a model.payload.Payload (mass, com, optionally the
    inertia about the com); with mass_only, the mass [kg] alone, a float (simulate's)."""

    name = "load"

    def __init__(self, mass_only: bool = False):
        self.mass_only = mass_only

    def convert(self, value, param, ctx):
        if not isinstance(value, str):
            return value
        if self.mass_only:
            if not _numbers(value) or "," in value or not float(value) >= 0:
                self.fail(f"{value!r}: give the load's mass alone, MASS >= 0 [kg] (the command places the load "
                          "itself: it takes no com or inertia)", param, ctx)
            return float(value)
        from ..model.payload import Payload

        try:
            return Payload.parse(value, "--load")
        except InputError as exc:  # the message without its option's name: click's names it
            self.fail(exc.worded(lambda _: "").strip(), param, ctx)


def load_option(what: str, mass_only: bool = False, **kwargs):
    """--load: the load's values (eval, excite; simulate: its mass alone)."""
    return click.option("--load", type=LoadType(mass_only), metavar="MASS" if mass_only else LOAD_VALUES, help=what,
                        **kwargs)


def renamed_option(old: str, message: str, flag: bool = False):
    """An old spelling whose meaning moved to another name: hidden, and a usage error saying
    `message` (formatted with the {value} given) where it is used, instead of a misreading."""

    def refuse(ctx: click.Context, _param, value) -> None:
        if value is not None and value is not False and not ctx.resilient_parsing:
            raise click.UsageError(message.format(value=value), ctx)

    return click.option(old, is_flag=flag, default=False if flag else None, hidden=True, expose_value=False,
                        callback=refuse)


def resolution_option(what: str = f"Sections per joint (the memo's m); default: the largest M (up to "
                                  f"{MAX_AUTO_SECTIONS}) whose file fits --max-size. Repeat as JOINT=M per joint."):
    return click.option("--resolution", multiple=True, metavar="[JOINT=]M", help=what)


def tolerance_option(what: str = "Per-joint budget for dropped joints and coefficients"):
    return click.option("--tolerance", type=TARGET, default=str(DEFAULT_TOLERANCE), show_default=True, metavar="T",
                        help=f"{what}: N·m (or N), or a percentage of each joint's effort limit (or of the "
                             "torque it needs, where smaller).")


def max_memory_option(what: str = "Refuse builds that need more memory than this"):
    return click.option("--max-memory", default=f"{DEFAULT_MAX_MEMORY / 2**30:g}GiB", show_default=True, metavar="SIZE",
                        help=f"{what} (e.g. 512MiB, 16GiB).")


def max_error_option(what: str, default: str | None):
    return click.option("--max-error", type=TARGET, default=default, show_default=default is not None, metavar="E",
                        help=f"{what}: N·m (or N) per joint, or a percentage (e.g. 1%) of each joint's effort "
                             "limit, or of the torque it needs where smaller.")


def real_option(what: str, choices: tuple[str, ...] = REALS):
    return click.option("--real", type=click.Choice(choices), default="float", show_default=True, help=what)


def interp_option(what: str, default: str | None = "linear"):
    return click.option("--interp", type=click.Choice(INTERPOLATIONS), default=default,
                        show_default=default is not None, help=what)


def seed_option(what: str):
    return click.option("--seed", type=int, default=0, show_default=True, help=what)


def output_option(what: str, required: bool = False):
    """-o/--output: a file, or '-' for stdout."""
    return click.option("-o", "--output", type=click.Path(dir_okay=False, allow_dash=True, path_type=Path),
                        default=None, required=required, help=what)


def force_option(what: str):
    return click.option("--force", is_flag=True, help=what)


FIRST = object()


def format_option(choices: tuple[str, ...], what: str | None = None, default=FIRST):
    """--format: each command's own choices, the first the default unless `default` says (None: none)."""
    default = choices[0] if default is FIRST else default
    return click.option("--format", "fmt", type=click.Choice(choices), default=default,
                        show_default=default is not None, help=what)


def verbosity_options(func):
    """-v/-q, on the group and after any subcommand alike; they set the shared Context."""
    from .context import Context

    def set_verbose(ctx: click.Context, _param, value: int) -> None:
        if value:
            ctx.ensure_object(Context).verbose += value

    def set_quiet(ctx: click.Context, _param, value: bool) -> None:
        if value:
            ctx.ensure_object(Context).quiet = True

    func = click.option("-q", "--quiet", is_flag=True, expose_value=False, callback=set_quiet,
                        help="Say nothing on stderr but errors and warnings.")(func)
    return click.option("-v", "--verbose", count=True, expose_value=False, callback=set_verbose,
                        help="Say more on stderr (timings, effects).")(func)


def plot_options(what: str):
    """--plot FILE and --force, for the commands that can draw a figure."""

    def decorate(func):
        func = force_option("Overwrite an existing --plot file.")(func)
        return click.option("--plot", type=click.Path(dir_okay=False, path_type=Path), default=None,
                            help=f"{what}: a .png, .svg or .pdf file.")(func)

    return decorate


def table_path_argument(func):
    return click.argument("table", type=click.Path(path_type=Path))(func)


# --- the grid table's engine (build) -------------------------------------------------------
@dataclass(frozen=True)
class TableSpec:
    """--resolution, --tolerance, --max-memory, --max-size and --threads of a grid build."""

    resolution: tuple[str, ...]
    tolerance: Target
    max_memory: str
    max_size: str
    threads: int | None

    @property
    def max_memory_bytes(self) -> int:
        return parse_size(self.max_memory, "--max-memory")

    @property
    def max_size_bytes(self) -> int | None:
        """The file size that chooses M, where no plain --resolution M is given (else None)."""
        if any("=" not in item for item in self.resolution):
            if given("max_size"):
                raise OptionError("--max-size chooses M where --resolution M is not given; give one or the other")
            return None
        return parse_size(self.max_size, "--max-size")


def table_options(func):
    """The grid engine's options, as `table: TableSpec`."""
    return _stack(_packed(("resolution", "tolerance", "max_memory", "max_size", "threads"), "table", TableSpec)(func), [
        resolution_option(),
        tolerance_option(),
        max_memory_option(),
        click.option("--max-size", default=f"{DEFAULT_MAX_SIZE // 2**20}MiB", show_default=True, metavar="SIZE",
                     help="Without --resolution: the largest file the grid may be (up to 256MiB; larger grids need "
                          "an explicit --resolution)."),
        click.option("--threads", type=click.IntRange(min=1), default=None,
                     help="Threads for Pinocchio's parallel RNEA; default: all cores."),
    ])


# --- what build writes ----------------------------------------------------------------------
@dataclass(frozen=True)
class OutputSpec:
    """Where and how `build` writes: file, format, number types, C prefix, interpolation."""

    output: Path | None
    fmt: str | None
    dtype: str
    real: str
    name: str | None
    interp: str
    force: bool
    summary: str
    parts: tuple[str, ...] | None  # the header's functions (forms/parts.py); None: every one
    frames: tuple[str, ...] = ()  # --frame: the frames compiled (empty: the tip frame; ("none",): none)


def part_name(text: str) -> str:
    """The one spelling rule of a part of the dynamics: mass-matrix and mass_matrix are both
    mass_matrix (forms/parts.py), in --parts and eval --quantity alike."""
    return text.strip().replace("-", "_")


def parse_parts(ctx, param, value: str | None) -> tuple[str, ...] | None:
    """--parts torque,gravity,...: the model's parts a header holds (forms/parts.py), in their order;
    None (not given): every part the header's real type has."""
    from ..forms.parts import FRAME_PARTS
    from ..forms.parts import names as dynamics

    if value is None:
        return None
    known = (*dynamics(), *FRAME_PARTS)
    names = [part_name(x) for x in value.split(",") if x.strip()]
    unknown = [x for x in names if x not in known]
    if unknown or not names:
        raise click.BadParameter(f"{value!r}: give a comma-separated list of {', '.join(known)}")
    return tuple(part for part in known if part in names)


def tau_option(what: str = "Joint torques [N·m or N], all joints, for --quantity forward-dynamics (e.g. "
                            "--tau 10,-5,2): the accelerations M(q) qdd = tau - c - g gives; certified within "
                            "the effort limits."):
    """--tau T1,...,Tn: the torques a part reading them takes (eval --quantity forward-dynamics)."""
    return click.option("--tau", metavar="T1,...,Tn", help=what)


def frame_option(what: str):
    """--frame NAME (repeatable): a frame or link of the robot (build: those compiled; eval: the one
    evaluated; simulate: the one the cartesian controllers' circle is at)."""
    return click.option("--frame", "frames", multiple=True, metavar="NAME", help=what)


def output_options(func):
    """-o, --format, --dtype, --real, --name, --interp, --force, --summary, --parts, --frame, as `out: OutputSpec`."""
    return _stack(_packed(("output", "fmt", "dtype", "real", "name", "interp", "force", "summary", "parts", "frames"),
                          "out", OutputSpec)(func), [
        output_option("Output file: .h, .hpp or .c for a C header, .h5 or .hdf5 for HDF5; '-' writes a C header "
                      "to stdout; default ROBOT.h5 (or NAME.h with --format c) here."),
        format_option(("hdf5", "c"), "hdf5 or c (a single-header C99 library); default: from the -o suffix, else "
                      "hdf5.", default=None),
        click.option("--dtype", type=click.Choice(["float32", "float64"]), default="float64", show_default=True,
                     help="Number type of an HDF5 table."),
        real_option("Number type of a C header (cstab_<name>_real); fixed32: int32 fixed point with a binary point "
                    "per value, for MCUs without an FPU (computed forms)."),
        name_option(),
        interp_option("Interpolation compiled into a C header."),
        force_option("Overwrite an existing output file."),
        click.option("--summary", type=click.Choice(["text", "json"]), default="text", show_default=True,
                         help="How to print what was built (json: as `cstab inspect --format json`)."),
        click.option("--parts", default=None, callback=parse_parts, metavar="PART,...",
                     help="The functions of a C header: torque, gravity, mass_matrix, coriolis, coriolis_matrix, "
                          "pose, jacobian, jacobian_dot_qd (firmware that needs only gravity: --parts gravity); "
                          "default: every part."),
        frame_option("A frame or link whose pose, Jacobian and J̇ q̇ the form carries (repeatable; index 0 the "
                     "first): CSTAB_<NAME>_FRAME_<FRAME> in the header; default: the chain's tip frame; "
                     "--frame none: no frames."),
    ])


def name_option(what: str = "C prefix of a header; default: the robot's name."):
    return click.option("--name", default=None, help=what)


def method_options(func):
    """--max-error, --budget and --method: which form build emits."""
    return _stack(func, [
        max_error_option("Emit the form with the fewest operations whose torque error provably stays within E", None),
        click.option("--budget", default=None, metavar="SIZE",
                     help="With --max-error: refuse plans larger than SIZE (e.g. 256KiB), saying what fits."),
        click.option("--method", type=click.Choice(METHODS), default="auto", show_default=True,
                     help="The form to emit. auto: with --max-error the plan or the computed RNEA, whichever needs "
                          "fewer operations per call; without it a grid. compute without --max-error: exact RNEA."),
    ])


def compile_options(func):
    """What build (and fit, after fitting) compile and write: table_options, output_options and
    method_options."""
    return _stack(func, [table_options, output_options, method_options])


# --- a payload known at run time ---------------------------------------------------------------
@dataclass(frozen=True)
class PayloadOptions:
    """--payload LINK, --payload-mass, --payload-offset: the load a computed form takes as an input."""

    link: str | None
    max_mass: float
    radius: float

    def attach(self, bot):
        """`bot` with its payload spec (model.payload.PayloadSpec), or as it is without --payload;
        --payload-mass or --payload-offset alone are refused."""
        from dataclasses import replace

        from ..model.payload import payload_spec

        if self.link is None:
            for option in ("payload_mass", "payload_offset"):
                if given(option):
                    raise OptionError(f"--{option.replace('_', '-')} sizes the box of --payload LINK: give --payload too")
            return bot
        return replace(bot, payload=payload_spec(bot, self.link, self.max_mass, self.radius))


def payload_options(func):
    """--payload, --payload-mass, --payload-offset, as `payload: PayloadOptions`."""
    from ..model.payload import DEFAULT_MAX_MASS, DEFAULT_RADIUS

    return _stack(_packed(("payload", "payload_mass", "payload_offset"), "payload",
                          lambda payload, payload_mass, payload_offset: PayloadOptions(payload, payload_mass,
                                                                                       payload_offset))(func), [
        payload_option("A load known only at run time, on LINK (a link or frame on the last moving body, e.g. "
                       "tool0): the header gets <part>_loaded functions taking it, certified over the box below "
                       "(a computed form takes it as an input; a grid or plan stores ten point-mass forms more)."),
        click.option("--payload-mass", type=float, default=DEFAULT_MAX_MASS, show_default=True, metavar="MAX",
                     help="The box: loads of mass up to MAX [kg]."),
        click.option("--payload-offset", type=float, default=DEFAULT_RADIUS, show_default=True, metavar="R",
                     help="The box: com within R [m] of LINK's origin, inertia of a body within R of its com."),
    ])


# --- simulate: the motion and the arm ----------------------------------------------------------
@dataclass(frozen=True)
class MotionSpec:
    """What `simulate` tracks and how: the trajectory, control period, integration, bandwidth."""

    trajectory: Path | None
    speed: float
    dt: float  # [s]
    substeps: int
    omega: float  # [rad/s]


def motion_options(func):
    """--trajectory, --speed, --dt, --substeps, --omega, as `motion: MotionSpec`."""
    return _stack(_packed(("trajectory", "speed", "dt", "substeps", "omega"), "motion", MotionSpec)(func), [
        click.option("--trajectory", type=click.Path(path_type=Path), default=None,
                     help="CSV of desired q(t): rows t, q1..qn [, qd1..qdn, qdd1..qddn] (an optional header row names them, "
                          "as `cstab excite` writes); "
                          "default: minimum-jerk moves of every joint out and back."),
        click.option("--speed", type=float, default=1.0, show_default=True,
                     help="Speed factor of the built-in moves (2 = twice as fast)."),
        click.option("--dt", type=float, default=1e-3, show_default=True,
                     help="Control period [s]; with --gains and no --dt, the longest 1e-3/2^k at which the sampled "
                          "LQR loop is stable at the nominal pose (said on stderr)."),
        click.option("--substeps", type=click.IntRange(1, 100), default=4, show_default=True,
                     help="RK4 integration steps per control period."),
        click.option("--omega", type=float, default=20.0, show_default=True,
                     help="Closed-loop bandwidth [rad/s]: pd servo frequency and the inverse controllers' double "
                          "pole."),
    ])


@dataclass(frozen=True)
class PlantSpec:
    """What the simulated arm has that the model does not: a load and friction."""

    load: float  # [kg]
    viscous: float  # [N·m·s/rad]
    coulomb: float  # [N·m]


def plant_options(func):
    """--load, --viscous, --coulomb, as `plant: PlantSpec`; --payload refused (the load is placed here)."""
    return _stack(_packed(("load", "viscous", "coulomb"), "plant", PlantSpec)(func), [
        load_option("Unmodelled load on the last link: its mass alone [kg], a small solid sphere at the last "
                    "joint's origin (simulate places it there: no com or inertia, so MASS, not MASS,CX,CY,CZ).",
                    mass_only=True, default=0.0, show_default=True),
        no_payload_option("simulate places its load at the last joint's origin, on no link it names; give the "
                          "load's mass as --load MASS"),
        click.option("--viscous", type=float, default=0.0, show_default=True,
                     help="Unmodelled viscous friction [N·m·s/rad]."),
        click.option("--coulomb", type=float, default=0.0, show_default=True, help="Unmodelled Coulomb friction [N·m]."),
    ])


# --- gains: the memo's feedback look-up table ----------------------------------------------------
@dataclass(frozen=True)
class GainsSpec:
    """Bryson's weights of `cstab gains`: the errors and the share of each effort limit one accepts."""

    position_error: float  # [rad or m]
    velocity_error: float  # [rad/s or m/s]
    torque_share: float

    def weights(self, robot):
        from ..forms.gains.lqr import Weights

        for option, value in (("--position-error", self.position_error), ("--velocity-error", self.velocity_error),
                              ("--torque-share", self.torque_share)):
            if not value > 0:
                raise OptionError(f"{option} {value:g}: must be positive")
        return Weights.bryson(robot, self.position_error, self.velocity_error, self.torque_share)


def gains_options(func):
    """--position-error, --velocity-error, --torque-share, as `weights: GainsSpec`."""
    from ..forms.gains.lqr import DEFAULT_POSITION_ERROR, DEFAULT_TORQUE_SHARE, DEFAULT_VELOCITY_ERROR

    return _stack(_packed(("position_error", "velocity_error", "torque_share"), "weights", GainsSpec)(func), [
        click.option("--position-error", type=float, default=DEFAULT_POSITION_ERROR, show_default=True, metavar="E",
                     help="Position error one accepts [rad or m]: Q weighs it 1/E²."),
        click.option("--velocity-error", type=float, default=DEFAULT_VELOCITY_ERROR, show_default=True, metavar="E",
                     help="Velocity error one accepts [rad/s or m/s]: Q weighs it 1/E²."),
        click.option("--torque-share", type=float, default=DEFAULT_TORQUE_SHARE, show_default=True, metavar="S",
                     help="Share of each effort limit the feedback may use: R weighs it 1/(S·effort)²."),
    ])


def plant_form_option(what: str):
    """--plant FORM.h5: a form whose forward dynamics plays the arm (simulate)."""
    return click.option("--plant", "plant_path", type=click.Path(path_type=Path), default=None, metavar="FORM.h5",
                        help=what)


def gains_file_option(what: str):
    """--gains G.h5: a table from `cstab gains`."""
    return click.option("--gains", "gains_path", type=click.Path(path_type=Path), default=None, help=what)

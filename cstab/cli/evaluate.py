"""`cstab eval`: torques from any form at states given on the command line or in a CSV file."""

from __future__ import annotations

import json
from pathlib import Path

import click
import numpy as np

from ..errors import OptionError
from .context import library_errors
from .options import (
    format_option,
    frame_option,
    interp_option,
    load_option,
    no_payload_option,
    table_path_argument,
    tau_option,
)


GAINS = "gains"  # --quantity of a gains table (cstab gains): K(q), not a part of the dynamics


def parse_quantity(ctx, param, value: str) -> str:
    """--quantity: a part's name (forms/parts.py), with - or _ (mass-matrix, mass_matrix), or gains."""
    from ..errors import UnknownPart
    from ..forms.parts import FRAME_PARTS, part
    from .options import part_name

    if part_name(value) == GAINS:
        return GAINS
    if part_name(value) in FRAME_PARTS:
        return part_name(value)
    try:
        return part(value).name
    except UnknownPart as exc:
        raise click.BadParameter(f"{exc.detail.strip()}, or a frame's {', '.join(p.quantity for p in FRAME_PARTS.values())} "
                                 f"(or {GAINS}, of a table from `cstab gains`)") from None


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
    """(rows, 3n) states from a CSV (schemas/csv.md): columns q1..qn[, qd1..qdn[, qdd1..qddn]] by
    name under a header, else by position; missing velocities and accelerations are 0, as --qd
    and --qdd default."""
    from ..files.columns import names, read_rows

    rows = read_rows(path, "--states", (n, 2 * n, 3 * n), f": q1..q{n}[, qd1..qd{n}[, qdd1..qdd{n}]]; the others 0")
    states = np.zeros((len(rows.data), 3 * n))
    if rows.header is None:
        states[:, : rows.data.shape[1]] = rows.data
        return states
    if not rows.has(*names("q", n)):
        missing = [c for c in names("q", n) if c not in rows.header]
        raise OptionError(f"{path}: the header names no column {', '.join(missing)} (q1..q{n}[, qd1..qd{n}"
                          f"[, qdd1..qdd{n}]]; or give no header and the columns in that order)")
    for k, prefix in enumerate(("q", "qd", "qdd")):
        if rows.has(*names(prefix, n)):
            states[:, k * n : (k + 1) * n] = rows.block(prefix, n)
    return states


def _outside(t, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, every: bool = False) -> int:
    """How many states lie outside the joint ranges (bounded joints, read or dropped), a periodic joint's wrap
    (forms/wrap.py: the double header's certified |q|, the float one's being smaller; `every`: of all
    the periodic joints, as a frame's kinematics read every joint, else of those the form reads) or
    the velocity and acceleration bounds, where a form's error bound does not hold."""
    from ..forms.wrap import periodic_joints, wrap_of

    lower = np.array([j.lower for j in t.joints])
    upper = np.array([j.upper for j in t.joints])
    bounded = ~np.array([j.periodic for j in t.joints])  # a dropped joint's bound holds over its range too
    wrapped = np.zeros(t.dof, dtype=bool)
    wrapped[periodic_joints(t)] = True
    if every:
        wrapped |= ~bounded
    vel = np.array([j.velocity for j in t.joints])
    acc = np.array([j.acceleration for j in t.joints])
    out = (((q < lower) | (q > upper)) & bounded | (np.abs(q) > wrap_of("double").limit) & wrapped
           | (np.abs(qd) > vel) | (np.abs(qdd) > acc))
    return int(out.any(axis=1).sum())


@click.command(name="eval", short_help="Torques from a table at given states.")
@table_path_argument
@click.option("--q", "q", metavar="Q1,...,Qn", help="Joint positions [rad or m], all joints.")
@click.option("--qd", metavar="V1,...,Vn", help="Joint velocities [rad/s or m/s]; default 0.")
@click.option("--qdd", metavar="A1,...,An", help="Joint accelerations [rad/s² or m/s²]; default 0.")
@click.option("--states", type=click.Path(path_type=Path), default=None,
              help="CSV, one state per row: q1..qn[, qd1..qdn[, qdd1..qddn]] (missing velocities and "
                   "accelerations are 0); an optional header row names the columns (q1, qd1, ...); lines "
                   "starting with # are comments ('-': stdin).")
@click.option("--mode", default=None, metavar="MODE",
              help="The form's evaluation mode: a grid's interpolation (nearest, linear, cubic), a plan's exact, a "
                   "computed form's real type (double, float: every operation rounded as a float header does); "
                   "default: the form's first (`cstab inspect` lists them).")
@interp_option("How a grid table interpolates between nodes: --mode for grids.", default=None)
@click.option("--quantity", default="torque", show_default=True, callback=parse_quantity, metavar="PART",
              help="What to evaluate: the torque, or one part of it: gravity G(q), the mass matrix M(q), the "
                   "Coriolis vector c(q, qd) or the Coriolis (Christoffel) matrix C(q, qd), M(q)^-1, the forward dynamics "
                   "qdd(q, qd, tau) (--tau) (torque, gravity, mass-matrix, coriolis, coriolis-matrix, "
                   "mass-matrix-inverse, forward-dynamics, or any part registered; - or _ alike); matrices print "
                   "n*n values a row, row-major. pose, jacobian, jacobian-dot-qd: a frame's 4x4 transform (16 "
                   "values, row-major), 6 x n world-aligned Jacobian, J̇ q̇ (6) (--frame). gains: K(q) of a table "
                   "from `cstab gains`, n*2n values a row.")
@tau_option()
@frame_option("With --quantity pose, jacobian or jacobian-dot-qd: the frame (its name, among those the form was "
              "built with; default the first).")
@load_option("The load carried, for a form built with --payload LINK: mass [kg], com [m] in LINK's frame and "
             "optionally the inertia about the com [kg·m²]; a load outside the certified box warns.")
@no_payload_option("eval takes no link: a form takes its load on the LINK it was built with (build --payload "
                   "LINK); give the load itself as --load MASS,CX,CY,CZ")
@format_option(("csv", "json"))
@library_errors
def eval_(table: Path, q, qd, qdd, states, mode: str | None, interp: str | None, quantity: str, tau, frames, load,
          fmt: str) -> None:
    """Torques [N·m or N] from TABLE, or another part of the dynamics (--quantity): one CSV row
    per state, on stdout, under a header row of the joint names (ROW:COLUMN pairs for a matrix).
    The form's own C header computes them, compiled once for this host and cached (CSTAB_NATIVE=0,
    or no C compiler: numpy computes them; the README's Python section says where).

    \b
    Examples:
      cstab eval ur5.h5 --q 0,-1,1,0,1,0                  # gravity torques (qd, qdd default 0)
      cstab eval ur5.h5 --q 0,-1,1,0,1,0 --qd 0,1,0,0,0,0 --qdd 1,0,0,0,0,0
      cstab eval ur5.h5 --q 0,-1,1,0,1,0 --quantity mass-matrix
      cstab eval ur5.h5 --states states.csv --interp nearest
      cstab eval ur5_compute.h5 --q 0,-1,1,0,1,0 --mode float   # a computed form as a float header computes
      cstab eval ur5_tool.h5 --q 0,-1,1,0,1,0 --load 2,0,0,0.05  # built with --payload tool0: 2 kg on it
      cstab eval ur5.h5 --q 0,-1,1,0,1,0 --quantity pose --frame tool0   # 16 values: T row-major
      cstab eval ur5.h5 --q 0,-1,1,0,1,0 --qd 0,1,0,0,0,0 --quantity forward-dynamics --tau 0,-40,-10,0,1,0
    """
    from ..files.hdf5 import read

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
    if _gains(t, table, quantity, q, mode or interp, fmt):
        return
    from ..forms.parts import FRAME_PARTS
    from ..forms.parts import part as part_named

    outside = _outside(t, q, qd, qdd, every=quantity in FRAME_PARTS)
    if outside:
        click.echo(f"warning: {outside} of {len(data)} states lie outside the joint ranges or the velocity and "
                   "acceleration bounds; the error bound does not cover them", err=True)
    if interp is not None:
        if mode is not None and mode != interp:
            raise OptionError(f"--interp {interp} and --mode {mode}: give one (--interp is --mode for grids)")
        if interp not in t.modes:
            raise OptionError(f"--interp {interp}: a {t.kind} form does not interpolate; its modes are "
                              f"{', '.join(t.modes)} (--mode)")
        mode = interp
    mode = t.mode(mode)
    if load is not None:
        if t.payload is None:
            raise OptionError(f"--load: {table} was built without --payload LINK, so it takes no load; rebuild it "
                              "with --payload LINK --max-error E")
        if not t.payload_in_range(load):
            click.echo(f"warning: {t.payload.describe(load)}", err=True)
    part = quantity
    reads_tau = part not in FRAME_PARTS and part != "torque" and "tau" in part_named(part).inputs
    if tau is not None and not reads_tau:
        raise OptionError(f"--tau goes with --quantity forward-dynamics (a part that reads torques), not {part}")
    if reads_tau:
        if tau is None:
            raise OptionError(f"--tau is missing: --quantity {part_named(part).quantity} reads torques; give {n} "
                              "comma-separated values [N·m or N]")
        if states is not None:
            raise OptionError("--tau gives one state's torques: use --q/--qd, not --states")
        torques = _vector(tau, "--tau", n)[None]
        if not np.all(np.isfinite(torques)):
            raise OptionError("--tau contains NaN or infinity")
        limits = [j.effort for j in t.joints]
        if any(e is None or abs(x) > e for x, e in zip(torques[0], limits)):
            click.echo("warning: --tau lies outside the joints' effort limits; the forward dynamics' error bound "
                       "does not cover it", err=True)
    if frames and part not in FRAME_PARTS:
        raise OptionError(f"--frame goes with --quantity {', '.join(p.quantity for p in FRAME_PARTS.values())}")
    if part in FRAME_PARTS:
        if len(frames) > 1:
            raise OptionError(f"--frame {' --frame '.join(frames)}: eval evaluates one frame at a time")
        if load is not None:
            raise OptionError("--load: a frame's kinematics take no load")
        frame = frames[0] if frames else None
        values = t.jacobian_dot_qd(q, qd, frame, mode) if part == "jacobian_dot_qd" else getattr(t, part)(q, frame, mode)
        columns = frame_columns(t.joint_names, part)
    elif part == "torque":
        values = t.torque(q, qd, qdd, mode, load)
    elif reads_tau:
        values = t.part(part, q, qd, mode, load, tau=torques)
    else:
        values = t.part(part, q, qd, mode, load)
    if part not in FRAME_PARTS:
        columns = output_columns(t.joint_names, part)
    if fmt == "json":
        click.echo(json.dumps({"joints": t.joint_names, "interp": mode, "quantity": part, part: values.tolist()}))
    else:
        from ..files.columns import csv_text

        click.echo(csv_text(columns, values.reshape(len(values), -1)), nl=False)


def frame_columns(joints: list[str], part: str) -> list[str]:
    """eval's CSV header of a frame's part: T[r][c] (row-major), ROW:JOINT of the Jacobian, vx..wz of J̇ q̇."""
    from ..forms.parts import FRAME_PARTS

    rows = FRAME_PARTS[part].row_names()
    return [f"{r}:{j}" for r in rows for j in joints] if part == "jacobian" else rows


def _gains(t, table: Path, quantity: str, q: np.ndarray, mode, fmt: str) -> bool:
    """K(q) of a gains table (--quantity gains), printed; False for any other form and quantity."""
    from ..forms.gains.table import GainTable

    if not isinstance(t, GainTable):
        if quantity == GAINS:
            raise OptionError(f"--quantity gains: {table} is no gains table (`cstab gains ROBOT -o FILE.h5` makes one)")
        return False
    if quantity != GAINS:
        raise OptionError(f"{table} is a gains table: it gives --quantity gains, not {quantity}")
    values = t.gains(q, mode)
    names = t.joint_names
    if fmt == "json":
        click.echo(json.dumps({"joints": names, "quantity": "gains", "gains": values.tolist()}))
    else:
        from ..files.columns import csv_text

        columns = [f"{a}:{prefix}{b}" for a in names for prefix in ("q_", "qd_") for b in names]
        click.echo(csv_text(columns, values.reshape(len(values), -1)), nl=False)
    return True


def output_columns(joints: list[str], part: str) -> list[str]:
    """eval's CSV header: the joint names, or ROW:COLUMN joint pairs of a matrix (row-major)."""
    from ..forms.parts import part as part_named

    return part_named(part).columns(joints)

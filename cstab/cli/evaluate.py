"""`cstab eval`: torques from any form at states given on the command line or in a CSV file."""

from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path

import click
import numpy as np

from ..errors import OptionError
from .context import library_errors
from .options import format_option, given, interp_option, table_path_argument

QUANTITIES = ("torque", "gravity", "mass-matrix", "coriolis", "coriolis-matrix")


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
    states = np.zeros((len(rows), 3 * n))  # q only, or q and qd: the rest at rest, as --qd and --qdd default
    for line, row in enumerate(rows, start=1):
        if len(row) not in (n, 2 * n, 3 * n):
            raise OptionError(
                f"{path}:{line}: {len(row)} values but a state of dof={n} has {n}, {2 * n} or {3 * n} "
                f"(q1..q{n}[, qd1..qd{n}[, qdd1..qdd{n}]]; the others 0)"
            )
        try:
            states[line - 1, : len(row)] = [float(c) for c in row]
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
    bounded[t.bounded_joints] = True  # a plan's or computed form's periodic joints: its bound holds in the range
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
@table_path_argument
@click.option("--q", "q", metavar="Q1,...,Qn", help="Joint positions [rad or m], all joints.")
@click.option("--qd", metavar="V1,...,Vn", help="Joint velocities [rad/s or m/s]; default 0.")
@click.option("--qdd", metavar="A1,...,An", help="Joint accelerations [rad/s² or m/s²]; default 0.")
@click.option("--states", type=click.Path(path_type=Path), default=None,
              help="CSV, one state per row: q1..qn[, qd1..qdn[, qdd1..qddn]] (missing velocities and "
                   "accelerations are 0); a first row of column names and lines starting with # are skipped "
                   "('-': stdin).")
@interp_option("How a grid table interpolates between nodes (plans and computed forms are exact).")
@click.option("--quantity", type=click.Choice(QUANTITIES), default="torque", show_default=True,
              help="What to evaluate: the torque, or one part of it: gravity G(q), the mass matrix M(q), the "
                   "Coriolis vector c(q, qd) or the Coriolis (Christoffel) matrix C(q, qd); matrices print "
                   "n*n values a row, row-major.")
@format_option(("csv", "json"))
@library_errors
def eval_(table: Path, q, qd, qdd, states, interp: str, quantity: str, fmt: str) -> None:
    """Torques [N·m or N] from TABLE, or another part of the dynamics (--quantity): one CSV row
    per state, on stdout.

    \b
    Examples:
      cstab eval ur5.h5 --q 0,-1,1,0,1,0                  # gravity torques (qd, qdd default 0)
      cstab eval ur5.h5 --q 0,-1,1,0,1,0 --qd 0,1,0,0,0,0 --qdd 1,0,0,0,0,0
      cstab eval ur5.h5 --q 0,-1,1,0,1,0 --quantity mass-matrix
      cstab eval ur5.h5 --states states.csv --interp nearest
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
    outside = _outside(t, q, qd, qdd)
    if outside:
        click.echo(f"warning: {outside} of {len(data)} states lie outside the joint ranges or the velocity and "
                   "acceleration bounds; the error bound does not cover them", err=True)
    mode = t.mode(interp if given("interp") else None)  # a plan or computed form has no interpolation to choose
    part = quantity.replace("-", "_")
    if part == "torque":
        values = t.torque(q, qd, qdd, mode)
    else:
        values = t.part(part, q, qd, mode)
    if fmt == "json":
        click.echo(json.dumps({"joints": t.joint_names, "interp": mode, "quantity": part, part: values.tolist()}))
    else:
        for row in values.reshape(len(values), -1):
            click.echo(",".join(repr(float(x)) for x in row))

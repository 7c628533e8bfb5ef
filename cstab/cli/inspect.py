"""`cstab inspect`: what a table, plan or computed form holds, as text or JSON."""

from __future__ import annotations

from pathlib import Path

import click

from .context import library_errors, to_json
from .options import format_option, table_path_argument


@click.command(short_help="Summarize a table, plan or computed form.")
@table_path_argument
@format_option(("text", "json"), "text, or json (schemas/inspect.schema.json).")
@library_errors
def inspect(table: Path, fmt: str) -> None:
    """Summarize TABLE (an HDF5 file from `cstab build`): robot, grid or form, dropped joints,
    coefficients, error bound, bytes.

    \b
    Examples:
      cstab inspect ur5.h5
      cstab inspect ur5.h5 --format json
    """
    from ..files.hdf5 import read
    from ..files.summary import summary, summary_text

    t = read(table)
    click.echo(to_json(summary(t)) if fmt == "json" else summary_text(t))

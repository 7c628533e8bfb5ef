"""The one CSV convention of cstab's inputs and outputs (schemas/csv.md).

Every CSV cstab reads (`eval --states`, `fit --data`, `simulate --trajectory`) or writes
(`eval`, `excite`, `simulate --format csv`) follows one rule: an optional first row naming the
columns (any row with a cell that is not a number), lines whose first cell starts with `#`
are comments, blank lines are skipped. With a header, columns are found by name
(case-insensitive; other columns are ignored); without one, by position in the command's
documented order. The names are `t` [s], `q1..qn` [rad or m], `qd1..qdn` [rad/s or m/s],
`qdd1..qddn` [rad/s² or m/s²] and `tau1..taun` [N·m or N].
"""

from __future__ import annotations

import csv
import io
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataError, quantity_of


def names(prefix: str, n: int) -> list[str]:
    """`q1..qn` style column names."""
    return [f"{prefix}{i}" for i in range(1, n + 1)]


@dataclass(frozen=True)
class Rows:
    """A CSV file's numbers, its header (lower case) if it had one, and each row's line number."""

    path: str
    header: list[str] | None
    data: np.ndarray  # (rows, columns)
    lines: list[int]  # 1-based line of each row in the file

    def has(self, *columns: str) -> bool:
        return self.header is not None and all(c in self.header for c in columns)

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.header.index(name)]

    def block(self, prefix: str, n: int) -> np.ndarray:
        """(rows, n) of the columns PREFIX1..PREFIXn, by name."""
        return np.stack([self.column(c) for c in names(prefix, n)], axis=1)


def _numeric(row: list[str]) -> bool:
    try:
        [float(c) for c in row]
    except ValueError:
        return False
    return True


def _either(widths) -> str:
    return ", ".join(map(str, widths[:-1])) + " or " + str(widths[-1]) if len(widths) > 1 else str(widths[0])


def read_rows(path: Path | str, option: str, widths: tuple[int, ...] | None = None, layout: str = "") -> Rows:
    """The rows of CSV `path` ('-': stdin) as numbers, every row as wide as the first (the header's
    names, or one of `widths` values without a header, `layout` saying which). One-line DataErrors name the file and
    line."""
    text = sys.stdin.read() if str(path) == "-" else _read_text(Path(path), option)
    rows = [(k, r) for k, r in enumerate(csv.reader(io.StringIO(text)), start=1)
            if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    header, header_line = None, 0
    if rows and not _numeric(rows[0][1]):
        header, header_line = [c.strip().lower() for c in rows[0][1]], rows[0][0]
        rows = rows[1:]
    if not rows:
        raise DataError(f" {path}: no rows of numbers", quantity_of(option))
    width = len(header) if header is not None else len(rows[0][1])
    if header is None and widths is not None and width not in widths:
        raise DataError(f"{path}:{rows[0][0]}: {width} values (expected {_either(widths)}{layout})")
    data = np.empty((len(rows), width))
    for k, (line, row) in enumerate(rows):
        if len(row) != width:
            under = f"under {width} column names" if header is not None else f"where line {rows[0][0]} has {width}"
            raise DataError(f"{path}:{line}: {len(row)} values {under}")
        try:
            data[k] = [float(c) for c in row]
        except ValueError:
            raise DataError(f"{path}:{line}: not all values are numbers") from None
    if header is not None and len(set(header)) != len(header):
        raise DataError(f"{path}:{header_line}: a column name is repeated in the header")
    bad = ~np.isfinite(data)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        what = header[c] if header is not None else f"column {c + 1}"
        raise DataError(f"{path}:{rows[r][0]}: {what} is {data[r, c]} ({int(bad.any(axis=1).sum())} rows with NaN "
                        "or infinity); drop or interpolate them first")
    return Rows(str(path), header, data, [line for line, _ in rows])


def _read_text(path: Path, option: str) -> str:
    try:
        return path.read_text()
    except FileNotFoundError:
        raise DataError(f" {path}: no such file", quantity_of(option)) from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise DataError(f" {path}: cannot be read ({exc.__class__.__name__})", quantity_of(option)) from None


def csv_text(header: list[str], rows: np.ndarray) -> str:
    """A header row and rows of numbers, each written exactly (repr: round-trips float64)."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([repr(float(x)) for x in row])
    return out.getvalue()

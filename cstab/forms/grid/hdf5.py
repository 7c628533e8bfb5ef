"""The grid table's part of an HDF5 file (schemas/table.schema.json): axes, the coefficient
status, certified and measured errors, and the data array (memory-mapped on reading)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import TableError
from ...files.hdf5 import dataset, group, mapped, write_coefficients
from ...reduce.economies import TABULATED
from .axes import Axis, Grid
from .table import Table


def write(t: Table, f) -> None:
    write_coefficients(f, t)
    f.attrs["dtype"] = t.data.dtype.name
    for mode in sorted(t.certified):
        dataset(f["joints"], f"certified_{mode}", t.certified[mode], np.float64)
    for mode in sorted(t.coefficient_bounds):
        dataset(f["coefficients"], f"certified_{mode}", t.coefficient_bounds[mode], np.float64)
        dataset(f["joints"], f"measured_{mode}", t.measured.get(mode, [np.nan] * t.dof), np.float64)
    g = group(f, "grid")
    axes = t.grid.axes
    dataset(g, "joint", [a.joint for a in axes], np.int64)
    dataset(g, "lower", [a.lower for a in axes], np.float64)
    dataset(g, "upper", [a.upper for a in axes], np.float64)
    dataset(g, "nodes", [a.nodes for a in axes], np.int64)
    dataset(g, "periodic", [a.periodic for a in axes], np.uint8)
    mask = np.zeros((len(t.ids), t.dof), np.uint8)
    mask[np.ix_(t.status == TABULATED, t.grid.joints)] = 1
    dataset(f["coefficients"], "index_joints", mask, np.uint8)
    dataset(f, "data", t.data, t.data.dtype)


def read(f, path: Path, common: dict) -> Table:
    g = f["grid"]
    axes = tuple(
        Axis(int(jt), float(lo), float(hi), int(nodes), bool(per))
        for jt, lo, hi, nodes, per in zip(
            g["joint"][()], g["lower"][()], g["upper"][()], g["nodes"][()], g["periodic"][()]
        )
    )
    j = f["joints"]
    c = f["coefficients"]
    table = Table(
        grid=Grid(axes),
        status=c["status"][()].astype(np.int64),
        constant=c["constant"][()],
        cost=c["cost"][()],
        data=mapped(f["data"], path),
        certified={m: j[f"certified_{m}"][()] for m in ("cubic", "linear", "nearest") if f"certified_{m}" in j},
        measured={m: j[f"measured_{m}"][()].tolist() for m in ("cubic", "linear", "nearest") if f"measured_{m}" in j},
        coefficient_bounds={m: c[f"certified_{m}"][()] for m in ("cubic", "linear", "nearest") if f"certified_{m}" in c},
        **common,
    )
    n = table.dof
    if not (np.array_equal(c["id"][()], table.ids) and table.data.shape == Grid(axes).shape + (table.counts["kept"],)):
        raise TableError(f"{path}: inconsistent table (coefficient list or data shape does not match dof={n})")
    return table

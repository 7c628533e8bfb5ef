"""A gains table as HDF5 (schemas/gains.schema.json): the robot's provenance and joints as every
cstab file has them, then the grid, the weights, K at the nodes and what the build measured.
Same table, same bytes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ...files.hdf5 import dataset, group, strings, write_robot
from ...files.output import atomic_path
from ...model.robots import Joint
from ...reduce.economies import DroppedJoint
from ..base import Provenance
from ..grid.axes import Axis, Grid
from .lqr import Weights
from .table import GainTable


def write(t: GainTable, path: Path, force: bool = False) -> None:
    """`t` to `path`, atomically (an existing file only with force)."""
    import h5py

    with atomic_path(Path(path), force) as tmp, h5py.File(tmp, "w", track_order=False) as f:
        _write(t, f)


def _write(t: GainTable, f) -> None:
    write_robot(f, t)
    d = group(f, "dropped")
    dataset(d, "joint", [x.joint for x in t.dropped], np.int64)
    dataset(d, "reason", [x.reason for x in t.dropped], "str")
    g = group(f, "grid")
    dataset(g, "joint", [a.joint for a in t.grid.axes], np.int64)
    dataset(g, "lower", [a.lower for a in t.grid.axes], np.float64)
    dataset(g, "upper", [a.upper for a in t.grid.axes], np.float64)
    dataset(g, "nodes", [a.nodes for a in t.grid.axes], np.int64)
    dataset(g, "periodic", [a.periodic for a in t.grid.axes], np.uint8)
    w = group(f, "weights")
    w.attrs["torque_share"] = t.weights.torque_share
    dataset(w, "position_error", t.weights.position_error, np.float64)
    dataset(w, "velocity_error", t.weights.velocity_error, np.float64)
    dataset(w, "torque", t.weights.torque, np.float64)
    dataset(f, "gains", t.data, np.float64)
    m = group(f, "measured")
    for key in ("states", "seed", "target", "margin", "chosen", "budget", "finest"):
        if key in t.measured:
            m.attrs[key] = t.measured[key]
    if "row_error" in t.measured:
        dataset(m, "row_error", t.measured["row_error"], np.float64)


def read(f, path) -> GainTable:
    """The GainTable `write` wrote into the open file f."""
    j = f["joints"]
    joints = tuple(
        Joint(name=name, type=jtype, lower=float(lo), upper=float(hi), periodic=bool(per), velocity=float(vel),
              acceleration=float(acc), effort=None if np.isnan(eff) else float(eff))
        for name, jtype, lo, hi, per, vel, acc, eff in zip(
            strings(j["name"]), strings(j["type"]), j["lower"][()], j["upper"][()], j["periodic"][()],
            j["velocity"][()], j["acceleration"][()], j["effort"][()]))
    provenance = Provenance(
        robot=str(f.attrs["robot"]), source=str(f.attrs["source"]), sha256=str(f.attrs["source_sha256"]),
        parameters=json.loads(f.attrs["parameters"]), locked=json.loads(f.attrs["locked"]),
        gravity=np.asarray(f.attrs["gravity"], dtype=float), joints=joints, cstab_version=str(f.attrs["cstab_version"]))
    d = f["dropped"]
    dropped = tuple(DroppedJoint(int(k), joints[int(k)].name, reason, np.zeros(len(joints)))
                    for k, reason in zip(d["joint"][()], strings(d["reason"])))
    g = f["grid"]
    grid = Grid(tuple(Axis(int(k), float(lo), float(hi), int(nodes), bool(per)) for k, lo, hi, nodes, per in zip(
        g["joint"][()], g["lower"][()], g["upper"][()], g["nodes"][()], g["periodic"][()])))
    w = f["weights"]
    weights = Weights(w["position_error"][()], w["velocity_error"][()], w["torque"][()],
                      float(w.attrs["torque_share"]))
    m = f["measured"]
    measured = {key: (value.item() if isinstance(value, np.generic) else value) for key, value in m.attrs.items()}
    if "chosen" in measured:
        measured["chosen"] = bool(measured["chosen"])
    if "row_error" in m:
        measured["row_error"] = m["row_error"][()].tolist()
    data = f["gains"][()]
    n = len(joints)
    if data.shape != grid.shape + (n, 2 * n):
        from ...errors import TableError

        raise TableError(f"{path}: gains of shape {data.shape}, not the grid's {grid.shape} x ({n}, {2 * n})")
    return GainTable(provenance, grid, j["reference"][()], dropped, weights, data, measured)

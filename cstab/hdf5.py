"""Write and read every form as HDF5 (schemas/table.schema.json, plan.schema.json,
compute.schema.json), reproducibly."""

from __future__ import annotations

import json
from functools import singledispatch
from pathlib import Path

import numpy as np

from .computation import Computation
from .errors import TableError
from .form import Form, Provenance
from .friction import Friction
from .identification import Identification
from .grid import Axis, Grid
from .output import atomic_path
from .plan import Plan
from .program import Program
from .reduce import TABULATED, DroppedJoint
from .robots import Joint
from .spectral import Basis
from .table import Table

FORMAT = "cstab-table"
SCHEMA_VERSION = 1


def write(form: Form, path: Path, force: bool = False) -> None:
    """Write any form to `path` atomically; same form, same bytes (no timestamps)."""
    import h5py

    with atomic_path(Path(path), force) as tmp:
        with h5py.File(tmp, "w", track_order=False) as f:
            _write_common(f, form)
            _write_form(form, f)


def _group(parent, name: str):
    """A subgroup created without modification times, so files are reproducible."""
    import h5py

    gcpl = h5py.h5p.create(h5py.h5p.GROUP_CREATE)
    gcpl.set_obj_track_times(False)
    gid = h5py.h5g.create(parent.id, name.encode(), gcpl=gcpl)
    return h5py.Group(gid)


def _dataset(group, name: str, value, dtype=None) -> None:
    import h5py

    if dtype == "str":
        value = np.array(list(value), dtype=h5py.string_dtype("utf-8"))
    group.create_dataset(name, data=np.asarray(value, dtype=dtype if dtype != "str" else None), track_times=False)


def _write_common(f, t: Form) -> None:
    """Root attributes, joints and dropped joints: what every form has."""
    f.attrs["format"] = FORMAT
    f.attrs["kind"] = t.kind
    f.attrs["schema_version"] = SCHEMA_VERSION
    f.attrs["cstab_version"] = t.cstab_version
    f.attrs["robot"] = t.robot
    f.attrs["source"] = t.source
    f.attrs["source_sha256"] = t.sha256
    f.attrs["parameters"] = json.dumps(t.parameters, sort_keys=True)
    f.attrs["locked"] = json.dumps(t.locked, sort_keys=True)
    f.attrs["gravity"] = np.asarray(t.gravity, dtype=np.float64)
    f.attrs["dof"] = t.dof
    f.attrs["tolerance"] = t.tolerance_spec
    j = _group(f, "joints")
    _dataset(j, "name", t.joint_names, "str")
    _dataset(j, "type", [x.type for x in t.joints], "str")
    for key in ("lower", "upper", "velocity", "acceleration"):
        _dataset(j, key, [getattr(x, key) for x in t.joints], np.float64)
    _dataset(j, "periodic", [x.periodic for x in t.joints], np.uint8)
    _dataset(j, "effort", [np.nan if x.effort is None else x.effort for x in t.joints], np.float64)
    _dataset(j, "reference", t.reference, np.float64)
    _dataset(j, "tolerance", t.tolerance, np.float64)
    _dataset(j, "error_bound", t.error_bound, np.float64)
    if t.provenance.friction is not None:
        _write_friction(f, t.provenance.friction)
    if t.provenance.identified is not None:
        _write_fit(f, t.provenance.identified)


def _write_friction(f, fr: Friction) -> None:
    g = _group(f, "friction")
    for key in ("viscous", "coulomb", "offset", "smoothing"):
        _dataset(g, key, getattr(fr, key), np.float64)


def _write_fit(f, fit: Identification) -> None:
    """The identification record: the prior, the data, the residuals, the excitation."""
    g = _group(f, "fit")
    g.attrs["prior"] = json.dumps(fit.prior, sort_keys=True)
    g.attrs["prior_sha256"] = fit.prior_sha256
    g.attrs["log"] = fit.log
    g.attrs["filtering"] = fit.filtering
    g.attrs["holdout"] = fit.holdout
    g.attrs["rows"] = json.dumps(fit.rows, sort_keys=True)
    g.attrs["base_parameters"] = fit.base_parameters
    g.attrs["condition"] = fit.condition
    _dataset(g, "parameters", fit.parameters, np.float64)
    for key in sorted(fit.rms):
        _dataset(g, f"rms_{key}", fit.rms[key], np.float64)
    _dataset(g, "unexcited", fit.unexcited, "str")


def _read_friction(f) -> Friction | None:
    if "friction" not in f:
        return None
    g = f["friction"]
    return Friction(*(g[key][()] for key in ("viscous", "coulomb", "offset", "smoothing")))


def _read_fit(f, friction: Friction | None) -> Identification | None:
    if "fit" not in f:
        return None
    g = f["fit"]
    return Identification(
        prior=json.loads(g.attrs["prior"]), prior_sha256=str(g.attrs["prior_sha256"]), parameters=g["parameters"][()],
        friction=friction, log=str(g.attrs["log"]), filtering=str(g.attrs["filtering"]),
        holdout=float(g.attrs["holdout"]), rows=json.loads(g.attrs["rows"]),
        rms={key[4:]: g[key][()].tolist() for key in g if key.startswith("rms_")},
        base_parameters=int(g.attrs["base_parameters"]), condition=float(g.attrs["condition"]),
        unexcited=_strings(g["unexcited"]),
    )


def _write_dropped(f, t: Form) -> None:
    d = _group(f, "dropped")
    _dataset(d, "joint", [x.joint for x in t.dropped], np.int64)
    _dataset(d, "reason", [x.reason for x in t.dropped], "str")
    _dataset(d, "bound", np.array([x.bound for x in t.dropped]).reshape(len(t.dropped), t.dof), np.float64)


def _write_coefficients(f, t: Form) -> None:
    """Coefficient status, constants and costs (grid tables and plans), then dropped joints."""
    c = _group(f, "coefficients")
    _dataset(c, "id", t.ids, np.int64)
    _dataset(c, "status", t.status, np.uint8)
    _dataset(c, "constant", t.constant, np.float64)
    _dataset(c, "cost", t.cost.reshape(len(t.ids), t.dof), np.float64)
    _write_dropped(f, t)


@singledispatch
def _write_form(form, f) -> None:
    raise TypeError(f"cstab cannot write a {type(form).__name__} as HDF5")


@_write_form.register
def _write_grid(t: Table, f) -> None:
    _write_coefficients(f, t)
    f.attrs["dtype"] = t.data.dtype.name
    for mode in sorted(t.certified):
        _dataset(f["joints"], f"certified_{mode}", t.certified[mode], np.float64)
        _dataset(f["joints"], f"measured_{mode}", t.measured.get(mode, [np.nan] * t.dof), np.float64)
    g = _group(f, "grid")
    axes = t.grid.axes
    _dataset(g, "joint", [a.joint for a in axes], np.int64)
    _dataset(g, "lower", [a.lower for a in axes], np.float64)
    _dataset(g, "upper", [a.upper for a in axes], np.float64)
    _dataset(g, "nodes", [a.nodes for a in axes], np.int64)
    _dataset(g, "periodic", [a.periodic for a in axes], np.uint8)
    mask = np.zeros((len(t.ids), t.dof), np.uint8)
    mask[np.ix_(t.status == TABULATED, t.grid.joints)] = 1
    _dataset(f["coefficients"], "index_joints", mask, np.uint8)
    _dataset(f, "data", t.data, t.data.dtype)


@_write_form.register
def _write_plan(p: Plan, f) -> None:
    _write_coefficients(f, p)
    c = f["coefficients"]
    _dataset(c, "storage", p.storage, "str")
    _dataset(c, "scale", p.scale, np.float64)
    mask = np.zeros((len(p.ids), p.dof), np.uint8)
    for coef, row in zip(p.term_coefficient, p.term_alpha):
        for axis, basis in enumerate(p.bases):
            if p.alpha[row, axis]:
                mask[coef, list(basis.joints)] = 1
    _dataset(c, "index_joints", mask, np.uint8)
    g = _group(f, "plan")
    g_bases = p.bases
    _dataset(g, "basis_joint", [b.joint for b in g_bases], np.int64)
    _dataset(g, "basis_kind", [b.kind for b in g_bases], "str")
    _dataset(g, "basis_degree", [b.degree for b in g_bases], np.int64)
    _dataset(g, "basis_lower", [b.lower for b in g_bases], np.float64)
    _dataset(g, "basis_upper", [b.upper for b in g_bases], np.float64)
    sums = np.zeros((len(g_bases), p.dof), np.uint8)
    for row, b in enumerate(g_bases):
        sums[row, list(b.joints)] = 1
    _dataset(g, "basis_sum", sums, np.uint8)
    _dataset(g, "alpha", p.alpha.reshape(len(p.alpha), len(g_bases)), np.uint8)
    _dataset(g, "term_coefficient", p.term_coefficient, np.int64)
    _dataset(g, "term_alpha", p.term_alpha, np.int64)
    _dataset(g, "term_value", p.value, np.float64)
    _dataset(g, "measured_samples", p.measured.get("samples", [np.nan] * p.dof), np.float64)
    _dataset(g, "measured_held_out", p.measured.get("held_out", [np.nan] * p.dof), np.float64)


@_write_form.register
def _write_compute(c: Computation, f) -> None:
    _write_dropped(f, c)
    f.attrs["frames"] = c.frames
    g = _group(f, "compute")
    prog = c.program
    g.attrs["n_inputs"] = prog.n_inputs
    _dataset(g, "op", prog.op, np.uint8)
    _dataset(g, "arg0", prog.arg0, np.int32)
    _dataset(g, "arg1", prog.arg1, np.int32)
    _dataset(g, "constants", prog.constants, np.float64)
    _dataset(g, "outputs", prog.outputs, np.int32)
    _dataset(g, "offsets", c.offsets, np.float64)
    _dataset(g, "inertial", c.inertial.reshape(c.dof, -1), np.float64)
    _dataset(g, "pruned", c.pruned.reshape(c.dof, -1), np.uint8)
    _dataset(g, "pruning_cost", c.pruning_cost, np.float64)
    for real in sorted(c.rounding):
        _dataset(g, f"rounding_{real}", c.rounding[real], np.float64)
    _dataset(g, "measured_samples", c.measured.get("samples", [np.nan] * c.dof), np.float64)
    _dataset(g, "measured_held_out", c.measured.get("held_out", [np.nan] * c.dof), np.float64)


def read(path: Path) -> Form:
    """Read a table written by `write`, with one-line errors for anything else."""
    import h5py

    path = Path(path)
    if not path.exists():
        raise TableError(f"{path}: no such file")
    if path.is_dir():
        raise TableError(f"{path}: is a directory, not a table")
    try:
        is_hdf5 = h5py.is_hdf5(str(path))
    except OSError as exc:
        raise TableError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if not is_hdf5:
        raise TableError(f"{path}: not an HDF5 file (cstab tables are written by `cstab build`)")
    try:
        with h5py.File(path, "r") as f:
            return _read(f, path)
    except TableError:
        raise
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise TableError(f"{path}: truncated or corrupt table ({exc})") from None


def _read(f, path: Path) -> Form:
    if f.attrs.get("format") != FORMAT:
        raise TableError(f"{path}: an HDF5 file, but not a cstab table (no format={FORMAT!r} attribute)")
    version = int(f.attrs.get("schema_version", -1))
    if version > SCHEMA_VERSION:
        raise TableError(
            f"{path}: written with table schema {version} by a newer cstab; this cstab reads "
            f"schema {SCHEMA_VERSION} (upgrade cstab)"
        )
    if version < 1:
        raise TableError(f"{path}: bad schema_version {version}")
    kind = f.attrs.get("kind", "grid")
    if kind not in READERS:
        raise TableError(f"{path}: unknown table kind {kind!r} (this cstab reads {', '.join(READERS)})")
    j = f["joints"]
    effort = j["effort"][()]
    joints = tuple(
        Joint(name=name, type=jtype, lower=float(lo), upper=float(hi), periodic=bool(per), velocity=float(vel),
              acceleration=float(acc), effort=None if np.isnan(eff) else float(eff))
        for name, jtype, lo, hi, per, vel, acc, eff in zip(
            _strings(j["name"]), _strings(j["type"]), j["lower"][()], j["upper"][()],
            j["periodic"][()], j["velocity"][()], j["acceleration"][()], effort,
        )
    )
    friction = _read_friction(f)
    provenance = Provenance(
        robot=str(f.attrs["robot"]), source=str(f.attrs["source"]), sha256=str(f.attrs["source_sha256"]),
        parameters=json.loads(f.attrs["parameters"]), locked=json.loads(f.attrs["locked"]),
        gravity=np.asarray(f.attrs["gravity"], dtype=float), joints=joints,
        cstab_version=str(f.attrs["cstab_version"]), friction=friction, identified=_read_fit(f, friction),
    )
    common = {"provenance": provenance, "reference": j["reference"][()], "dropped": _dropped(f, joints),
              "tolerance": j["tolerance"][()], "tolerance_spec": str(f.attrs["tolerance"])}
    return READERS[kind](f, path, common)


def _strings(dataset) -> list[str]:
    return [s.decode() if isinstance(s, bytes) else str(s) for s in dataset[()]]


def _read_grid(f, path: Path, common: dict) -> Table:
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
        data=_mapped(f["data"], path),
        certified={m: j[f"certified_{m}"][()] for m in ("cubic", "linear", "nearest") if f"certified_{m}" in j},
        measured={m: j[f"measured_{m}"][()].tolist() for m in ("cubic", "linear", "nearest") if f"measured_{m}" in j},
        **common,
    )
    n = table.dof
    if not (np.array_equal(c["id"][()], table.ids) and table.data.shape == Grid(axes).shape + (table.counts["kept"],)):
        raise TableError(f"{path}: inconsistent table (coefficient list or data shape does not match dof={n})")
    return table


def _read_plan(f, path: Path, common: dict) -> Plan:
    g = f["plan"]
    n = len(common["provenance"].joints)
    sums = g["basis_sum"][()].reshape(len(g["basis_joint"]), n)
    bases = tuple(
        Basis(int(jt), kind, int(deg), float(lo), float(hi),
              tuple(int(x) for x in np.flatnonzero(row)) if row.sum() > 1 else ())
        for jt, kind, deg, lo, hi, row in zip(g["basis_joint"][()], _strings(g["basis_kind"]), g["basis_degree"][()],
                                              g["basis_lower"][()], g["basis_upper"][()], sums)
    )
    c = f["coefficients"]
    return Plan(
        bases=bases, alpha=g["alpha"][()].astype(np.int64).reshape(len(g["alpha"]), len(bases)),
        term_coefficient=g["term_coefficient"][()], term_alpha=g["term_alpha"][()], value=g["term_value"][()],
        storage=_strings(c["storage"]), scale=c["scale"][()], cost=c["cost"][()],
        measured={"samples": g["measured_samples"][()].tolist(), "held_out": g["measured_held_out"][()].tolist()},
        **common,
    )


def _mapped(dataset, path: Path) -> np.ndarray:
    """A contiguous, uncompressed dataset (what `write` makes) mapped from the file, so that
    inspect and eval read only the rows they touch; anything else is read whole."""
    offset = dataset.id.get_offset()
    if offset is None or dataset.chunks is not None or dataset.compression is not None or not dataset.size:
        return dataset[()]
    return np.memmap(path, dtype=dataset.dtype, mode="r", offset=offset, shape=dataset.shape)


def _dropped(f, joints) -> tuple[DroppedJoint, ...]:
    d = f["dropped"]
    return tuple(DroppedJoint(int(jt), joints[int(jt)].name, reason, np.asarray(bound))
                 for jt, reason, bound in zip(d["joint"][()], _strings(d["reason"]), d["bound"][()]))


def _read_compute(f, path: Path, common: dict) -> Computation:
    g = f["compute"]
    n = len(common["provenance"].joints)
    program = Program(n_inputs=int(g.attrs["n_inputs"]), op=g["op"][()], arg0=g["arg0"][()], arg1=g["arg1"][()],
                      constants=g["constants"][()], outputs=g["outputs"][()])
    if program.n_inputs != 4 * n or np.any(program.op > 3) or len({len(program.op), len(program.arg0),
                                                                   len(program.arg1)}) != 1:
        raise TableError(f"{path}: inconsistent computed form (program does not fit dof={n})")
    return Computation(
        program=program,
        frames=str(f.attrs["frames"]), offsets=g["offsets"][()], inertial=g["inertial"][()].reshape(n, -1),
        pruned=g["pruned"][()].reshape(n, -1).astype(bool), pruning_cost=g["pruning_cost"][()],
        rounding={real: g[f"rounding_{real}"][()] for real in ("double", "float")},
        measured={"samples": g["measured_samples"][()].tolist(), "held_out": g["measured_held_out"][()].tolist()},
        **common,
    )


READERS = {"grid": _read_grid, "plan": _read_plan, "compute": _read_compute}  # by the file's `kind` attribute


def describe(path: Path) -> dict:
    """The file's structure as plain data (attributes, datasets' dtype and shape), for schema checks."""
    import h5py

    out: dict = {"attrs": {}, "groups": {}, "datasets": {}}

    def attrs(obj) -> dict:
        res = {}
        for key, value in obj.attrs.items():
            if isinstance(value, bytes):
                value = value.decode()
            res[key] = value.tolist() if isinstance(value, np.ndarray) else (
                value.item() if isinstance(value, np.generic) else value
            )
        return res

    def visit(name: str, obj) -> None:
        if isinstance(obj, h5py.Dataset):
            kind = "string" if h5py.check_string_dtype(obj.dtype) else obj.dtype.name
            out["datasets"][name] = {"dtype": kind, "shape": list(obj.shape)}
        else:
            out["groups"][name] = attrs(obj)

    with h5py.File(path, "r") as f:
        out["attrs"] = attrs(f)
        f.visititems(visit)
    return out

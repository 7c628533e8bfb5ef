"""Write and read every form as HDF5 (schemas/table.schema.json, plan.schema.json,
compute.schema.json), reproducibly.

This module writes and reads what every form shares (the robot's provenance, joints, dropped
joints, friction and fit record) and the helpers the forms' own parts use; each form family
registers its part (cstab/forms/<family>/hdf5.py) with `register`.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from functools import singledispatch
from pathlib import Path

import numpy as np

from ..errors import TableError
from ..forms import load_families
from ..forms.base import Form, Provenance
from ..model.friction import Friction
from ..model.identification import Identification
from ..model.robots import Joint
from ..reduce.economies import DroppedJoint
from .output import atomic_path

FORMAT = "cstab-table"
SCHEMA_VERSION = 1


def write(form: Form, path: Path, force: bool = False) -> None:
    """Write any form to `path` atomically; same form, same bytes (no timestamps)."""
    import h5py

    load_families()
    with atomic_path(Path(path), force) as tmp:
        with h5py.File(tmp, "w", track_order=False) as f:
            _write_all(f, form)


_FRAMES: list = []  # (write(group, kinematics), read(group, path, joints)) of the frames (computed/kinematics)


def register_frames(write: Callable, read: Callable) -> None:
    """How the frames a form carries (form.kinematics) are written into, and read from, the group `frames`."""
    _FRAMES[:] = [(write, read)]


def _write_all(f, form: Form) -> None:
    """A form into a file or group: the common part, the family's, its frames, and a grid's or
    plan's payload point forms, each laid out the same way in payload_basis/<j>."""
    _write_common(f, form)
    _write_form.dispatch(type(form))(form, f)
    if form.kinematics is not None:
        _FRAMES[0][0](group(f, "frames"), form.kinematics)
    basis = form.payload_basis
    if basis is not None:
        g = group(f, "payload_basis")
        write_payload_spec(g, basis.spec)
        for part in sorted(basis.magnitude):
            dataset(g, f"magnitude_{part}", basis.magnitude[part], np.float64)
            dataset(g, f"point_magnitude_{part}", basis.point_magnitude[part], np.float64)
        for j, point in enumerate(basis.forms):
            _write_all(group(g, str(j)), point)


def group(parent, name: str):
    """A subgroup created without modification times, so files are reproducible."""
    import h5py

    gcpl = h5py.h5p.create(h5py.h5p.GROUP_CREATE)
    gcpl.set_obj_track_times(False)
    gid = h5py.h5g.create(parent.id, name.encode(), gcpl=gcpl)
    return h5py.Group(gid)


def dataset(group, name: str, value, dtype=None) -> None:
    import h5py

    if dtype == "str":
        value = np.array(list(value), dtype=h5py.string_dtype("utf-8"))
    group.create_dataset(name, data=np.asarray(value, dtype=dtype if dtype != "str" else None), track_times=False)


def write_payload_spec(g, spec) -> None:
    """A payload's LINK and box (model.payload.PayloadSpec) as a group's attributes and datasets."""
    g.attrs["frame"], g.attrs["joint"] = spec.frame, spec.joint
    g.attrs["max_mass"], g.attrs["radius"] = spec.max_mass, spec.radius
    dataset(g, "rotation", spec.rotation, np.float64)
    dataset(g, "translation", spec.translation, np.float64)


def read_payload_spec(g):
    """The PayloadSpec `write_payload_spec` wrote into group g."""
    from ..model.payload import PayloadSpec

    return PayloadSpec(str(g.attrs["frame"]), int(g.attrs["joint"]), g["rotation"][()], g["translation"][()],
                       float(g.attrs["max_mass"]), float(g.attrs["radius"]))


def write_robot(f, t):
    """Root attributes (format, kind, versions, the robot and its source) and the joints group
    (names, types, limits, reference): what every file of a robot has, a form's or a gains
    table's (forms/gains/hdf5.py). Returns the joints group."""
    f.attrs["format"] = FORMAT
    f.attrs["kind"] = t.kind
    f.attrs["schema_version"] = SCHEMA_VERSION
    f.attrs["cstab_version"] = t.cstab_version
    f.attrs["robot"] = t.robot
    f.attrs["source"] = t.source
    f.attrs["source_sha256"] = t.sha256
    f.attrs["parameters"] = json.dumps(t.parameters, sort_keys=True)
    f.attrs["locked"] = json.dumps(t.locked, sort_keys=True)
    f.attrs["gravity"] = np.asarray(t.gravity_vector, dtype=np.float64)
    f.attrs["dof"] = t.dof
    if getattr(t, "eigenvalue_floor", None) is not None:  # a form's (a gain table has none)  # [kg·m² or kg] the exact M's derived lambda_min lower bound (forms/definite/)
        f.attrs["mass_matrix_floor"] = float(t.eigenvalue_floor)
    if getattr(t, "node_floor", None) is not None:  # [kg·m² or kg] a grid's least node eigenvalue, rounding taken off
        f.attrs["mass_matrix_node_floor"] = float(t.node_floor)
    j = group(f, "joints")
    dataset(j, "name", t.joint_names, "str")
    dataset(j, "type", [x.type for x in t.joints], "str")
    for key in ("lower", "upper", "velocity", "acceleration"):
        dataset(j, key, [getattr(x, key) for x in t.joints], np.float64)
    dataset(j, "periodic", [x.periodic for x in t.joints], np.uint8)
    dataset(j, "effort", [np.nan if x.effort is None else x.effort for x in t.joints], np.float64)
    dataset(j, "reference", t.reference, np.float64)
    return j


def _write_common(f, t: Form) -> None:
    """Root attributes, joints and dropped joints: what every form has."""
    j = write_robot(f, t)
    f.attrs["tolerance"] = t.tolerance_spec
    dataset(j, "tolerance", t.tolerance, np.float64)
    dataset(j, "error_bound", t.error_bound, np.float64)
    if t.provenance.friction is not None:
        _write_friction(f, t.provenance.friction)
    if t.provenance.identified is not None:
        _write_fit(f, t.provenance.identified)


def _write_friction(f, fr: Friction) -> None:
    g = group(f, "friction")
    for key in ("viscous", "coulomb", "offset", "smoothing"):
        dataset(g, key, getattr(fr, key), np.float64)


def _write_fit(f, fit: Identification) -> None:
    """The identification record: the prior, the data, the residuals, the excitation."""
    g = group(f, "fit")
    g.attrs["prior"] = json.dumps(fit.prior, sort_keys=True)
    g.attrs["prior_sha256"] = fit.prior_sha256
    g.attrs["log"] = fit.log
    g.attrs["filtering"] = fit.filtering
    g.attrs["holdout"] = fit.holdout
    g.attrs["rows"] = json.dumps(fit.rows, sort_keys=True)
    g.attrs["base_parameters"] = fit.base_parameters
    g.attrs["condition"] = fit.condition
    dataset(g, "parameters", fit.parameters, np.float64)
    for key in sorted(fit.rms):
        dataset(g, f"rms_{key}", fit.rms[key], np.float64)
    dataset(g, "unexcited", fit.unexcited, "str")
    if fit.payload is not None:
        g.attrs["payload"] = json.dumps(fit.payload, sort_keys=True)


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
        unexcited=strings(g["unexcited"]),
        payload=json.loads(g.attrs["payload"]) if "payload" in g.attrs else None,
    )


def write_dropped(f, t: Form) -> None:
    d = group(f, "dropped")
    dataset(d, "joint", [x.joint for x in t.dropped], np.int64)
    dataset(d, "reason", [x.reason for x in t.dropped], "str")
    dataset(d, "bound", np.array([x.bound for x in t.dropped]).reshape(len(t.dropped), t.dof), np.float64)


def write_coefficients(f, t: Form) -> None:
    """Coefficient status, constants and costs (grid tables and plans), then dropped joints."""
    c = group(f, "coefficients")
    dataset(c, "id", t.ids, np.int64)
    dataset(c, "status", t.status, np.uint8)
    dataset(c, "constant", t.constant, np.float64)
    dataset(c, "cost", t.cost.reshape(len(t.ids), t.dof), np.float64)
    write_dropped(f, t)


_write_form = singledispatch(lambda form, f: _unwritable(form))
READERS: dict[str, Callable] = {}  # by the file's `kind` attribute, in the order the forms registered


def register(cls: type, kind: str, write: Callable, read: Callable) -> None:
    """The HDF5 part of the form class `cls`, whose files say `kind`: `write(form, f)` adds the form's
    own groups and datasets to the open file `f` (the common part is written already), and
    `read(f, path, common) -> form` builds it from them and `common`, the keyword arguments every
    form takes (provenance, reference, dropped, tolerance, tolerance_spec)."""
    _write_form.register(cls, write)
    READERS[kind] = read


FILE_READERS: dict[str, Callable] = {}  # kinds that are no form (forms/gains): read(f, path) reads the whole file


def register_file(kind: str, read: Callable) -> None:
    """The reader of files whose `kind` is no form's (a gains table): `read(f, path)` builds what the
    open file `f` holds from all of it."""
    FILE_READERS[kind] = read


def _unwritable(form):
    raise TypeError(f"cstab cannot write a {type(form).__name__} as HDF5")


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
        if path.suffix.lower() in (".h", ".hpp", ".c"):
            raise TableError(f"{path}: a C header, for firmware; inspect and eval read the HDF5 form (cstab build "
                             f"... -o {path.with_suffix('.h5').name})")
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
    load_families()
    if kind in FILE_READERS:
        return FILE_READERS[kind](f, path)
    if kind not in READERS:
        raise TableError(f"{path}: unknown table kind {kind!r} (this cstab reads {', '.join([*READERS, *FILE_READERS])})")
    j = f["joints"]
    effort = j["effort"][()]
    joints = tuple(
        Joint(name=name, type=jtype, lower=float(lo), upper=float(hi), periodic=bool(per), velocity=float(vel),
              acceleration=float(acc), effort=None if np.isnan(eff) else float(eff))
        for name, jtype, lo, hi, per, vel, acc, eff in zip(
            strings(j["name"]), strings(j["type"]), j["lower"][()], j["upper"][()],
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
    form = READERS[kind](f, path, common)
    if "frames" in f:  # a file written before frames has none: form.kinematics stays None
        form.kinematics = _FRAMES[0][1](f["frames"], path, joints)
    if "mass_matrix_floor" in f.attrs:
        form.eigenvalue_floor = float(f.attrs["mass_matrix_floor"])
    if "mass_matrix_node_floor" in f.attrs:
        form.node_floor = float(f.attrs["mass_matrix_node_floor"])
    if "payload_basis" in f:
        from ..forms.payload import BASIS, PayloadBasis

        g = f["payload_basis"]
        spec = read_payload_spec(g)
        sizes = {key[len("magnitude_"):]: g[key][()] for key in g if key.startswith("magnitude_")}
        points = {key[len("point_magnitude_"):]: g[key][()] for key in g if key.startswith("point_magnitude_")}
        form.payload_basis = PayloadBasis(spec, tuple(_read(g[str(k)], path) for k in range(BASIS)), sizes, points)
    return form


def strings(dataset) -> list[str]:
    return [s.decode() if isinstance(s, bytes) else str(s) for s in dataset[()]]


def mapped(dataset, path: Path) -> np.ndarray:
    """A contiguous, uncompressed dataset (what `write` makes) mapped from the file, so that
    inspect and eval read only the rows they touch; anything else is read whole."""
    offset = dataset.id.get_offset()
    if offset is None or dataset.chunks is not None or dataset.compression is not None or not dataset.size:
        return dataset[()]
    return np.memmap(path, dtype=dataset.dtype, mode="r", offset=offset, shape=dataset.shape)


def _dropped(f, joints) -> tuple[DroppedJoint, ...]:
    d = f["dropped"]
    return tuple(DroppedJoint(int(jt), joints[int(jt)].name, reason, np.asarray(bound))
                 for jt, reason, bound in zip(d["joint"][()], strings(d["reason"]), d["bound"][()]))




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

"""HDF5 tables: round trip, schema agreement, reproducible bytes, refusal of other files."""

from __future__ import annotations

import json
import time

import h5py
import jsonschema
import numpy as np
import pytest
from conftest import random_states, robot, table

from cstab import load
from cstab.errors import TableError
from cstab.files import hdf5
from cstab.files.summary import summary
from cstab.reduce.target import Target
from cstab.resources import data_dir

# One worker runs this module (pytest-xdist --dist loadgroup): its grids are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("hdf5")


def schema(name: str) -> dict:
    return json.loads((data_dir("schemas") / name).read_text())


@pytest.mark.parametrize("name,dtype", [("rod3", "float64"), ("ur5", "float32"), ("rod1", "float64")])
def test_written_file_matches_the_schema(tmp_path, name, dtype):
    from cstab.forms.grid.build import build

    t, _ = build(robot(name), resolution=["3"], tolerance=Target.parse("0.1%"), dtype=dtype)
    path = tmp_path / "t.h5"
    hdf5.write(t, path)
    layout = hdf5.describe(path)
    jsonschema.validate(layout, schema("table.schema.json"))
    n, k = t.dof, t.counts["kept"]
    shapes = {key: value["shape"] for key, value in layout["datasets"].items()}
    assert shapes["data"] == list(t.grid.shape) + [k]
    assert shapes["coefficients/cost"] == [len(t.ids), n]
    assert shapes["dropped/bound"] == [len(t.dropped), n]
    assert all(shapes[f"joints/{key}"] == [n] for key in ("name", "lower", "error_bound"))
    assert layout["datasets"]["data"]["dtype"] == dtype


def test_round_trip_gives_the_same_table_and_torques(tmp_path):
    t = table("ur5", ("3",), "0.1%")
    path = tmp_path / "ur5.h5"
    hdf5.write(t, path)
    back = load(path)
    assert back.joint_names == t.joint_names and back.grid == t.grid
    assert np.array_equal(back.data, t.data) and np.array_equal(back.status, t.status)
    assert back.error_bound == pytest.approx(t.error_bound)
    assert [d.reason for d in back.dropped] == [d.reason for d in t.dropped]
    q, qd, qdd = random_states(robot("ur5"), 50, seed=11)
    assert back.torque(q, qd, qdd) == pytest.approx(t.torque(q, qd, qdd), rel=0, abs=0)


def test_provenance_is_recorded(tmp_path):
    t = table("rod3", ("4",), "0", ("m2=2",))
    path = tmp_path / "rod3.h5"
    hdf5.write(t, path)
    with h5py.File(path) as f:
        assert f.attrs["source"] == "builtin:rod3"
        assert json.loads(f.attrs["parameters"])["m2"] == 2.0
        assert len(f.attrs["source_sha256"]) == 64
        assert list(f.attrs["gravity"]) == [0.0, 0.0, -9.81]
        assert f["joints/name"].asstr()[()].tolist() == ["theta1", "theta2", "theta3"]
        assert f["dropped/reason"].asstr()[()].tolist() == ["base joint axis parallel to gravity"]


def test_same_table_same_bytes_across_time(tmp_path):
    t = table("rod3", ("4",), "0")
    hdf5.write(t, tmp_path / "a.h5")
    time.sleep(1.1)  # HDF5 object timestamps have one-second resolution
    hdf5.write(t, tmp_path / "b.h5")
    assert (tmp_path / "a.h5").read_bytes() == (tmp_path / "b.h5").read_bytes()


def test_inspect_summary_matches_its_schema():
    s = summary(table("ur5", ("3",), "0.1%"))
    jsonschema.validate(s, schema("inspect.schema.json"))
    assert s["grid"][0] == {"joint": "shoulder_lift_joint", "lower": pytest.approx(-np.pi),
                            "upper": pytest.approx(np.pi), "nodes": 3, "periodic": True}
    assert s["dropped_joints"][0]["joint"] == "shoulder_pan_joint"


def test_other_files_are_refused_with_one_line(tmp_path):
    text = tmp_path / "x.h5"
    text.write_text("hello")
    with pytest.raises(TableError, match="not an HDF5 file"):
        load(text)
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["x"] = 1
    with pytest.raises(TableError, match="not a cstab table"):
        load(other)
    good = tmp_path / "good.h5"
    hdf5.write(table("rod1", ("4",), "0"), good)
    newer = tmp_path / "newer.h5"
    newer.write_bytes(good.read_bytes())
    with h5py.File(newer, "a") as f:
        f.attrs["schema_version"] = 99
    with pytest.raises(TableError, match="newer cstab"):
        load(newer)
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(good.read_bytes()[: len(good.read_bytes()) // 2])
    with pytest.raises(TableError, match="truncated or corrupt|not an HDF5"):
        load(truncated)
    with pytest.raises(TableError, match="no such file"):
        load(tmp_path / "missing.h5")

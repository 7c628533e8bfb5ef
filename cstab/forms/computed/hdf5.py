"""The computed form's part of an HDF5 file (schemas/compute.schema.json): the straight-line
program, joint offsets, inertial parameters, pruning and rounding bounds."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import TableError
from ...files.hdf5 import dataset, group, read_payload_spec, write_dropped, write_payload_spec
from .. import parts as registry
from .computation import Computation
from .program import Program


def write(c: Computation, f) -> None:
    write_dropped(f, c)
    f.attrs["frames"] = c.frames
    g = group(f, "compute")
    g.attrs["n_inputs"] = c.program.n_inputs
    _write_program(g, c.program)
    if c.parts:
        parts = group(g, "parts")
        for part in registry.primitive()[1:]:
            h = group(parts, part)
            _write_program(h, c.parts[part])
            dataset(h, "pruning", c.part_pruning[part], np.float64)
            for real in sorted(c.part_rounding[part]):
                dataset(h, f"rounding_{real}", c.part_rounding[part][real], np.float64)
    if c.loaded:
        h = group(g, "payload")
        write_payload_spec(h, c.payload)
        for name in c.measured:
            if name.startswith("loaded_"):
                dataset(h, f"measured_{name}", c.measured[name], np.float64)
        for part in registry.loadable():
            k = group(h, part)
            _write_program(k, c.loaded[part])
            for real in sorted(c.loaded_rounding[part]):
                dataset(k, f"rounding_{real}", c.loaded_rounding[part][real], np.float64)
    dataset(g, "offsets", c.offsets, np.float64)
    dataset(g, "inertial", c.inertial.reshape(c.dof, -1), np.float64)
    dataset(g, "pruned", c.pruned.reshape(c.dof, -1), np.uint8)
    dataset(g, "pruning_cost", c.pruning_cost, np.float64)
    dataset(g, "value_cost", c.value_cost, np.float64)
    g.attrs["values_replaced"] = int(c.values_replaced)
    for real in sorted(c.rounding):
        dataset(g, f"rounding_{real}", c.rounding[real], np.float64)
    dataset(g, "measured_samples", c.measured.get("samples", [np.nan] * c.dof), np.float64)
    dataset(g, "measured_held_out", c.measured.get("held_out", [np.nan] * c.dof), np.float64)


def _write_program(g, prog: Program) -> None:
    dataset(g, "op", prog.op, np.uint8)
    dataset(g, "arg0", prog.arg0, np.int32)
    dataset(g, "arg1", prog.arg1, np.int32)
    dataset(g, "constants", prog.constants, np.float64)
    dataset(g, "outputs", prog.outputs, np.int32)


def _read_program(g, n_inputs: int, outputs: int, path: Path, what: str, payload: bool = False) -> Program:
    program = Program(n_inputs=n_inputs, op=g["op"][()], arg0=g["arg0"][()], arg1=g["arg1"][()],
                      constants=g["constants"][()], outputs=g["outputs"][()])
    n = (n_inputs - (10 if payload else 0)) // 4
    if (n_inputs - (10 if payload else 0)) % 4 or np.any(program.op > 3) or len({len(program.op), len(program.arg0), len(program.arg1)}) != 1 \
            or len(program.outputs) != outputs:
        raise TableError(f"{path}: inconsistent computed form ({what} program does not fit dof={n})")
    return program


def read(f, path: Path, common: dict) -> Computation:
    g = f["compute"]
    n = len(common["provenance"].joints)
    if int(g.attrs["n_inputs"]) != 4 * n:
        raise TableError(f"{path}: inconsistent computed form (program does not fit dof={n})")
    program = _read_program(g, 4 * n, n, path, "torque")
    sizes = {p.name: p.outputs(n) for p in registry.parts()}  # a program's outputs
    parts, pruning, rounding = {}, {}, {}
    for part in registry.primitive()[1:] if "parts" in g else ():  # files of cstab before the parts: the torque only
        h = g["parts"][part]
        parts[part] = _read_program(h, 4 * n, sizes[part], path, part)
        pruning[part] = h["pruning"][()]
        rounding[part] = {real: h[f"rounding_{real}"][()] for real in ("double", "float")}
    payload, loaded, loaded_rounding, measured = _read_payload(g, n, sizes, path)
    return Computation(
        payload=payload, loaded=loaded, loaded_rounding=loaded_rounding,
        parts=parts, part_pruning=pruning, part_rounding=rounding,
        program=program,
        frames=str(f.attrs["frames"]), offsets=g["offsets"][()], inertial=g["inertial"][()].reshape(n, -1),
        pruned=g["pruned"][()].reshape(n, -1).astype(bool), pruning_cost=g["pruning_cost"][()],
        # files of cstab before value pruning replaced none
        value_cost=g["value_cost"][()] if "value_cost" in g else np.zeros(n),
        values_replaced=int(g.attrs.get("values_replaced", 0)),
        rounding={real: g[f"rounding_{real}"][()] for real in ("double", "float")},
        measured={"samples": g["measured_samples"][()].tolist(), "held_out": g["measured_held_out"][()].tolist(),
                  **measured},
        **common,
    )


def _read_payload(g, n: int, sizes: dict[str, int], path: Path):
    """(PayloadSpec, loaded programs, their rounding, their measured errors) of a form built
    with --payload, or (None, {}, {}, {})."""
    if "payload" not in g:
        return None, {}, {}, {}
    h = g["payload"]
    spec = read_payload_spec(h)
    loaded, rounding = {}, {}
    for part in registry.loadable():
        k = h[part]
        loaded[part] = _read_program(k, 4 * n + 10, sizes[part], path, f"loaded {part}", payload=True)
        rounding[part] = {real: k[f"rounding_{real}"][()] for real in ("double", "float")}
    measured = {name[len("measured_"):]: h[name][()].tolist() for name in h if name.startswith("measured_")}
    return spec, loaded, rounding, measured

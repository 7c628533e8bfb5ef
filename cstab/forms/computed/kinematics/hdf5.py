"""The frames a form carries, in its HDF5 file (group `frames`, schemas/frames.md).

Per frame k, `frames/<k>`: its name, body and snapped placement in the chosen body frames
(rotation [1], translation [m], and how far the model's own lies from them), and per part
(pose, jacobian, jacobian_dot_qd) its straight-line program (the computed form's layout) and
derived bounds per output in float and double; the fixed32 plans are made again on reading
(fixed.plan is a function of the program, the joints and the offsets), and so is nothing else.
A file written before frames has no group: its form carries none (form.kinematics is None).
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ....errors import CstabError, TableError
from ....files.hdf5 import dataset, group, strings
from ...parts import FRAME_PARTS
from ..hdf5 import _read_program, _write_program
from . import bounds
from .build import FrameKinematics, Kinematics
from .placement import Frame

REALS = ("float", "double")


def write(g, kin: Kinematics) -> None:
    """`kin` into the group `g` (the file's `frames`)."""
    g.attrs["convention"] = kin.convention
    dataset(g, "offsets", kin.offsets, np.float64)
    dataset(g, "names", kin.names, "str")
    for k, fk in enumerate(kin.frames):
        h = group(g, str(k))
        frame = fk.frame
        h.attrs["name"], h.attrs["body"] = frame.name, frame.body
        h.attrs["rotation_error"], h.attrs["translation_error"] = frame.rotation_error, frame.translation_error
        dataset(h, "rotation", frame.rotation, np.float64)
        dataset(h, "translation", frame.translation, np.float64)
        for part, program in fk.programs.items():
            p = group(h, part)
            _write_program(p, program)
            for real in REALS:
                dataset(p, f"bound_{real}", fk.rounding[part][real], np.float64)
            measured = kin.measured.get(frame.name, {})
            if part in measured:
                p.attrs["measured"] = measured[part]


def read(g, path: Path, joints: tuple) -> Kinematics:
    """The Kinematics `write` wrote into `g`, for a form of `joints`."""
    n = len(joints)
    offsets = g["offsets"][()]
    names = strings(g["names"])
    if len(offsets) != n:
        raise TableError(f"{path}: inconsistent frames (offsets do not fit dof={n})")
    frames, measured = [], {}
    for k, name in enumerate(names):
        h = g[str(k)]
        frame = Frame(str(h.attrs["name"]), int(h.attrs["body"]), h["rotation"][()], h["translation"][()],
                      float(h.attrs["rotation_error"]), float(h.attrs["translation_error"]))
        if frame.name != name or not -1 <= frame.body < n:
            raise TableError(f"{path}: inconsistent frames (frame {k})")
        programs, rounding = {}, {}
        for part in (p for p in FRAME_PARTS if p in h):
            p = h[part]
            programs[part] = _read_program(p, 4 * n, FRAME_PARTS[part].size(n), path, f"frame {name}'s {part}")
            rounding[part] = {real: p[f"bound_{real}"][()] for real in REALS}
            if "measured" in p.attrs:
                measured.setdefault(name, {})[part] = float(p.attrs["measured"])
        chain = SimpleNamespace(joints=joints, dof=n, offsets=offsets)
        try:
            fixed = bounds.fixed_plans(chain, chain, programs)
        except CstabError:  # as compile_kinematics: fixed32 refuses this frame
            fixed = {}
        frames.append(FrameKinematics(frame, programs, rounding, fixed))
    return Kinematics(tuple(joints), str(g.attrs["convention"]), offsets, tuple(frames), measured)

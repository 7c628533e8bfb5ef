"""A minimal form defined outside cstab, as docs/architecture.md says to add one: gravity only.

`Gravity` stores G(q) of a robot whose gravity torques do not depend on q (a vertical
prismatic lift), evaluates tau = G, and registers its C emitter, HDF5 part and inspect part
through cstab's extension points (cgen.register, files.hdf5.register, files.summary.register).
Importing this module is the whole registration; no cstab module is edited.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cstab.cgen import register as register_c
from cstab.cgen.header import c_list, skeleton
from cstab.files.hdf5 import dataset, group, write_dropped
from cstab.files.hdf5 import register as register_hdf5
from cstab.files.summary import provenance, unit
from cstab.files.summary import register as register_summary
from cstab.forms.base import Form, Provenance
from cstab.model.coefficients import G
from cstab.reduce.economies import DroppedJoint


@dataclass(repr=False)
class Gravity(Form):
    """tau_i = G_i, a constant per joint [N·m or N]: the form ignores q, qd and qdd."""

    kind = "gravity"
    modes = ("exact",)

    provenance: Provenance
    dropped: tuple[DroppedJoint, ...]
    reference: np.ndarray
    tolerance: np.ndarray
    tolerance_spec: str
    g: np.ndarray  # (n,) G [N·m or N]

    cost = property(lambda self: np.zeros((len(self.ids), self.dof)))
    bytes = property(lambda self: int(self.g.nbytes))
    stored_numbers = property(lambda self: self.dof)
    storage_type = property(lambda self: "float64")
    counts = property(lambda self: {"constants": self.dof})
    read_joints = property(lambda self: [])
    status = property(lambda self: np.where(self.ids[:, 0] == G, 0, 2))

    def certified_error(self, mode=None):
        return None

    def coefficient_values(self, q, mode=None):
        q = np.atleast_2d(q)
        return self.ids[self.ids[:, 0] == G], np.tile(self.g, (len(q), 1))


def generate(form: Gravity, name: str, real: str, interp: str, filename: str | None, parts) -> str:
    torques = f"    static const {real} g[{form.dof}] = {{{c_list(form.g, real)}}};\n    size_t i;\n"
    torques += "    (void)q; (void)qd; (void)qdd;\n"
    torques += f"    for (i = 0; i < {form.dof}; ++i) tau[i] = g[i];\n"
    return skeleton(form, name, real, filename, title="gravity-only form", about=[f"gravity of {form.robot}"],
                    interp="exact", evaluation=" * tau = G, constant.\n", bodies={"torque": torques})


def write(form: Gravity, f) -> None:
    write_dropped(f, form)
    dataset(group(f, "gravity"), "g", form.g, np.float64)


def read(f, path, common: dict) -> Gravity:
    return Gravity(g=f["gravity"]["g"][()], **common)


def summary(form: Gravity) -> dict:
    return provenance(form) | {"kind": form.kind, "gravity": [float(x) for x in form.g]}


def text(form: Gravity, s: dict) -> list[str]:
    return ["gravity  " + ", ".join(f"{j.name} {g:.6g} {unit(j.type)}" for j, g in zip(form.joints, s["gravity"]))]


register_c(Gravity, generate=generate, operation_count=lambda form, interp, real, part: {"multiplications": 0,
                                                                                    "additions": 0})
register_hdf5(Gravity, "gravity", write, read)
register_summary(Gravity, summary, text)

"""The plan's part of an HDF5 file (schemas/plan.schema.json): bases, products, terms and
each coefficient's storage type."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...files.hdf5 import dataset, group, strings, write_coefficients
from ...model.expansion import Basis
from .plan import Plan


def write(p: Plan, f) -> None:
    write_coefficients(f, p)
    c = f["coefficients"]
    dataset(c, "storage", p.storage, "str")
    dataset(c, "scale", p.scale, np.float64)
    mask = np.zeros((len(p.ids), p.dof), np.uint8)
    for coef, row in zip(p.term_coefficient, p.term_alpha):
        for axis, basis in enumerate(p.bases):
            if p.alpha[row, axis]:
                mask[coef, list(basis.joints)] = 1
    dataset(c, "index_joints", mask, np.uint8)
    g = group(f, "plan")
    g_bases = p.bases
    dataset(g, "basis_joint", [b.joint for b in g_bases], np.int64)
    dataset(g, "basis_kind", [b.kind for b in g_bases], "str")
    dataset(g, "basis_degree", [b.degree for b in g_bases], np.int64)
    dataset(g, "basis_lower", [b.lower for b in g_bases], np.float64)
    dataset(g, "basis_upper", [b.upper for b in g_bases], np.float64)
    sums = np.zeros((len(g_bases), p.dof), np.uint8)
    for row, b in enumerate(g_bases):
        sums[row, list(b.joints)] = 1
    dataset(g, "basis_sum", sums, np.uint8)
    dataset(g, "alpha", p.alpha.reshape(len(p.alpha), len(g_bases)), np.uint8)
    dataset(g, "term_coefficient", p.term_coefficient, np.int64)
    dataset(g, "term_alpha", p.term_alpha, np.int64)
    dataset(g, "term_value", p.value, np.float64)
    dataset(g, "measured_samples", p.measured.get("samples", [np.nan] * p.dof), np.float64)
    dataset(g, "measured_held_out", p.measured.get("held_out", [np.nan] * p.dof), np.float64)


def read(f, path: Path, common: dict) -> Plan:
    g = f["plan"]
    n = len(common["provenance"].joints)
    sums = g["basis_sum"][()].reshape(len(g["basis_joint"]), n)
    bases = tuple(
        Basis(int(jt), kind, int(deg), float(lo), float(hi),
              tuple(int(x) for x in np.flatnonzero(row)) if row.sum() > 1 else ())
        for jt, kind, deg, lo, hi, row in zip(g["basis_joint"][()], strings(g["basis_kind"]), g["basis_degree"][()],
                                              g["basis_lower"][()], g["basis_upper"][()], sums)
    )
    c = f["coefficients"]
    return Plan(
        bases=bases, alpha=g["alpha"][()].astype(np.int64).reshape(len(g["alpha"]), len(bases)),
        term_coefficient=g["term_coefficient"][()], term_alpha=g["term_alpha"][()], value=g["term_value"][()],
        storage=strings(c["storage"]), scale=c["scale"][()], cost=c["cost"][()],
        measured={"samples": g["measured_samples"][()].tolist(), "held_out": g["measured_held_out"][()].tolist()},
        **common,
    )

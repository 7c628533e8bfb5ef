"""The forms a robot compiles to (figure 7 of the memo): grid tables (grid/), trigonometric
plans (plan/) and the computed full calculation (computed/), on one base (base.py), with the
choice between them (choose.py) and the check of every derived bound against rnea (verify.py).

Each family is a sub-package holding its class, its compiler, its C emitter, its HDF5 part
and its inspect part; importing the family registers those parts with cstab.cgen,
cstab.files.hdf5 and cstab.files.summary (see docs/architecture.md). `load_families()`
imports the built-in families, so that readers and writers dispatching on a form find them.
"""

from __future__ import annotations

import importlib

FAMILIES = ("grid", "plan", "computed")  # the built-in form families, sub-packages of this one
PRODUCTS = ("gains",)  # what else a robot compiles to, no form (no torque): the feedback gains K(q)


def load_families() -> None:
    """Import (and so register) every built-in form family and product; cheap after the first call."""
    for family in FAMILIES + PRODUCTS:
        importlib.import_module(f"{__name__}.{family}")

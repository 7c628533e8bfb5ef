"""Plans: each coefficient compiled into an exact, pruned sum of trigonometric (or Chebyshev)
basis products over the joints it depends on (`cstab build --max-error E --method plan`).

plan.py the Plan; compile.py the compiler to a per-joint error target; storage.py the values'
storage types; c.py, hdf5.py and summary.py its C header, HDF5 part and inspect part,
registered below.
"""

from __future__ import annotations

from ...cgen import register as register_c
from ...files.hdf5 import register as register_hdf5
from ...files.summary import register as register_summary
from ..native import register as register_native
from . import c, hdf5, summary
from .plan import Plan

register_c(Plan, generate=c.generate, operation_count=c.operation_count,
           rounding=lambda form, real, interp, part: c.rounding(form, real, part))
register_hdf5(Plan, "plan", hdf5.write, hdf5.read)
register_summary(Plan, summary.summary, summary.text)
register_native(Plan, c.native_header)

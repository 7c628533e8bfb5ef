"""Grid tables, the memo's configuration-space method: coefficients tabulated over a grid of q.

table.py the Table and lazy.py its exact twin evaluated only where asked; axes.py the grid's
axes and interpolation; build.py tabulates and reduces a robot; certify.py derives the certified
error per interpolation mode; c.py, hdf5.py and summary.py its C header, HDF5 part and inspect
part, registered below.
"""

from __future__ import annotations

from ...cgen import register as register_c
from ...files.hdf5 import register as register_hdf5
from ...files.summary import register as register_summary
from ..native import register as register_native
from . import c, hdf5, summary
from .lazy import LazyTable
from .table import Table

register_c(Table, generate=c.generate, operation_count=c.operation_count, rounding=c.rounding)
register_c(LazyTable, operation_count=c.operation_count)
register_hdf5(Table, "grid", hdf5.write, hdf5.read)
register_summary(Table, summary.summary, summary.text)
register_native(Table, c.native_header)

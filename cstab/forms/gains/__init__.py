"""The memo's look-up table of corrective feedback (figure 9): the LQR gain K(q) indexed on the
configuration. Not a form family (it computes no torque) but a product of its own: lqr.py the
linearisation and the Riccati solve, table.py the GainTable, build.py the joints, resolution and
checks, c.py its C header, hdf5.py its file, summary.py its inspect part (registered below)."""

from __future__ import annotations

from ...files.hdf5 import register_file
from ...files.summary import register as register_summary
from . import hdf5, summary
from .table import GainTable

register_file(GainTable.kind, hdf5.read)
register_summary(GainTable, summary.summary, summary.text)

"""The computed form, figure 7's full calculation: recursive Newton-Euler specialised to one robot
as a straight-line program (`cstab build --method compute`).

computation.py the Computation; compile.py its compiler (frames.py body frames, symbolic.py the
CasADi RNEA, regroup.py regrouped parameters, pruning/ what pruning a parameter (parameters.py) or replacing a value by a constant (values.py) costs,
rounding.py and program.py the straight-line program and its rounding bounds); c.py, hdf5.py
and summary.py its C header, HDF5 part and inspect part, registered below.
"""

from __future__ import annotations

from ...cgen import register as register_c
from ...cgen import register_frames
from ...files.hdf5 import register as register_hdf5
from ...files.hdf5 import register_frames as register_frames_hdf5
from ...files.summary import register as register_summary
from ..native import register as register_native
from . import c, hdf5, summary
from .computation import Computation
from .kinematics import c as kinematics_c
from .kinematics import hdf5 as kinematics_hdf5

register_c(Computation, generate=c.generate, operation_count=c.operation_count, rounding=c.rounding)
register_hdf5(Computation, "compute", hdf5.write, hdf5.read)
register_summary(Computation, summary.summary, summary.text)
register_native(Computation, c.native_header)
register_frames(kinematics_c.sections)
register_frames_hdf5(kinematics_hdf5.write, kinematics_hdf5.read)

"""The kinematics programs evaluated from Python, vectorised over N states: the header's numbers, bit for bit.

As the computed form evaluates its dynamics programs (computation.Computation._evaluate), the
inputs are made as a header of the real type makes them (symbolic.inputs with the header's own
sincos, sincos.py; periodic joints wrapped, forms/wrap.py) and every operation is rounded to
that type (program.Program.evaluate); fixed32 runs the integer program (fixed.evaluate) at the
states rounded to the header's binary points. Shapes: pose (N, 4, 4) [1 and m], jacobian
(N, 6, n), jacobian_dot_qd (N, 6) [m/s², rad/s²].
"""

from __future__ import annotations

import numpy as np

from ...parts import FRAME_PARTS
from .. import fixed as fixed_point
from ..sincos import header_sincos
from ..symbolic import inputs


def evaluate(kin, f: int | str, part: str, q, qd=None, real: str = "double") -> np.ndarray:
    """`part` of frame f (of `kin`, a build.Kinematics) (its number or name) at joint positions q (N, n) [rad or m] and, for
    J̇ q̇, velocities qd (N, n) [rad/s or m/s], as the `real` header computes it."""
    frame = kin.frames[kin.index(f) if isinstance(f, str) else f]
    program = frame.programs[part]
    q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    qd = np.zeros_like(q) if qd is None else np.atleast_2d(np.asarray(qd, dtype=np.float64))
    qdd = np.zeros_like(q)
    if real == "fixed32":
        plan = frame.fixed[part]
        x = fixed_point.program_inputs(kin, fixed_point.formats(kin), q, qd, qdd)
        values = fixed_point.evaluate(program, plan, x).astype(np.float64) * 2.0**-plan.out_frac
    else:
        dtype = np.float32 if real == "float" else np.float64
        x = inputs(kin, kin.offsets, q, qd, qdd, dtype=dtype, sincos=header_sincos)
        values = program.evaluate(x, dtype=dtype).astype(np.float64)
    return values.reshape(len(q), *FRAME_PARTS[part].shape(kin.dof))

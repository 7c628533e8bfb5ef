"""The Computation: figure 7's full calculation as a form, RNEA specialised to one robot, and torque()."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ...errors import UnsupportedReal
from ...model.coefficients import C, G, I
from ...reduce.economies import DroppedJoint
from .. import parts as registry
from ..base import Form, Provenance, measured_field
from ..reals import FLOATING, REALS
from .fixed import fixed_plan, run
from .program import Program
from .sincos import header_sincos
from .symbolic import inputs, row_measure

UNIT_ROUNDOFF = {real: REALS[real].unit for real in FLOATING}  # the real types the programs are bounded in
SINCOS_ULPS = 4  # |error| of the header's own sin and cos of an exact x, in units of roundoff (tests/test_sincos.py)
# [1/rad] what the argument reduction's rounding adds to that per radian of |x|, in units of roundoff,
# once k pi/2's later parts are no longer multiplied exactly: float's k P2 (11 bits) past |k| = 2^13,
# P3's product and the parts' own error; double's k P2 and the error of P1 + P2 (templates/sincos_*.c.in)
SINCOS_REDUCTION = {"float": 2.0**-11, "double": 2.0**-33}


def sincos_error(real: str, angle, summed: bool = True):
    """[1] bound of the header's cos and sin of q + offset, |q + offset| <= `angle` [rad] (a float or
    an array): the sum's rounding (angle u) and the sincos's own error; with `summed` False, of an
    exact angle: the sincos's own error alone."""
    per_radian = SINCOS_REDUCTION[real] + (1.0 if summed else 0.0)
    return (SINCOS_ULPS + np.asarray(angle) * per_radian) * UNIT_ROUNDOFF[real]


@dataclass(repr=False)
class Computation(Form):
    """Inverse dynamics computed, not looked up: a straight-line program of + - * over cos q,
    sin q (or q, for prismatic joints), qd and qdd, with inertial parameters pruned to a target.

    Its error is certified, not sampled: `cost` bounds what pruning the parameters costs
    (pruning/parameters.py) and `rounding[real]` what evaluating it in that number type costs
    (program.rounding_bound), both over every q and the state bounds.
    """

    provenance: Provenance
    program: Program
    frames: str  # the body frames the program computes in: "pinocchio" or "dh" (frames.py)
    offsets: np.ndarray  # (n,) [rad] joint i's frame turns by q_i + offsets[i]
    inertial: np.ndarray  # (n, 10) dynamic parameters in those frames, before regrouping (pruned ones are 0)
    pruned: np.ndarray  # (n, 10) bool: parameters set to zero within the target
    pruning_cost: np.ndarray  # (n,) worst torque error per joint of the pruning [N·m or N]
    rounding: dict[str, np.ndarray]  # real type -> (n,) worst rounding error per joint [N·m or N]
    dropped: tuple[DroppedJoint, ...]  # joints the dynamics cannot depend on, held at 0 (exactly)
    reference: np.ndarray  # (n,) value dropped joints are held at [rad or m]
    tolerance: np.ndarray  # (n,) the error target [N·m or N]
    tolerance_spec: str
    measured: dict[str, list[float]] = measured_field()  # max |error| per joint vs rnea, seeded and held-out
    parts: dict[str, Program] = field(default_factory=dict)  # part -> its own program (compile.part_programs)
    part_pruning: dict[str, np.ndarray] = field(default_factory=dict)  # part -> (n,) pruning bound, per-row measure
    part_rounding: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # part -> real -> (n,)
    payload: object = None  # model.payload.PayloadSpec: the load the `loaded` programs take, else None
    loaded: dict[str, Program] = field(default_factory=dict)  # part (torque too) -> program of 4n + 10 inputs
    loaded_rounding: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # part -> real -> (n,), box
    value_cost: np.ndarray | None = None  # (n,) worst torque error of the values replaced by constants (pruning/values.py)
    values_replaced: int = 0  # how many values of the torque program were replaced

    def __post_init__(self):
        if self.value_cost is None:
            self.value_cost = np.zeros(len(self.tolerance))

    kind: ClassVar[str] = "compute"

    @property
    def kinematics_convention(self) -> str:
        return self.frames

    @property
    def modes(self) -> tuple[str, ...]:
        """The real types every operation rounds to: double, float, and fixed32 (int32 with a
        binary point per value, fixed.py) where the robot has no fitted friction."""
        return ("double", "float") if self.provenance.friction is not None else ("double", "float", "fixed32")

    @property
    def cost(self) -> np.ndarray:
        """(1, n): the form's error apart from dropped joints, for the shared error_bound."""
        return (self.pruning_cost + self.value_cost + self.rounding["double"])[None, :]

    def certified_error(self, mode: str | None = None) -> np.ndarray:
        """(n,) worst-case torque error per joint [N·m or N] of an evaluation in `mode` (a real type)."""
        mode = self.mode(mode)
        held = sum((d.bound for d in self.dropped), np.zeros(self.dof))  # 0 where the structure is exact
        pruning = self.pruning_cost + self.value_cost + held  # parameters, the program's values, held joints
        if mode == "fixed32":  # the quantization bounds the fixed program against the exact one; how far
            # that lies from the model (rounding.model_error) is within the double bound, which holds it
            return pruning + fixed_plan(self, "torque").error + self.rounding["double"]
        return pruning + self.rounding[mode]

    @property
    def counts(self) -> dict[str, int]:
        return self.program.counts()

    @property
    def bytes(self) -> int:
        """Numbers the program holds: its distinct constants, as float64."""
        return int(self.program.constants.size * 8)

    @property
    def stored_numbers(self) -> int:
        return int(self.program.constants.size)

    @property
    def storage_type(self) -> str:
        return "float64"

    @property
    def read_joints(self) -> list[int]:
        held = {d.joint for d in self.dropped}
        return [i for i in range(self.dof) if i not in held]

    def coefficient_values(self, q: np.ndarray, mode: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(ids, values (N, K)): every coefficient at q, found by running the program at unit
        velocities and accelerations (G at rest, I_ij from qdd = e_j, C_ijk from qd = e_j + e_k)."""
        q = self._states(q, "q")
        mode = self.mode(mode)
        n, N = self.dof, q.shape[0]
        zero, eye = np.zeros_like(q), np.eye(n)
        run = lambda qd, qdd: self._torque(q, np.broadcast_to(qd, q.shape), np.broadcast_to(qdd, q.shape), mode)  # noqa: E731
        gravity = run(zero, zero)
        columns = {}
        for part, i, j, k in self.ids.tolist():
            if part == I and (I, j) not in columns:
                columns[I, j] = run(zero, eye[j]) - gravity
            if part == C and (C, j, k) not in columns:
                diag = {m: columns.get((C, m, m)) for m in (j, k)}
                for m in (j, k):
                    if diag[m] is None:
                        diag[m] = columns[C, m, m] = run(eye[m], zero) - gravity
                if j != k:
                    columns[C, j, k] = run(eye[j] + eye[k], zero) - gravity - diag[j] - diag[k]
        values = np.empty((N, len(self.ids)))
        for c, (part, i, j, k) in enumerate(self.ids.tolist()):
            values[:, c] = (gravity if part == G else columns[I, j] if part == I else columns[C, j, k])[:, i]
        return self.ids, values

    def certified_parts(self, mode: str | None = None) -> dict[str, np.ndarray] | None:
        """Part -> (n,) derived bound in the part's per-row measure: what pruning the parameters
        costs the part (pruning.parameters.part_weights) plus its own program's rounding in `mode`."""
        mode = self.mode(mode)
        if not self.parts:
            return None
        out = {"torque": self.certified_error(mode)}
        for part in registry.primitive()[1:]:
            out[part] = self._dropped_part(part)  # held joints: 0 where the structure is exact
            if mode == "fixed32":
                quantized = row_measure(part, self.dof, fixed_plan(self, part).error)
                # and the model's own error, as for the torque
                out[part] = out[part] + self.part_pruning[part] + quantized + self.part_rounding[part]["double"]
            else:
                out[part] = out[part] + self.part_pruning[part] + self.part_rounding[part][mode]
        return self.with_derived(out, mode)

    def part_magnitude(self, part: str, mode: str | None = None) -> np.ndarray | None:
        """(rows,) bound of the part's per-row measure of |value| over the ranges and the state bounds:
        its program's magnitudes (program.magnitudes) at its outputs; its error apart."""
        return self._magnitude(part, self.program if part == "torque" else self.parts.get(part), None)

    def loaded_magnitude(self, part: str, mode: str | None = None) -> np.ndarray | None:
        """part_magnitude of the loaded program, the load's numbers anywhere in the payload box."""
        return self._magnitude(part, self.loaded.get(part), self.payload)

    def _magnitude(self, part: str, program, payload) -> np.ndarray | None:
        from .program import magnitudes
        from .symbolic import input_box

        if program is None:
            return None
        bound = magnitudes(program, input_box(self, self.offsets, payload)[0])
        out = np.array([0.0 if k == Program.ZERO else bound[k] if k >= 0 else abs(program.constants[-1 - k])
                        for k in program.outputs.tolist()])
        return out if part == "torque" else row_measure(part, self.dof, out)

    def certified_loaded(self, mode: str | None = None) -> dict[str, np.ndarray] | None:
        """Part -> (n,) derived bound of each loaded program, over the whole payload box: the
        pruning's (the load is exact: its parameters are never pruned, and the torques are linear
        in them) plus the loaded program's rounding in `mode` with the load's numbers anywhere in
        the box (PayloadSpec.input_bounds)."""
        mode = self.mode(mode)
        if not self.loaded:
            return None
        if mode == "fixed32":
            raise UnsupportedReal("a payload is computed in float or double: fixed32 has no loaded programs")
        pruning = {"torque": self.pruning_cost, **self.part_pruning}
        return self.with_derived({part: pruning[part] + self.loaded_rounding[part][mode] for part in registry.loadable()},
                                  mode, loaded=True)

    def _loaded(self, part: str, q, qd, qdd, mode: str, load: np.ndarray) -> np.ndarray:
        """`part` by its loaded program, every operation rounded to `mode`, with the load's 10 numbers."""
        if mode == "fixed32":
            raise UnsupportedReal("a payload is computed in float or double: fixed32 has no loaded programs")
        q = np.where(self._held, self.reference, q)
        return self._shaped(part, self._evaluate(self.loaded[part], q, qd, qdd, mode, load).astype(np.float64))

    def _evaluate(self, program: Program, q, qd, qdd, mode: str, load: np.ndarray | None = None) -> np.ndarray:
        """`program`'s outputs at these states (dropped joints already held), every operation rounded
        to `mode` ("double" or "float"), its sine and cosine the header's (sincos.py): the numbers a
        header of that type computes; with a loaded program's `load` after the state."""
        dtype = np.float32 if mode == "float" else np.float64
        x = inputs(self, self.offsets, q, qd, qdd, load, dtype=dtype, sincos=header_sincos)
        return program.evaluate(x, dtype=dtype)

    def _shaped(self, part: str, values: np.ndarray) -> np.ndarray:
        """A part program's outputs (N, O) as the part: a symmetric matrix from its upper triangle."""
        n, p = self.dof, registry.part(part)
        if p.symmetric:
            out = np.zeros((len(values), n, n))
            i, j = np.triu_indices(n)
            out[:, i, j] = values
            out[:, j, i] = values
            return out
        return p.shaped(values, n)

    def _part(self, part: str, q, qd, mode: str) -> np.ndarray:
        """The part by its own program, every operation rounded to `mode`; from the torque
        program's probes (coefficient_values) for a form stored without part programs."""
        if part not in self.parts:
            return super()._part(part, q, qd, mode)
        q = np.where(self._held, self.reference, q)
        if mode == "fixed32":
            values = run(self, part, q, qd, np.zeros_like(q))
        else:
            values = self._evaluate(self.parts[part], q, qd, np.zeros_like(q), mode).astype(np.float64)
        return self._shaped(part, values)

    def _torque(self, q, qd, qdd, mode: str) -> np.ndarray:
        """rnea(q, qd, qdd) by the program, every operation rounded to `mode` ("double" or "float"),
        or as the fixed32 header computes it, bit for bit ("fixed32")."""
        q = np.where(self._held, self.reference, q)
        if mode == "fixed32":
            return run(self, "torque", q, qd, qdd)
        return self._evaluate(self.program, q, qd, qdd, mode)

    @property
    def _held(self) -> np.ndarray:
        held = np.zeros(self.dof, dtype=bool)
        held[[d.joint for d in self.dropped]] = True
        return held

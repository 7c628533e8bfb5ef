"""A straight-line program: the computed form's arithmetic, one operation per line, no branches.

Values are numbered in single-assignment order: first the inputs, then one value per
instruction. Instructions are add, sub, mul and neg of earlier values or of constants
(operands < 0 name `constants[-1 - k]`). The program is what the computed form stores,
evaluates in numpy, and prints as C; its operation counts are counted from it, so they are
the counts of the code cstab emits.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from ...errors import CstabError

ADD, SUB, MUL, NEG = 0, 1, 2, 3
OP_NAMES = ("add", "sub", "mul", "neg")
C_OPERATORS = ("+", "-", "*", "-")


@dataclass(frozen=True)
class Program:
    """inputs -> outputs through `op[t](arg0[t], arg1[t])`, t = 0, 1, ... in order."""

    n_inputs: int
    op: np.ndarray  # (T,) uint8: ADD, SUB, MUL, NEG
    arg0: np.ndarray  # (T,) int32: value index (>= 0) or constant (-1 - k)
    arg1: np.ndarray  # (T,) int32: as arg0; unused (0) for NEG
    constants: np.ndarray  # (C,) float64
    outputs: np.ndarray  # (O,) int32: value index, constant (-1 - k), or the marker ZERO

    ZERO = np.iinfo(np.int32).min  # an output that is exactly 0

    @property
    def size(self) -> int:
        return len(self.op)

    def counts(self) -> dict[str, int]:
        """Arithmetic operations per evaluation, as emitted: multiplications and additions
        (subtractions and negations count as additions)."""
        mul = int(np.count_nonzero(self.op == MUL))
        return {"multiplications": mul, "additions": int(self.size - mul)}

    def evaluate(self, inputs: np.ndarray, dtype=np.float64) -> np.ndarray:
        """(N, O) outputs for inputs (N, n_inputs), vectorized over the N rows, every operation
        rounded to `dtype` (float32 evaluates as a float C header does). The program runs as
        Python compiled from it once (_compiled): on columns of N values, or on one row's
        scalars, which a simulation evaluates thousands of times."""
        inputs = np.asarray(inputs, dtype=dtype)
        count = inputs.shape[0]
        if count == 1:  # scalars: a Python float is IEEE double, a numpy float32 rounds as the array would
            row = inputs[0].tolist() if dtype == np.float64 else list(inputs[0])
            constants = self.constants.tolist() if dtype == np.float64 else list(self.constants.astype(dtype))
        else:
            row, constants = list(inputs.T), list(self.constants.astype(dtype))
        results = self._compiled()(row, constants)
        out = np.zeros((count, len(self.outputs)), dtype=dtype)
        for col, value in enumerate(results):
            if value is not None:
                out[:, col] = value
        return out

    def _compiled(self):
        """The program as one Python function run(x, c) -> outputs (None for an exact 0), made once."""
        run = self.__dict__.get("_run")
        if run is None:
            def name(k: int) -> str:
                return f"v{k}" if k >= 0 else f"c[{-1 - k}]"

            lines = ["def run(x, c):", *(f"    v{k} = x[{k}]" for k in range(self.n_inputs))]
            for t, (op, a, b) in enumerate(zip(self.op.tolist(), self.arg0.tolist(), self.arg1.tolist())):
                value = f"-{name(a)}" if op == NEG else f"{name(a)} {C_OPERATORS[op]} {name(b)}"
                lines.append(f"    v{self.n_inputs + t} = {value}")
            outputs = ", ".join("None" if k == self.ZERO else name(k) for k in self.outputs.tolist())
            lines.append(f"    return ({outputs},)")
            scope: dict = {}
            exec(compile("\n".join(lines), "<cstab program>", "exec"), scope)  # noqa: S102 (our own numbers)
            run = scope["run"]
            object.__setattr__(self, "_run", run)  # a cache beside the frozen fields
        return run


def from_casadi(function) -> Program:
    """The program of a CasADi SX Function of one dense input and one dense output.

    CasADi reuses work registers; here every instruction gets its own value, so the
    program (and the C printed from it) is in single-assignment form.
    """
    import casadi as ca

    n_inputs = function.nnz_in(0)
    register: dict[int, int] = {}  # CasADi work register -> value index or constant code
    constants: list[float] = []
    constant_code: dict[float, int] = {}
    ops, a0, a1 = [], [], []
    outputs = np.full(function.nnz_out(0), Program.ZERO, dtype=np.int64)
    binary = {ca.OP_ADD: ADD, ca.OP_SUB: SUB, ca.OP_MUL: MUL}

    def constant(value: float) -> int:
        if value not in constant_code:
            constant_code[value] = -1 - len(constants)
            constants.append(value)
        return constant_code[value]

    def emit(op: int, a: int, b: int = 0) -> int:
        ops.append(op), a0.append(a), a1.append(b)
        return n_inputs + len(ops) - 1

    for k in range(function.n_instructions()):
        code = function.instruction_id(k)
        args = function.instruction_input(k)
        dest = function.instruction_output(k)
        if code == ca.OP_INPUT:
            register[dest[0]] = args[1]
        elif code == ca.OP_OUTPUT:
            outputs[dest[1]] = register[args[0]]
        elif code == ca.OP_CONST:
            value = float(function.instruction_constant(k))
            register[dest[0]] = Program.ZERO if value == 0.0 else constant(value)
        elif code in binary:
            register[dest[0]] = emit(binary[code], register[args[0]], register[args[1]])
        elif code == ca.OP_NEG:
            register[dest[0]] = emit(NEG, register[args[0]])
        elif code == ca.OP_SQ:
            register[dest[0]] = emit(MUL, register[args[0]], register[args[0]])
        elif code == ca.OP_TWICE:
            register[dest[0]] = emit(ADD, register[args[0]], register[args[0]])
        else:
            raise CstabError(f"the computed form cannot print CasADi operation {code} (only + - * and neg)")
    if any(Program.ZERO in (x, y) for x, y in zip(a0, a1)):
        raise CstabError("internal error: an exact zero reached an operation (it should have been folded)")
    return Program(
        n_inputs=int(n_inputs),
        op=np.array(ops, dtype=np.uint8),
        arg0=np.array(a0, dtype=np.int32),
        arg1=np.array(a1, dtype=np.int32),
        constants=np.array(constants, dtype=np.float64),
        outputs=outputs.astype(np.int32),
    )


def merged(first: Program, second: Program) -> Program:
    """One program computing `first`'s outputs, then `second`'s, on the same inputs, each value
    computed once: an operation of `second` on the same operands as one already computed (either
    program's; a + b and b + a alike, which IEEE arithmetic rounds the same) is that value. Each
    output is computed by the same operations in the same order as in its own program: the same
    numbers, bit for bit, in any real type (frame kinematics' pose and Jacobian in one call)."""
    if first.n_inputs != second.n_inputs:
        raise CstabError("internal error: merging programs of different inputs")
    constants = list(first.constants.tolist())
    constant_code = {float(v).hex(): -1 - k for k, v in enumerate(constants)}
    ops, a0, a1 = first.op.tolist(), first.arg0.tolist(), first.arg1.tolist()
    n = first.n_inputs

    def key(op: int, a: int, b: int) -> tuple:
        return (op, a, 0) if op == NEG else (op, min(a, b), max(a, b)) if op in (ADD, MUL) else (op, a, b)

    seen = {key(o, a, b): n + t for t, (o, a, b) in enumerate(zip(ops, a0, a1))}
    value: dict[int, int] = {k: k for k in range(n)}
    value[Program.ZERO] = Program.ZERO

    def operand(k: int) -> int:
        if k >= 0 or k == Program.ZERO:
            return value[k]
        text = float(second.constants[-1 - k]).hex()
        if text not in constant_code:
            constant_code[text] = -1 - len(constants)
            constants.append(float(second.constants[-1 - k]))
        return constant_code[text]

    for t, (o, a, b) in enumerate(zip(second.op.tolist(), second.arg0.tolist(), second.arg1.tolist())):
        args = (operand(a), 0 if o == NEG else operand(b))
        k = key(o, *args)
        if k not in seen:
            ops.append(o), a0.append(args[0]), a1.append(args[1])
            seen[k] = n + len(ops) - 1
        value[n + t] = seen[k]
    outputs = [*first.outputs.tolist(), *(operand(k) for k in second.outputs.tolist())]
    return Program(n_inputs=n, op=np.array(ops, dtype=np.uint8), arg0=np.array(a0, dtype=np.int32),
                   arg1=np.array(a1, dtype=np.int32), constants=np.array(constants, dtype=np.float64),
                   outputs=np.array(outputs, dtype=np.int32))


def magnitudes(program: Program, input_bounds: np.ndarray) -> np.ndarray:
    """Bounds of |value| for every value (inputs first) when |input k| <= input_bounds[k]:
    |a + b|, |a - b| <= |a| + |b| and |a b| = |a| |b|, so each bound holds over the whole box."""
    bound = list(np.asarray(input_bounds, dtype=float))
    const = np.abs(program.constants)
    fetch = lambda k: bound[k] if k >= 0 else const[-1 - k]  # noqa: E731
    for op, a, b in zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist()):
        if op == MUL:
            bound.append(fetch(a) * fetch(b))
        elif op == NEG:
            bound.append(fetch(a))
        else:
            bound.append(fetch(a) + fetch(b))
    return np.array(bound)


def rounding_bound(program: Program, input_bounds: np.ndarray, input_errors: np.ndarray, unit: float,
                   constants_rounded: bool) -> np.ndarray:
    """(O,) bound of |computed - exact| per output when every operation rounds with relative
    error <= unit (fl(a op b) = (a op b)(1 + d), |d| <= unit; a fused multiply-add only rounds
    less) and input k carries an error <= input_errors[k]; constants as literals of the real
    type when `constants_rounded`. A running error analysis, a priori over the input box."""
    size = magnitudes(program, input_bounds)
    err = list(np.asarray(input_errors, dtype=float))
    csize = np.abs(program.constants)
    cerr = unit * csize if constants_rounded else np.zeros_like(csize)
    fetch = lambda k: (size[k], err[k]) if k >= 0 else (csize[-1 - k], cerr[-1 - k])  # noqa: E731
    for op, a, b in zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist()):
        ma, ea = fetch(a)
        if op == NEG:
            err.append(ea)
            continue
        mb, eb = fetch(b)
        if op == MUL:
            err.append(ma * eb + mb * ea + ea * eb + unit * (ma + ea) * (mb + eb))
        else:
            err.append(ea + eb + unit * (ma + ea + mb + eb))
    out = np.zeros(len(program.outputs))
    for col, k in enumerate(program.outputs.tolist()):
        if k != Program.ZERO:
            out[col] = fetch(k)[1]
    return out


def feeding(program: Program, outputs: np.ndarray) -> np.ndarray:
    """(inputs + instructions,) bool: the values some output marked in `outputs` (O,) reads, itself
    or through other values (its dependence cone)."""
    n = program.n_inputs
    live = np.zeros(n + program.size, dtype=bool)
    for k, marked in zip(program.outputs.tolist(), np.asarray(outputs, dtype=bool).tolist()):
        if marked and k >= 0:
            live[k] = True
    ops, first, second = program.op.tolist(), program.arg0.tolist(), program.arg1.tolist()
    for t in range(program.size - 1, -1, -1):
        if live[n + t]:
            for k in (first[t],) if ops[t] == NEG else (first[t], second[t]):
                if k >= 0:
                    live[k] = True
    return live


def shapes(program: Program, table: dict) -> list[int]:
    """(O,) each output's expression as a number, equal for two programs (shapes given one `table`)
    exactly when the output is the same operations on the same inputs and constants, operands of
    + and * in either order: such outputs evaluate to the same bits in every real type (IEEE + and
    * commute), so a rounding bound of one is a bound of the other."""
    def intern(key: tuple) -> int:
        return table.setdefault(key, len(table))

    values = [intern(("x", k)) for k in range(program.n_inputs)]
    constants = [intern(("c", float(c))) for c in program.constants.tolist()]

    def fetch(k: int) -> int:
        return values[k] if k >= 0 else constants[-1 - k]

    for op, a, b in zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist()):
        if op == NEG:
            values.append(intern((op, fetch(a))))
            continue
        x, y = fetch(a), fetch(b)
        if op in (ADD, MUL) and x > y:
            x, y = y, x
        values.append(intern((op, x, y)))
    return [intern(("zero",)) if k == Program.ZERO else fetch(k) for k in program.outputs.tolist()]


def slots(program: Program) -> tuple[np.ndarray, int]:
    """(slot of every value, number of slots): inputs keep slots 0..n_inputs-1, and each
    instruction's result takes the lowest slot free at that point (a value frees its slot
    after its last use; outputs are never freed). For the compact C evaluation."""
    size = program.n_inputs + program.size
    last = np.full(size, -1)
    for t, (a, b, op) in enumerate(zip(program.arg0.tolist(), program.arg1.tolist(), program.op.tolist())):
        for k in (a, b) if op != NEG else (a,):
            if k >= 0:
                last[k] = t
    last[[k for k in program.outputs.tolist() if k >= 0]] = program.size  # alive to the end
    slot = np.empty(size, dtype=np.int64)
    slot[: program.n_inputs] = np.arange(program.n_inputs)
    free: list[int] = []
    count = program.n_inputs
    expiring: dict[int, list[int]] = {}
    for k in range(program.n_inputs):
        if 0 <= last[k] < program.size:
            expiring.setdefault(int(last[k]), []).append(k)
    for t in range(program.size):
        for k in expiring.pop(t, []):  # operands read for the last time at t: their slots are free for t's result
            heapq.heappush(free, int(slot[k]))
        value = program.n_inputs + t
        if free:
            slot[value] = heapq.heappop(free)
        else:
            slot[value] = count
            count += 1
        if 0 <= last[value] < program.size:
            expiring.setdefault(int(last[value]), []).append(value)
        elif last[value] < 0:  # never read (cannot happen in a CSE'd program): free at once
            heapq.heappush(free, int(slot[value]))
    return slot, count

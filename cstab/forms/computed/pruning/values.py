"""Value pruning: quantities of the straight-line program replaced by constants within the error budget.

After the inertial parameters are pruned (compile.prune_parameters), the budget left buys
operations directly: a value v of the program (a velocity product, a cross-product component,
a gravity term of a light body) is replaced by a constant c, and what no longer matters folds
away (a product with 0, a sum with 0, everything only v needed).

Every removal carries a derived bound, over the certified state box (q within its range, so
cos and sin within their ranges; |qd| <= velocity, |qdd| <= acceleration):

- an interval pass bounds every value, lo_v <= v <= hi_v, and c is taken in [lo_v, hi_v]
  (0 where the interval holds it, else its midpoint);
- a reverse pass bounds |d tau_i / d v| anywhere in the box by A_iv, the sum over the paths
  from v to output i of the products of the other operands' magnitudes;
- by the mean value theorem, replacing v by c moves tau_i by at most A_iv max(hi_v - c, c - lo_v).

Two facts of RNEA tighten the passes: a vector's component is bounded by the vector's norm
(the "v", "w", "a", "dw", "f", "n", "F", "N", "Fp", "Np" that symbolic.rnea_expression records),
and d tau / d (a transmitted force) by the lever arms to the joints above it (vector_bounds).
Common subexpressions make one value of equal quantities (a body whose own force is nothing
transmits its child's force as it is), so a value's gradient bound is that of every vector it
is (role_gradient: the largest along one line to the base, whose paths include the others',
else their sum, and none where a value is also a motion vector or another body's force).

Each round of the greedy (most operations saved per share of the tightest joint's budget first)
ranks candidates by the first-order cost above, then spends what round_cost derives for the
whole set: replaced one by one, each step's value lies within the forward-propagated error of
the steps before it, and every value of every program on the way within its interval grown by
that error, which the reverse pass then reads (no bound of the unchanged program is taken for
a changed one). The longest first part of the set that fits is kept; the program is
re-simplified (constants folded, common subexpressions shared, dead code gone) and bounded
afresh; the rounds' bounds add, by the triangle inequality.

One guard: no value the mass matrix reads is touched (anything depending on qdd, and anything
feeding the coefficient of a qdd term), so the form's M(q) is that of its pruned parameters,
positive definite at every q (compile.prune_parameters keeps each body's inertia so).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ....model.recursion import backward, own_forces
from ....reduce.economies import cheapest_first
from ..program import ADD, MUL, NEG, SUB, Program, feeding

MAX_ROUNDS = 24


@dataclass(frozen=True)
class Vectors:
    """What RNEA's 3-vectors tell about the program's values (per value, inputs first):
    `norm`, a derived bound of |value| for a vector's component (inf elsewhere); `roles`, the
    (kind, body) vectors each value is a component of; `gradient` (values, n), of |d tau_i /
    d value| for a transmitted force's component (role_gradient; inf elsewhere); `frozen`, the
    force chain after those forces (never replaced, so the gradients hold). `bounds` and
    `parents` (each body's, -1 for the base) are what the gradients are made from."""

    norm: np.ndarray
    gradient: np.ndarray
    frozen: np.ndarray
    roles: tuple = ()
    bounds: dict | None = None
    parents: tuple = ()


def vector_bounds(robot, frames, parameters: np.ndarray) -> tuple[dict, dict]:
    """((kind, body) -> bound of the vector's norm, (kind, body) -> (n,) bound of the norm of
    d tau / d vector) for the vectors symbolic.rnea_expression records, over the state bounds:
    the norms are RNEA itself (model/recursion.py) in parameters.Norms, the program's own
    recursion with rotations keeping lengths: the motion, each body's force
    f = m a - h x dw + w x (m v - h x w), n = I dw + h x a + w x (I w + h x v) - v x (h x w)
    term by term, a transmitted force the sum of its subtree's moved to the joint (|r| |f|
    for the moment arm r); and d tau_i / d (F, N)_j: (r_ij x, 1) for a revolute ancestor i,
    (1, 0) for a prismatic one, with |r_ij| bounded by the placement offsets along the path."""
    from .parameters import Norms

    chain = frames.links
    n = robot.dof
    arithmetic = Norms(robot, chain, parameters=parameters)
    norms: dict = {}

    def record(kind: str, body: int, bound: float) -> None:
        norms[kind, body] = bound

    backward(arithmetic, own_forces(arithmetic, record)[1], record)
    gradients: dict = {}
    for j in range(n):
        grad_f, grad_n = np.zeros(n), np.zeros(n)
        r, i, child = 0.0, j, None
        while i >= 0:
            if child is not None:
                r += arithmetic.offset(child)
            if chain[i].prismatic:
                grad_f[i] = 1.0
            else:
                grad_f[i], grad_n[i] = r, 1.0
            child, i = i, chain[i].parent
        gradients[("F", j)], gradients[("N", j)] = grad_f, grad_n
    for j in range(n):  # (Fp, Np)_j = (R Fj, R Nj + t x R Fj) in the parent's frame: Fp_j is added to
        p = chain[j].parent  # F_p and, through t_j x Fp_j, to N_p; Np_j to N_p
        if p < 0:
            continue
        gradients[("Fp", j)] = gradients[("F", p)] + arithmetic.placement(j)[1] * gradients[("N", p)]
        gradients[("Np", j)] = gradients[("N", p)]
    return norms, gradients


def trig_interval(lower: float, upper: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """((cos min, cos max), (sin min, sin max)) over angles in [lower, upper] [rad]: the ends,
    and every multiple of pi (cos) or pi/2 + k pi (sin) between them."""
    if upper - lower >= 2 * np.pi:
        return (-1.0, 1.0), (-1.0, 1.0)

    def extremes(f, shift: float) -> tuple[float, float]:
        points = [lower, upper]
        k = np.ceil((lower - shift) / np.pi)
        while shift + k * np.pi <= upper:
            points.append(shift + k * np.pi)
            k += 1
        values = [float(f(x)) for x in points]
        return min(values), max(values)

    return extremes(np.cos, 0.0), extremes(np.sin, np.pi / 2)


def input_intervals(robot, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) of the program's 4n inputs (symbolic.inputs) over the state bounds."""
    n = robot.dof
    lo, hi = np.zeros(4 * n), np.zeros(4 * n)
    for i, (joint, offset) in enumerate(zip(robot.joints, offsets)):
        if joint.type == "prismatic":
            lo[2 * i], hi[2 * i] = joint.lower, joint.upper
        else:
            (lo[2 * i], hi[2 * i]), (lo[2 * i + 1], hi[2 * i + 1]) = trig_interval(joint.lower + offset,
                                                                                   joint.upper + offset)
        lo[2 * n + i], hi[2 * n + i] = -joint.velocity, joint.velocity
        lo[3 * n + i], hi[3 * n + i] = -joint.acceleration, joint.acceleration
    return lo, hi


def intervals(program: Program, lo: np.ndarray, hi: np.ndarray,
              clamp: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) of every value (inputs first) by interval arithmetic from the inputs' intervals,
    each value's kept within +-clamp[value] where `clamp` (a derived bound of |value|) is given."""
    low, high = [float(x) for x in lo], [float(x) for x in hi]
    limit = None if clamp is None else clamp.tolist()
    constants = program.constants.tolist()

    def fetch(k: int) -> tuple[float, float]:
        return (low[k], high[k]) if k >= 0 else (constants[-1 - k], constants[-1 - k])

    for op, a, b in zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist()):
        al, ah = fetch(a)
        if op == NEG:
            low.append(-ah), high.append(-al)
            continue
        bl, bh = fetch(b)
        if op == ADD:
            low.append(al + bl), high.append(ah + bh)
        elif op == SUB:
            low.append(al - bh), high.append(ah - bl)
        else:
            corners = (al * bl, al * bh, ah * bl, ah * bh)
            low.append(min(corners)), high.append(max(corners))
        if limit is not None:
            bound = limit[len(low) - 1]
            low[-1], high[-1] = max(low[-1], -bound), min(high[-1], bound)
    return np.array(low), np.array(high)


def adjoints(program: Program, magnitude: np.ndarray, clamp: np.ndarray | None = None) -> np.ndarray:
    """(values, outputs): A[v, i] >= |d output_i / d v| anywhere in the box where |value| <=
    magnitude: the reverse pass over |partials| (|b| for a product's a, 1 for a sum), each row
    kept within clamp[v] (a derived bound of the gradient, inf where none) where given."""
    out = np.zeros((program.n_inputs + program.size, len(program.outputs)))
    for col, k in enumerate(program.outputs.tolist()):
        if k >= 0:
            out[k, col] += 1.0
    constants = np.abs(program.constants)
    size = lambda k: magnitude[k] if k >= 0 else constants[-1 - k]  # noqa: E731
    ops, first, second = program.op.tolist(), program.arg0.tolist(), program.arg1.tolist()
    for t in range(program.size - 1, -1, -1):
        row = out[program.n_inputs + t]
        if clamp is not None:
            np.minimum(row, clamp[program.n_inputs + t], out=row)
        if not row.any():
            continue
        op, a, b = ops[t], first[t], second[t]
        if op == MUL:
            if a >= 0:
                out[a] += row * size(b)
            if b >= 0:
                out[b] += row * size(a)
        else:
            if a >= 0:
                out[a] += row
            if op != NEG and b >= 0:
                out[b] += row
    return out


def mass_matrix_values(program: Program, dof: int) -> np.ndarray:
    """(values,) bool: the values d tau / d qdd reads: those depending on qdd (inputs 3n..4n),
    and everything feeding the other operand of a product with one of them."""
    size = program.n_inputs + program.size
    depends = np.zeros(size, dtype=bool)
    depends[3 * dof : 4 * dof] = True
    ops, first, second = program.op.tolist(), program.arg0.tolist(), program.arg1.tolist()
    coefficient = np.zeros(size, dtype=bool)
    for t, (op, a, b) in enumerate(zip(ops, first, second)):
        operands = (a,) if op == NEG else (a, b)
        depends[program.n_inputs + t] = any(k >= 0 and depends[k] for k in operands)
        if op == MUL:
            for k, other in ((a, b), (b, a)):
                if k >= 0 and not depends[k] and other >= 0 and depends[other]:
                    coefficient[k] = True
    for t in range(program.size - 1, -1, -1):  # the coefficients' own inputs, back to the program's
        value = program.n_inputs + t
        if coefficient[value]:
            for k in (first[t],) if ops[t] == NEG else (first[t], second[t]):
                if k >= 0 and not depends[k]:
                    coefficient[k] = True
    return depends | coefficient


def substitute(program: Program, replace: dict[int, float]) -> Program:
    """The program with value k replaced by the constant replace[k]: constants folded (x 0, x ±1,
    + 0, constant op constant), common subexpressions shared (commutative operands ordered), and
    values no output needs removed."""
    return rewrite(program, replace)[0]


def rewrite(program: Program, replace: dict[int, float]) -> tuple[Program, np.ndarray]:
    """(substitute's program, where each old value went: its new value index, or -1 where it is
    a constant or was removed)."""
    n = program.n_inputs
    old = program.constants.tolist()
    table: dict[tuple, tuple] = {}
    instructions: list[tuple] = []
    value: list[tuple] = [("k", float(replace[k])) if k in replace else ("v", k) for k in range(n)]

    def ref(k: int) -> tuple:
        return value[k] if k >= 0 else ("k", old[-1 - k])

    def emit(op: int, x: tuple, y: tuple | None) -> tuple:
        if op == NEG:
            if x[0] == "k":
                return ("k", -x[1])
            key = (NEG, x, None)
        else:
            if x[0] == "k" and y[0] == "k":
                return ("k", x[1] + y[1] if op == ADD else x[1] - y[1] if op == SUB else x[1] * y[1])
            if op == MUL:
                for s, other in ((x, y), (y, x)):
                    if s[0] == "k" and s[1] in (0.0, 1.0, -1.0):
                        return ("k", 0.0) if s[1] == 0.0 else other if s[1] == 1.0 else emit(NEG, other, None)
            if y[0] == "k" and y[1] == 0.0:
                return x
            if x[0] == "k" and x[1] == 0.0:
                return y if op == ADD else emit(NEG, y, None)
            if op in (ADD, MUL) and x > y:
                x, y = y, x
            key = (op, x, y)
        if key not in table:
            instructions.append(key)
            table[key] = ("v", n + len(instructions) - 1)
        return table[key]

    for t, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        z = n + t
        value.append(("k", float(replace[z])) if z in replace else emit(op, ref(a), None if op == NEG else ref(b)))
    outputs = [("k", 0.0) if k == Program.ZERO else ref(k) for k in program.outputs.tolist()]
    live = np.zeros(n + len(instructions), dtype=bool)
    for r in outputs:
        if r[0] == "v":
            live[r[1]] = True
    for index in range(len(instructions) - 1, -1, -1):
        if live[n + index]:
            for r in instructions[index][1:]:
                if r is not None and r[0] == "v":
                    live[r[1]] = True
    constants: list[float] = []
    codes: dict[float, int] = {}
    renumber = list(range(n)) + [0] * len(instructions)

    def code(r: tuple) -> int:
        if r[0] == "v":
            return renumber[r[1]]
        if r[1] == 0.0:
            return Program.ZERO
        if r[1] not in codes:
            codes[r[1]] = -1 - len(constants)
            constants.append(r[1])
        return codes[r[1]]

    ops, first, second = [], [], []
    for index, (op, x, y) in enumerate(instructions):
        if live[n + index]:
            renumber[n + index] = n + len(ops)
            ops.append(op), first.append(code(x)), second.append(0 if y is None else code(y))
    shorter = Program(n_inputs=n, op=np.array(ops, dtype=np.uint8), arg0=np.array(first, dtype=np.int32),
                      arg1=np.array(second, dtype=np.int32), constants=np.array(constants, dtype=np.float64),
                      outputs=np.array([code(r) for r in outputs], dtype=np.int32))
    where = np.array([r[1] if r[0] == "v" and (r[1] < n or live[r[1]]) else -1 for r in value], dtype=np.int64)
    return shorter, np.where(where >= 0, np.array([renumber[k] if k >= 0 else -1 for k in where]), -1)


def _savings(graph: tuple, z: int, zero: bool, uses: list[int], outputs: set[int]) -> tuple[int, set[int]]:
    """(operations saved, values removed), estimated, if value z becomes a constant (0 if `zero`):
    z itself, what only it needs, and with 0 the products it zeroes and the sums it leaves.
    `graph` is _graph(program), made once for all the candidates of a round."""
    n, ops, operands, consumers = graph
    left = list(uses)
    gone: set[int] = set()
    saved = 0

    def drop(value: int) -> None:
        nonlocal saved
        stack = [value]
        while stack:
            v = stack.pop()
            if v in gone or v < n:
                continue
            gone.add(v)
            saved += 1
            for k in operands[v - n]:
                if k >= n:
                    left[k] -= 1
                    if left[k] == 0 and k not in outputs:
                        stack.append(k)

    drop(z)
    if zero:
        frontier = [z]
        while frontier:
            v = frontier.pop()
            for c in consumers.get(v, ()):
                if c in gone:
                    continue
                if ops[c - n] in (MUL, NEG):
                    if c not in outputs:
                        drop(c)
                        frontier.append(c)
                else:
                    saved += 1  # the sum keeps its other operand
                    gone.add(c)
    return saved, gone


def _graph(program: Program) -> tuple:
    """(inputs, each instruction's op and its value operands, each value's consumers), as Python lists."""
    n = program.n_inputs
    ops = program.op.tolist()
    operands = [(a,) if op == NEG else (a, b)
                for op, a, b in zip(ops, program.arg0.tolist(), program.arg1.tolist())]
    consumers: dict[int, list[int]] = {}
    for t, pair in enumerate(operands):
        for k in pair:
            if k >= 0:
                consumers.setdefault(k, []).append(n + t)
    return n, ops, operands, consumers


def prune_values(program: Program, lo: np.ndarray, hi: np.ndarray, budget: np.ndarray, dof: int,
                 vectors: Vectors | None = None, keep: np.ndarray | None = None) -> tuple[Program, np.ndarray, int]:
    """(program, cost (outputs,), values replaced): values of `program` replaced by constants while
    the derived bound of the change stays within `budget` per output, over inputs in [lo, hi];
    with `vectors`, the bounds of RNEA's vectors tighten the intervals (first round: they bound
    the unchanged program's values) and the gradients (every round: the force chain is frozen).
    No value an output marked in `keep` (outputs,) reads is touched: those outputs stay the same
    operations (program.shapes), so the unchanged program's rounding bounds still hold for them."""
    spent = np.zeros(len(program.outputs))
    replaced = 0
    size = program.n_inputs + program.size
    norm = np.full(size, np.inf) if vectors is None else vectors.norm
    gradient = None if vectors is None else vectors.gradient
    frozen = np.zeros(size, dtype=bool) if vectors is None else vectors.frozen
    roles = None if vectors is None else list(vectors.roles)
    for _ in range(MAX_ROUNDS):
        low, high = intervals(program, lo, hi, norm)
        magnitude = np.maximum(np.abs(low), np.abs(high))
        bound = adjoints(program, magnitude, gradient)
        guard = mass_matrix_values(program, dof) | frozen
        if keep is not None:
            guard = guard | feeding(program, keep)
        remaining = budget - spent
        uses = np.zeros(program.n_inputs + program.size, dtype=np.int64)
        for op, a, b in zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist()):
            for k in (a,) if op == NEG else (a, b):
                if k >= 0:
                    uses[k] += 1
        outputs = {int(k) for k in program.outputs if k >= 0}
        for k in outputs:
            uses[k] += 1
        candidates = []
        graph, use_counts = _graph(program), uses.tolist()
        for z in range(program.n_inputs, program.n_inputs + program.size):
            if guard[z]:
                continue
            options = [(0.0, magnitude[z])] if low[z] <= 0.0 <= high[z] else []
            middle = 0.5 * (low[z] + high[z])
            if middle != 0.0:
                options.append((middle, 0.5 * (high[z] - low[z])))
            for constant, deviation in options:
                cost = bound[z] * deviation
                if np.any(cost > remaining):
                    continue
                saved, gone = _savings(graph, z, constant == 0.0, use_counts, outputs)
                if saved == 0:
                    continue
                share = np.max(np.divide(cost, remaining, out=np.zeros_like(cost), where=remaining > 0))
                candidates.append((saved / max(share, 1e-300), z, constant, cost, gone))
        candidates = [candidates[i] for i in cheapest_first([-c[0] for c in candidates])]  # most saved first
        order: list[tuple[int, float]] = []
        taken: set[int] = set()
        estimate = np.zeros_like(spent)
        for _, z, constant, cost, gone in candidates:
            if z in taken or np.any(estimate + cost > remaining):
                continue
            order.append((z, constant))
            taken |= gone | {z}
            estimate = estimate + cost
        # each candidate's cost above is first-order, for the ranking; what the round spends is
        # round_cost's bound of the whole set, and the longest first part of it that fits is kept
        count, cost_round = _fitting(program, order, low, high, magnitude, gradient, remaining)
        chosen = dict(order[:count])
        if not chosen:
            break
        shorter, where = rewrite(program, chosen)
        if shorter.size >= program.size:
            break
        program, spent, replaced = shorter, spent + cost_round, replaced + len(chosen)
        norm = np.full(program.n_inputs + program.size, np.inf)  # a bound of the first program's values only
        if vectors is not None:  # a value merged from several is each of their vectors
            carried = _carried_flags(where, frozen, program)
            roles = _carried_roles(where, roles, program)
            gradient, frozen = structure(program, roles, vectors.bounds, vectors.parents, len(program.outputs))
            frozen = frozen | carried
    return program, spent, replaced


def _fitting(program: Program, order: list[tuple[int, float]], low: np.ndarray, high: np.ndarray,
             magnitude: np.ndarray, gradient: np.ndarray | None, remaining: np.ndarray) -> tuple[int, np.ndarray]:
    """(k, cost): the most replacements of `order` (value, constant), first ones first, whose
    round_cost fits `remaining`, and that cost (round_cost grows with the set)."""
    def cost(k: int) -> np.ndarray:
        return round_cost(program, dict(order[:k]), low, high, magnitude, gradient)

    full = cost(len(order)) if order else np.zeros_like(remaining)
    if np.all(full <= remaining):
        return len(order), full
    fits, over = 0, len(order)  # cost(fits) fits, cost(over) does not
    best = np.zeros_like(remaining)
    while over - fits > 1:
        middle = (fits + over) // 2
        trial = cost(middle)
        if np.all(trial <= remaining):
            fits, best = middle, trial
        else:
            over = middle
    return fits, best


def round_cost(program: Program, chosen: dict[int, float], low: np.ndarray, high: np.ndarray,
               magnitude: np.ndarray, gradient: np.ndarray | None) -> np.ndarray:
    """(outputs,) a derived bound of how far replacing every value of `chosen` (value -> constant)
    moves each output, anywhere in the box where program's values lie in [low, high].

    Replace them one by one, in program order. By the mean value theorem step m moves output i
    by at most A_i(z_m) |z_m's value before the step - c_m|, where A bounds |d output_i / d z_m|
    over every program on the way. Forward error propagation bounds how far any value of any
    program on the way (any subset replaced, a replaced value anywhere between its value and
    its constant) lies from its value in `program`: e(a + b) = e(a) + e(b), e(ab) = |a| e(b) +
    |b| e(a) + e(a) e(b), and for a replaced z the larger of that (its value before the step)
    and max(high_z - c, c - low_z) (its constant). So A is the reverse pass (adjoints) over the
    magnitudes grown by e, and z_m's value before its step is within e_before(z_m) +
    max(high - c, c - low) of c. The transmitted forces' gradient bounds stay valid: nothing
    they rest on (rotations, offsets, the force chain) is ever replaced.
    """
    n = program.n_inputs
    error = [0.0] * (n + program.size)
    mags = magnitude.tolist()
    lows, highs = low.tolist(), high.tolist()
    constants = np.abs(program.constants).tolist()
    deviation, before = {}, {}

    def fetch(k: int) -> tuple[float, float]:
        return (error[k], mags[k]) if k >= 0 else (0.0, constants[-1 - k])

    for t, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        ea, ma = fetch(a)
        if op == NEG:
            e = ea
        else:
            eb, mb = fetch(b)
            e = ma * eb + mb * ea + ea * eb if op == MUL else ea + eb
        z = n + t
        if z in chosen:
            c = chosen[z]
            deviation[z], before[z] = max(highs[z] - c, c - lows[z], 0.0), e
            e = max(e, deviation[z])
        error[z] = e
    grown = adjoints(program, magnitude + np.array(error), gradient)
    total = np.zeros(len(program.outputs))
    for z in chosen:
        total += grown[z] * (deviation[z] + before[z])
    return total


def _carried_roles(where: np.ndarray, roles, program: Program) -> list:
    """Each value's roles moved to the rewritten program's numbering: a value merged from
    several old ones is every vector they were."""
    out = [frozenset()] * (program.n_inputs + program.size)
    for old, new in enumerate(where.tolist()):
        if new >= 0 and roles[old]:
            out[new] = out[new] | roles[old]
    return out


def _carried_flags(where: np.ndarray, flags: np.ndarray, program: Program) -> np.ndarray:
    """Flags moved to the rewritten program's numbering, a merged value's set where either was."""
    out = np.zeros(program.n_inputs + program.size, dtype=bool)
    for old, new in enumerate(where.tolist()):
        if new >= 0:
            out[new] |= bool(flags[old])
    return out


def with_vectors(program: Program, records: list, norms: dict, gradients: dict, outputs: int,
                 parents: tuple[int, ...]) -> tuple[Program, Vectors]:
    """(the program of its first `outputs` outputs, its Vectors): `program` computes those and then
    every component of `records` (symbolic.rnea_expression's vectors, in order) as its outputs;
    `parents` is each body's parent (-1 for the base)."""
    head = Program(program.n_inputs, program.op, program.arg0, program.arg1, program.constants,
                   program.outputs[:outputs])
    shorter, where = rewrite(head, {})
    size = shorter.n_inputs + shorter.size
    norm = np.full(size, np.inf)
    roles: list[frozenset] = [frozenset()] * size
    column = outputs
    for kind, body, components in records:
        for _ in components:
            old = int(program.outputs[column])
            column += 1
            new = int(where[old]) if old >= 0 else -1
            if new < 0:
                continue
            norm[new] = min(norm[new], norms[kind, body])
            roles[new] = roles[new] | {(kind, body)}
    gradient, frozen = structure(shorter, roles, gradients, parents, outputs)
    return shorter, Vectors(norm=norm, gradient=gradient, frozen=frozen, roles=tuple(roles),
                            bounds=gradients, parents=tuple(parents))


def structure(program: Program, roles, bounds: dict, parents: tuple[int, ...],
              outputs: int) -> tuple[np.ndarray, np.ndarray]:
    """(gradient (values, outputs), frozen (values,)) of a program whose values are the vector
    components `roles`: role_gradient of each value, and the values computed from a transmitted
    force. A motion vector or an own force computed from a transmitted force means a value is
    two quantities that common subexpressions merged, the second with no role: the gradients
    would miss its paths, so none is used (all inf)."""
    size = program.n_inputs + program.size
    chain = np.array([any(kind in CHAIN for kind, _ in r) for r in roles], dtype=bool)
    forward = np.array([any(kind not in CHAIN for kind, _ in r) for r in roles], dtype=bool)
    frozen = np.zeros(size, dtype=bool)
    reached = chain.copy()
    for t, (op, a, b) in enumerate(zip(program.op.tolist(), program.arg0.tolist(), program.arg1.tolist())):
        if any(k >= 0 and reached[k] for k in ((a,) if op == NEG else (a, b))):
            reached[program.n_inputs + t] = frozen[program.n_inputs + t] = True
    if np.any(frozen & forward & ~chain):
        return np.full((size, outputs), np.inf), frozen
    return role_gradients(roles, bounds, parents, outputs), frozen


CHAIN = {"F": "force", "Fp": "force", "N": "moment", "Np": "moment"}  # transmitted forces, by family


def role_gradient(roles: frozenset, bounds: dict, parents: tuple[int, ...], outputs: int) -> np.ndarray:
    """(outputs,) a derived bound of |d tau / d value| for a value that is every vector
    component in `roles` at once (common subexpressions make one value of equal quantities),
    or inf where none holds. A transmitted force's bound (vector_bounds) counts every path from
    it to the torques through the forces its joint's ancestors transmit; it holds for the value
    only if the value reaches the torques through nothing else:

    - a value that is also a motion vector, or another body's own force, reaches them through
      the forward recursion as well: no bound (inf);
    - a body's own force that is also the force its joint transmits (its subtree adds nothing)
      is one quantity: its bound;
    - components of one family (forces, or moments) of bodies on one line to the base: the
      lower one's paths include the upper one's, so the largest bound counts them all;
    - otherwise the paths are disjoint and their bounds add.
    """
    chain = [r for r in roles if r[0] in CHAIN]
    if not chain:
        return np.full(outputs, np.inf)
    for kind, body in roles:
        if kind not in CHAIN and not ((kind == "f" and ("F", body) in roles) or (kind == "n" and ("N", body) in roles)):
            return np.full(outputs, np.inf)
    families = {CHAIN[kind] for kind, _ in chain}

    def ancestors(body: int) -> set[int]:
        out = set()
        while body >= 0:
            out.add(body)
            body = parents[body]
        return out

    bodies = [body for _, body in chain]
    one_line = all(a in ancestors(b) or b in ancestors(a) for a in bodies for b in bodies)
    stack = np.array([bounds[r] for r in sorted(chain)])
    return stack.max(axis=0) if len(families) == 1 and one_line else stack.sum(axis=0)


def role_gradients(roles, bounds: dict, parents: tuple[int, ...], outputs: int) -> np.ndarray:
    """(values, outputs) role_gradient of every value."""
    out = np.full((len(roles), outputs), np.inf)
    for k, r in enumerate(roles):
        if r:
            out[k] = role_gradient(r, bounds, parents, outputs)
    return out

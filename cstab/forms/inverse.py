"""Solving with a form's own mass matrix: M⁻¹(q) and the forward dynamics q̈ = M⁻¹ (τ − c − g).

Both are derived parts (forms/parts.py): functions of the form's mass matrix, gravity and
Coriolis vector, written once here as an LDLᵀ factorisation M = L D Lᵀ (L unit lower
triangular, D diagonal; no square root, so no libm) and its triangular solves, unrolled for the
robot's n into straight-line code (`Text`: the header's C) or evaluated on N states at once
(`Numbers`: numpy, every operation rounded to the header's real type in the C code's order, so
that Python and C compute the same thing):

    for j = 0 .. n-1:   w_k = L_jk d_k (k < j),  d_j = M_jj - sum_k L_jk w_k,  r_j = 1 / d_j,
                        L_ij = (M_ij - sum_k L_ik w_k) r_j  (i > j)
    L y = b (forward), z = r y, Lᵀ x = z (backward)

M⁻¹'s column j solves M x = e_j: its forward solve starts at row j (y_j = 1, the rows above 0),
and its backward solve stops at row j (rows i >= j need only rows above them), the rows above
taken from the symmetric twin: M⁻¹ is exactly symmetric. The forward dynamics solve M q̈ = b
for b = τ − (c + g) [N·m or N], c + g the gravity and Coriolis vectors (fewer operations than
the torque at q̈ = 0 for grids and plans, whose torque multiplies every M_ij by q̈_j).

The bound (`bound`, Higham, Accuracy and Stability of Numerical Algorithms, 2nd ed., ch. 8-10),
over the ranges, the state bounds and |τ_i| <= the effort limit T_i [N·m or N]:

- the computed M̂ is within B = max_i sum_j |ΔM_ij| of the exact M (its certified rows) in the
  2-norm (ΔM symmetric: ||ΔM||_2 <= ||ΔM||_∞), λ_min(M̂) >= F (the form's eigenvalue bound,
  `Form.mass_matrix_eigenvalue_bound`, for these rows) and λ_min(M) >= Fx (the exact M's
  `Form.eigenvalue_floor`, or F - B);
- the factorisation in arithmetic of unit roundoff u gives L̂ D̂ L̂ᵀ = M̂ + ΔA_f with |ΔA_f| <=
  γ_{n+3} |L̂||D̂||L̂ᵀ| (each L_ij an inner product of at most n-1 terms, each term one more
  product, and two roundings for s r_j: γ_{n+1} would do, Thm 9.3), and runs to the end with
  every d̂_j > 0 where F / max_i M̂_ii > 2 n γ_{n+3} / (1 - γ_{n+3}) (Thm 10.7's condition with
  a factor 2 to spare); the solves add γ_{2n+2} |L̂||D̂||L̂ᵀ| (Thm 8.5: forward and backward
  γ_n, r_i y_i γ_2), so (M̂ + ΔA) x̂ = b with ||ΔA||_2 <= E = γ_{3n+5} n ||M̂||_2 / (1 - n γ_{n+3})
  (|| |L̂||D̂||L̂ᵀ| ||_2 = || |R̂ᵀ||R̂| ||_2 <= n ||R̂||_2², R̂ = D̂^½ L̂ᵀ, R̂ᵀR̂ = M̂ + ΔA_f; Lemma 10.5),
  ||M̂||_2 <= max_i sum_j |M̂_ij|; E < F is required;
- so ||x̂ - M̂⁻¹ b||_2 <= E / (F - E) ||b||_2 / F, and M̂⁻¹ - M⁻¹ = M̂⁻¹ (M - M̂) M⁻¹.

M⁻¹'s row i [1/(kg·m²) or 1/kg, per row sum_j |ΔMinv_ij|]: n ε + √n B / (F Fx), ε = E / ((F - E) F)
(each entry within ε: a column's error in the 2-norm). q̈'s row i [rad/s² or m/s²]:
E / (F - E) β / F + B β / (F Fx) + ||Δb||_2 / Fx, with β >= ||b̂||_2 (from T and the magnitudes of
g and c) and Δb_i = |Δg_i| + |Δc_i| + γ_2 (T_i + |g_i| + |c_i|) (b's own two roundings). Where
F, Fx or an effort limit is missing, or a condition fails, the bound is infinite: nothing is
claimed.

With a payload (build --payload) each has a _loaded function from the loaded M, g and c, bounded
the same way from the loaded parts' bounds and magnitudes over the payload box, for a physical
load (its inertia positive semi-definite: it adds a positive semi-definite matrix to M, so the
exact arm's Fx holds, and F is Fx less the loaded M's largest row,
Form.loaded_mass_matrix_eigenvalue_bound).
"""

from __future__ import annotations

import numpy as np

FACTS = ("floor", "exact_floor", "effort")  # what `bound` reads of the form, beyond its parts' bounds
UNBOUNDED = "the mass matrix's eigenvalue bound is absent, not positive or too small for the rounding"


def gamma(k: int, unit: float) -> float:
    """Higham's γ_k = k u / (1 - k u) [1]."""
    return k * unit / (1 - k * unit)


# --- the arithmetic: numbers (numpy, rounded to a real type) or C text ----------------------------------
class Numbers:
    """Each operation on (N,) arrays, rounded to `dtype` (numpy's float32 or float64 arithmetic)."""

    def __init__(self, dtype):
        self.dtype = dtype

    def value(self, x):
        return np.asarray(x, dtype=self.dtype)

    def mul(self, a, b):
        return a * b

    def sub(self, a, b):
        return a - b

    def add(self, a, b):
        return a + b

    def neg(self, a):
        return -a

    def recip(self, a):  # outside the certified box d_j may be 0 (the callers ignore the warnings)
        return self.dtype(1) / a

    def name(self, x, label: str):
        return x


class Text:
    """Each operation as C text; `name` makes a `const <real> label = expr;` statement of it."""

    def __init__(self, real_type: str, one: str):
        self.real_type, self.one, self.lines = real_type, one, []

    def value(self, x):
        return x

    def mul(self, a, b):  # a sum is multiplied whole; a product on the right, too
        return f"{_factor(a)} * {b if ' ' not in b else '(' + b + ')'}"

    def sub(self, a, b):  # C's left-to-right: (a - b1) - b2, as Numbers computes it
        return f"{a} - {_factor(b)}"

    def add(self, a, b):
        return f"{a} + {_factor(b)}"

    def neg(self, a):
        return f"-{_factor(a)}"

    def recip(self, a):
        return f"{self.one} / {a}"

    def name(self, x, label: str):
        if x.isidentifier():  # a copy (y_0 = b_0, x_jj = r_j): the name it has
            return x
        self.lines.append(f"    const {self.real_type} {label} = {x};")
        return label


def _factor(x: str) -> str:
    """x as one operand of a subtraction: a product or a name as it is, a sum in parentheses."""
    return f"({x})" if (" - " in x or " + " in x or x.startswith("-")) else x


# --- the algorithm, once -------------------------------------------------------------------------------
def factor(ar, m, n: int):
    """(L, r) of M = L D Lᵀ, m(i, j) M's entry (i >= j): L {(i, j): L_ij, i > j}, r [1 / d_j]."""
    L, d, r = {}, [], []
    for j in range(n):
        w = [ar.name(ar.mul(L[j, k], d[k]), f"w{j}_{k}") for k in range(j)]
        s = m(j, j)
        for k in range(j):
            s = ar.sub(s, ar.mul(L[j, k], w[k]))
        d.append(ar.name(s, f"d{j}"))
        r.append(ar.name(ar.recip(d[j]), f"r{j}"))
        for i in range(j + 1, n):
            s = m(i, j)
            for k in range(j):
                s = ar.sub(s, ar.mul(L[i, k], w[k]))
            L[i, j] = ar.name(ar.mul(s, r[j]), f"L{i}_{j}")
    return L, r


def solve(ar, L, r, b: list, n: int, label: str):
    """x with L D Lᵀ x = b (b's entries: values or C text), each named `label`<i>."""
    y = []
    for i in range(n):
        s = b[i]
        for k in range(i):
            s = ar.sub(s, ar.mul(L[i, k], y[k]))
        y.append(ar.name(s, f"y{i}"))
    x = [None] * n
    for i in reversed(range(n)):
        s = ar.mul(y[i], r[i])
        for k in range(i + 1, n):
            s = ar.sub(s, ar.mul(L[k, i], x[k]))
        x[i] = ar.name(s, f"{label}{i}")
    return x


def inverse_columns(ar, L, r, n: int) -> dict:
    """{(i, j): Minv_ij, i >= j}: column j of M⁻¹ from its row j down (module docstring)."""
    out = {}
    for j in range(n):
        y = {j: None}  # y_j = 1: its products are the L entries themselves
        for i in range(j + 1, n):
            s = ar.neg(L[i, j])
            for k in range(j + 1, i):
                s = ar.sub(s, ar.mul(L[i, k], y[k]))
            y[i] = ar.name(s, f"y{i}_{j}")
        x = {}
        for i in reversed(range(j, n)):
            s = r[i] if i == j else ar.mul(y[i], r[i])
            for k in range(i + 1, n):
                s = ar.sub(s, ar.mul(L[k, i], x[k]))
            x[i] = out[i, j] = ar.name(s, f"x{i}_{j}")
    return out


# --- numpy: what form.mass_matrix_inverse and form.forward_dynamics compute -----------------------------
def inverse_values(m: np.ndarray, dtype) -> np.ndarray:
    """(N, n, n) M⁻¹ of M (N, n, n), in the header's operations rounded to `dtype`; as float64 (inf or
    NaN where an M is singular, as the header's)."""
    ar, n = Numbers(dtype), m.shape[1]
    m = m.astype(dtype)
    with np.errstate(all="ignore"):
        L, r = factor(ar, lambda i, j: m[:, i, j], n)
        cols = inverse_columns(ar, L, r, n)
    out = np.empty(m.shape, dtype=np.float64)
    for (i, j), x in cols.items():
        out[:, i, j] = out[:, j, i] = x
    return out


def forward_values(m: np.ndarray, g: np.ndarray, c: np.ndarray, tau: np.ndarray, dtype) -> np.ndarray:
    """(N, n) q̈ [rad/s² or m/s²] solving M q̈ = τ - (c + g), in the header's operations in `dtype`."""
    ar, n = Numbers(dtype), m.shape[1]
    m, g, c, tau = (x.astype(dtype) for x in (m, g, c, tau))
    b = [tau[:, i] - (c[:, i] + g[:, i]) for i in range(n)]
    with np.errstate(all="ignore"):
        L, r = factor(ar, lambda i, j: m[:, i, j], n)
        return np.stack(solve(ar, L, r, b, n, "x"), axis=1).astype(np.float64)


# --- C: the bodies of cstab_<name>_mass_matrix_inverse and _forward_dynamics ----------------------------
def _c_factor(p: str, n: int, real) -> tuple[Text, dict, list]:
    ar = Text(f"{p}_real", "1.0" + real.suffix)
    L, r = factor(ar, lambda i, j: f"M[{j * n + i}]", n)  # the upper triangle, row j: M_ji = M_ij
    return ar, L, r


def inverse_body(p: str, n: int, real, loaded: bool = False) -> str:
    """cstab_<name>_mass_matrix_inverse(q, Minv): the header's mass matrix, factorised and inverted
    (`loaded`: _loaded(q, load, Minv), of the mass matrix carrying the load)."""
    ar, L, r = _c_factor(p, n, real)
    cols = inverse_columns(ar, L, r, n)
    suffix, load = ("_loaded", "load, ") if loaded else ("", "")
    lines = [f"    {p}_real M[{n * n}];", f"    {p}_mass_matrix{suffix}(q, {load}M);", *ar.lines]
    for (i, j), x in sorted(cols.items()):
        lines.append(f"    Minv[{i * n + j}] = {x};" if i == j else f"    Minv[{i * n + j}] = Minv[{j * n + i}] = {x};")
    return "\n".join(lines) + "\n"


def forward_body(p: str, n: int, real, loaded: bool = False) -> str:
    """cstab_<name>_forward_dynamics(q, qd, tau, qdd): M, g and c from the header's own functions, then
    M qdd = tau - (c + g) solved (`loaded`: _loaded(q, qd, tau, load, qdd), from the loaded M, g, c)."""
    rhs = Text(f"{p}_real", "1.0" + real.suffix)
    b = [rhs.name(f"tau[{i}] - (cor[{i}] + g[{i}])", f"b{i}") for i in range(n)]
    ar, L, r = _c_factor(p, n, real)
    x = solve(ar, L, r, b, n, "x")
    s, load = ("_loaded", "load, ") if loaded else ("", "")
    lines = [f"    {p}_real M[{n * n}], g[{n}], cor[{n}];", f"    {p}_mass_matrix{s}(q, {load}M);",
             f"    {p}_gravity{s}(q, {load}g);", f"    {p}_coriolis{s}(q, qd, {load}cor);", *rhs.lines, *ar.lines]
    lines += [f"    qdd[{i}] = {x[i]};" for i in range(n)]
    return "\n".join(lines) + "\n"


class _Count:
    """Counts the operations of the algorithm (no values)."""

    def __init__(self):
        self.counts = {"multiplications": 0, "additions": 0}

    def value(self, x):
        return x

    def mul(self, a, b):
        self.counts["multiplications"] += 1

    def sub(self, a, b):
        self.counts["additions"] += 1

    add = sub

    def neg(self, a):
        return None

    def recip(self, a):  # a division, counted with the multiplications
        self.counts["multiplications"] += 1

    def name(self, x, label):
        return x


def inverse_operations(n: int) -> dict[str, int]:
    ar = _Count()
    L, r = factor(ar, lambda i, j: None, n)
    inverse_columns(ar, L, r, n)
    return ar.counts


def forward_operations(n: int) -> dict[str, int]:
    ar = _Count()
    ar.counts["additions"] += 2 * n  # b = tau - (c + g)
    L, r = factor(ar, lambda i, j: None, n)
    solve(ar, L, r, [None] * n, n, "x")
    return ar.counts


# --- the certified bounds (module docstring) ----------------------------------------------------------
def _solve_terms(bounds: dict, magnitudes: dict, unit: float, floor, exact_floor):
    """(E / (F - E) / F: the rounding per unit ||b||_2, B / (F Fx), 1 / Fx) or None where nothing is proven."""
    m_rows, m_size = np.asarray(bounds["mass_matrix"]), np.asarray(magnitudes["mass_matrix"])
    n = len(m_rows)
    big = float(m_rows.max())
    if floor is None or not np.isfinite(big) or not np.all(np.isfinite(m_size)):
        return None
    f = float(floor)
    fx = max(f - big, float(exact_floor) if exact_floor is not None else -np.inf)
    g_factor = gamma(n + 3, unit)
    if f <= 0 or fx <= 0 or n * g_factor >= 1:
        return None
    norm = float(m_size.max())  # ||M̂||_2 <= ||M̂||_∞, and max_i M̂_ii <= it
    if f / norm <= 2 * n * g_factor / (1 - g_factor):  # the factorisation might meet d_j <= 0
        return None
    e = gamma(3 * n + 5, unit) * n * norm / (1 - n * g_factor)
    if e >= f:
        return None
    return e / (f - e) / f, big / (f * fx), 1.0 / fx


def inverse_bound(bounds: dict, magnitudes: dict, velocity, acceleration, unit: float, floor=None, exact_floor=None,
                  effort=None) -> np.ndarray:
    """(n,) per row of M⁻¹ [1/(kg·m²) or 1/kg, sum_j |ΔMinv_ij|] (module docstring); inf where unproven."""
    n = len(bounds["mass_matrix"])
    terms = _solve_terms(bounds, magnitudes, unit, floor, exact_floor)
    if terms is None:
        return np.full(n, np.inf)
    rounding, model, _ = terms
    return np.full(n, n * rounding + np.sqrt(n) * model)


def forward_bound(bounds: dict, magnitudes: dict, velocity, acceleration, unit: float, floor=None, exact_floor=None,
                  effort=None) -> np.ndarray:
    """(n,) per row of q̈ [rad/s² or m/s²] over |τ_i| <= effort_i (module docstring); inf where unproven."""
    n = len(bounds["mass_matrix"])
    terms = _solve_terms(bounds, magnitudes, unit, floor, exact_floor)
    effort = None if effort is None else np.asarray([np.inf if e is None else e for e in effort], dtype=float)
    if terms is None or effort is None or not np.all(np.isfinite(effort)) or np.any(effort <= 0):
        return np.full(n, np.inf)
    rounding, model, inverse = terms
    size = effort + np.asarray(magnitudes["gravity"]) + np.asarray(magnitudes["coriolis"])
    beta = float(np.linalg.norm(size)) * (1 + gamma(2, unit))
    db = np.asarray(bounds["gravity"]) + np.asarray(bounds["coriolis"]) + gamma(2, unit) * size
    return np.full(n, (rounding + model) * beta + float(np.linalg.norm(db)) * inverse)


# --- Pinocchio's values: the truth both are checked against --------------------------------------------
def inverse_reference(robot, q: np.ndarray, qd=None, qdd=None) -> np.ndarray:
    """(N, n, n) Pinocchio's computeMinverse (upper triangle, symmetrised) at q."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    out = []
    for x in robot.configuration(q).T:
        upper = np.triu(pin.computeMinverse(model, data, x))
        out.append(upper + np.triu(upper, 1).T)
    return np.array(out)


def forward_reference(robot, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """(N, n) Pinocchio's aba(q, qd, tau) [rad/s² or m/s²]."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    return np.array([pin.aba(model, data, x, v, t).copy() for x, v, t in zip(robot.configuration(q).T, qd, tau)])

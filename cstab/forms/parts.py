"""The model's parts every form computes: each one definition (`Part`), registered by name.

A part is a function of the state that a header computes as cstab_<name>_<part>(): the torque,
gravity, the mass matrix, the Coriolis vector and the Christoffel matrix. Its definition says
what it reads (q, qd, qdd, tau, payload: its C arguments, in order), the array it writes and its
shape as a function of the joints n, the unit of its per-row measure (the bound of a part is
per row of its first axis: |error| for a vector, sum_j |error_ij| for a matrix), the error
weights that turn coefficient errors into its bound (grids, plans), Pinocchio's value of it
(`reference`, the truth its bound is checked against), its C comment, its Python method
(`form.<name>(...)`, and `form.part(name, ...)`) and its `eval --quantity` spelling (the name,
with - or _). Everything that lists, shapes, emits, stores, evaluates, bounds or checks parts
reads it here.

A *primitive* part is computed by each form family its own way (grids and plans from the
coefficients of `kinds`, computed forms by a straight-line program of their own). A *derived*
part is a function of other parts' values (`depends`): `combine` computes it in numpy, `c_body`
in C from the other parts' C functions, and `bound` derives its certified bound from theirs (and
from a bound of their magnitude, for its own rounding), so that it needs no family's code at
all: registering it (`register_part`) puts it in every form's header, Python, `eval --quantity`
and `inspect`. Primitive parts carrying a payload (build --payload) have a `<part>_loaded`
function; derived parts do where they say so (`loads`: mass_matrix_inverse, forward_dynamics).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import CstabError, UnknownPart
from ..model.coefficients import C, CoefficientSet, G, I
from . import inverse

INPUTS = ("q", "qd", "qdd", "tau", "payload")  # what a part may read, in the order of its C arguments
LOADED = "_loaded"  # suffix of a part's function that carries a payload (build --payload)
FACTS = inverse.FACTS  # what a derived part's bound may read of the form (`facts`)


@dataclass(frozen=True)
class Part:
    """One part of the model's dynamics, as every form computes it."""

    name: str  # a C identifier: cstab_<robot>_<name>(), form.<name>(), HDF5 group, inspect key
    about: str  # its C function's comment ({NAME}: the header's name in capitals, {name}: as given)
    inputs: tuple[str, ...]  # of INPUTS, in the order of its C arguments
    output: str  # the C array it writes
    shape: Callable[[int], tuple[int, ...]]  # n joints -> the shape of its value at one state
    unit: str  # of its per-row measure
    kinds: tuple[int, ...] = ()  # the coefficients (G, I, C) it is made of, for grids and plans
    weights: Callable | None = None  # (CoefficientSet, velocity, acceleration) -> (K, rows) error weights
    reference: Callable | None = None  # (robot, q, qd, qdd or tau: its third input) -> (N, *shape): Pinocchio's
    symmetric: bool = False  # a square matrix computed (and stored) as its upper triangle, row by row
    depends: tuple[str, ...] = ()  # a derived part: the parts it is computed from
    combine: Callable | None = None  # derived: (values: part -> (N, *shape), q, qd, dtype[, tau=]) -> (N, *shape)
    c_body: Callable | None = None  # derived: (prefix, n, real: Real[, loaded=]) -> C body calling <prefix>_<depends>()
    bound: Callable | None = None  # derived: (bounds, magnitudes, velocity, acceleration, unit) -> (rows,)
    operations: Callable | None = None  # derived: n -> {"multiplications", "additions"} of its own arithmetic
    reals: tuple[str, ...] = ("float", "double", "fixed32")  # the real types its C function exists in
    facts: tuple[str, ...] = ()  # derived: what its bound reads of the form beyond its parts' bounds (FACTS)
    unbounded: str = "no derived bound"  # why, where its bound is infinite (printed: 'not bounded (why)')
    loads: bool = False  # derived: also a <name>_loaded function, c_body(..., loaded=True) calling the loaded parts

    @property
    def derived(self) -> bool:
        return bool(self.depends)

    @property
    def loadable(self) -> bool:
        """Has it a <name>_loaded function in a header built with --payload?"""
        return not self.derived

    @property
    def quantity(self) -> str:
        """Its `cstab eval --quantity` spelling (the name with - or _ is accepted)."""
        return self.name.replace("_", "-")

    @property
    def method(self) -> str:
        """Its Python method on every form: form.<method>(q[, qd], mode=None, payload=None, native=True)."""
        return self.name

    def size(self, n: int) -> int:
        """Numbers of its value at one state."""
        return int(np.prod(self.shape(n)))

    def rows(self, n: int) -> int:
        """Rows of its bound (the first axis of its value)."""
        return self.shape(n)[0]

    def outputs(self, n: int) -> int:
        """Outputs of a program computing it: the upper triangle of a symmetric matrix, else every entry."""
        return n * (n + 1) // 2 if self.symmetric else self.size(n)

    def arguments(self) -> tuple[str, ...]:
        """Its C arguments (R: the real type, P: the payload struct), inputs then output."""
        return tuple(f"const R {x}[]" for x in self.inputs if x != "payload") + (f"R {self.output}[]",)

    def shaped(self, values: np.ndarray, n: int) -> np.ndarray:
        """(N, size) values of an n-joint robot, row-major, as (N, *shape)."""
        return np.asarray(values).reshape((len(values),) + self.shape(n))

    def measure(self, error: np.ndarray) -> np.ndarray:
        """(N, rows) the per-row measure of |error| (N, *shape): the row's entries summed."""
        error = np.abs(np.asarray(error))
        return error.reshape(error.shape[0], error.shape[1], -1).sum(axis=2)

    def columns(self, joints: list[str]) -> list[str]:
        """`cstab eval`'s CSV header: the joint names, ROW:COLUMN joint pairs of an n x n matrix
        (row-major), else <name>[k]."""
        n = len(joints)
        if self.shape(n) == (n,):
            return list(joints)
        if self.shape(n) == (n, n):
            return [f"{a}:{b}" for a in joints for b in joints]
        return [self.name] if self.size(n) == 1 else [f"{self.name}[{k}]" for k in range(self.size(n))]

    def row_names(self, joints) -> list[str]:
        """The name of each row of its bound: the joint's for a part with a row per joint."""
        n = len(joints)
        if self.rows(n) == n:
            return [j.name for j in joints]
        return [self.name] if self.rows(n) == 1 else [f"{self.name}[{k}]" for k in range(self.rows(n))]


_PARTS: dict[str, Part] = {}


def register_part(part: Part) -> Part:
    """Make `part` one of the model's parts, after those registered before it (its dependencies
    first): every form then lists, emits, evaluates, bounds and checks it."""
    if not part.name.isidentifier() or part.name in _PARTS or part.name.endswith(LOADED):
        raise ValueError(f"part name {part.name!r}: a new C identifier, not ending in {LOADED}")
    if not set(part.inputs) <= set(INPUTS) or "q" not in part.inputs:
        raise ValueError(f"part {part.name}: inputs {part.inputs} must read q and be among {', '.join(INPUTS)}")
    missing = [d for d in part.depends if d not in _PARTS or _PARTS[d].derived]
    if missing:
        raise ValueError(f"part {part.name}: it depends on {', '.join(missing)}, which are not primitive parts")
    if part.derived and None in (part.combine, part.c_body, part.bound, part.operations):
        raise ValueError(f"part {part.name}: a derived part says how to combine, emit, bound and count it")
    if not set(part.facts) <= set(FACTS):
        raise ValueError(f"part {part.name}: its bound reads {part.facts}, of which cstab knows {', '.join(FACTS)}")
    _PARTS[part.name] = part
    return part


def unregister_part(name: str) -> None:
    """Withdraw a part a plugin registered (a built-in one stays)."""
    if name in BUILTIN:
        raise ValueError(f"{name} is one of cstab's own parts")
    _PARTS.pop(name, None)


def parts() -> tuple[Part, ...]:
    """Every part, in registration order (the torque first)."""
    return tuple(_PARTS.values())


def names() -> tuple[str, ...]:
    return tuple(_PARTS)


def primitive() -> tuple[str, ...]:
    """The parts each form family computes its own way (the others are derived from them)."""
    return tuple(name for name, p in _PARTS.items() if not p.derived)


def derived() -> tuple[str, ...]:
    return tuple(name for name, p in _PARTS.items() if p.derived)


def derivable(real: str, have) -> tuple[str, ...]:
    """The derived parts a `real` header holding the parts `have` can add (forms/native.py's headers)."""
    return tuple(name for name, p in _PARTS.items() if p.derived and real in p.reals and set(p.depends) <= set(have))


def derived_loaded(have) -> tuple[str, ...]:
    """The derived parts of `have` with a <name>_loaded function (Part.loads) in a header built with
    --payload, from the loaded parts' functions (Form.certified_loaded bounds them, from the loaded
    parts' bounds and magnitudes, for a physical load)."""
    have = set(have)  # frames' parts among them are none of these
    return tuple(name for name, p in _PARTS.items() if name in have and p.derived and p.loads)


def loadable() -> tuple[str, ...]:
    """The parts with a <part>_loaded function in a header built with --payload."""
    return tuple(name for name, p in _PARTS.items() if p.loadable)


def part(name: str) -> Part:
    """The part spelt `name` (mass_matrix or mass-matrix), or UnknownPart saying which it may be."""
    from ..model.per_joint import suggest

    key = str(name).strip().replace("-", "_")
    if key in _PARTS:
        return _PARTS[key]
    raise UnknownPart(f" {name!r}: no such part; {suggest(key, list(_PARTS), 'parts')}", value=name)


def ordered(wanted) -> tuple[str, ...]:
    """`wanted` (names, either spelling; each checked) in registration order, without repeats."""
    keys = {part(name).name for name in wanted}
    return tuple(name for name in _PARTS if name in keys)


def closure(wanted) -> tuple[str, ...]:
    """`wanted` and the parts its derived parts are computed from, in registration order."""
    keys = set(ordered(wanted))
    keys |= {d for name in keys for d in _PARTS[name].depends}
    return tuple(name for name in _PARTS if name in keys)


def loaded_name(name: str) -> str:
    return name + LOADED


def base_name(function: str) -> str:
    """The part of a header's function: mass_matrix of mass_matrix_loaded."""
    return function.removesuffix(LOADED)


def derived_bound(p: Part, bounds: dict, magnitudes: dict, velocity: np.ndarray, acceleration: np.ndarray,
                  unit: float, form=None, mode: str | None = None, loaded: bool = False) -> np.ndarray:
    """(rows,) certified bound of a derived part computed in arithmetic of unit roundoff `unit`
    from its dependencies' values, each within bounds[d] (per row) of the model's, and at most
    magnitudes[d] (per row, the part's measure of |value| as computed: its error included); a part
    whose bound reads facts of the form (`Part.facts`) gets them from `form` in `mode` (facts; `loaded`:
    of its loaded function, the bounds and magnitudes those of the loaded parts)."""
    extra = facts(form, mode, bounds, p.facts, loaded) if p.facts else {}
    return np.asarray(p.bound({d: bounds[d] for d in p.depends}, {d: magnitudes[d] for d in p.depends},
                              velocity, acceleration, unit, **extra), dtype=float)


def facts(form, mode: str | None, bounds: dict, wanted, loaded: bool = False) -> dict:
    """What a derived part's bound reads of the form (FACTS): `floor`, the derived lower bound of
    lambda_min of the form's M as computed, within bounds["mass_matrix"] of the exact one
    (Form.mass_matrix_eigenvalue_bound; `loaded`: of the loaded M, for a physical load,
    Form.loaded_mass_matrix_eigenvalue_bound) [kg·m² or kg]; `exact_floor`, the exact M's
    (Form.eigenvalue_floor: the exact arm's, which a physical load only raises); `effort`, the
    joints' effort limits [N·m or N] (None where a URDF has none). None where the form has none."""
    out = {}
    if "floor" in wanted:
        rows = bounds.get("mass_matrix")
        out["floor"] = (None if form is None or rows is None else form.loaded_mass_matrix_eigenvalue_bound(rows)
                        if loaded else form.mass_matrix_eigenvalue_bound(mode, rows=rows))
    if "exact_floor" in wanted:
        out["exact_floor"] = getattr(form, "eigenvalue_floor", None)
    if "effort" in wanted:
        out["effort"] = None if form is None else [j.effort for j in form.joints]
    return out


# --- cstab's own parts -----------------------------------------------------------------------------
def _weights(rule: Callable) -> Callable:
    """Error weights (K, n) from a rule per coefficient: rule(kind, i, j, k, velocity, acceleration)
    -> [(row, weight)] for a coefficient of the part's kinds, how much an error of 1 in it moves the
    row's measure at the worst state."""
    def weights(cs: CoefficientSet, velocity: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
        out = np.zeros((cs.size, cs.n))
        for p, (kind, i, j, k) in enumerate(cs.ids.tolist()):
            for row, w in rule(kind, i, j, k, velocity, acceleration):
                out[p, row] = w
        return out
    return weights


def _torque_weights(cs: CoefficientSet, velocity: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
    return cs.contribution_bounds(cs.ids, np.ones(cs.size), cs.feature_bounds(velocity, acceleration))


def _christoffel_rule(kind, i, j, k, velocity, acceleration):
    """sum_j |dC_ij|: C_ijj moves C_ij by qd_j; C_ijk (j < k) moves C_ij and C_ik by half."""
    if kind != C:
        return []
    return [(i, velocity[j] if j == k else 0.5 * (velocity[j] + velocity[k]))]


def _per_state(robot, q, fn) -> np.ndarray:
    model = robot.model
    data = model.createData()
    return np.array([fn(model, data, x, k) for k, x in enumerate(robot.configuration(q).T)])


def _rnea(robot, q, qd, qdd):
    import pinocchio as pin

    return _per_state(robot, q, lambda m, d, x, k: pin.rnea(m, d, x, qd[k], qdd[k]).copy())


def _gravity(robot, q, qd=None, qdd=None):
    import pinocchio as pin

    return _per_state(robot, q, lambda m, d, x, k: pin.computeGeneralizedGravity(m, d, x).copy())


def _crba(robot, q, qd=None, qdd=None):
    import pinocchio as pin

    def full(m, d, x, k):
        upper = np.triu(pin.crba(m, d, x))  # Pinocchio fills the upper triangle
        return upper + np.triu(upper, 1).T
    return _per_state(robot, q, full)


def _coriolis(robot, q, qd, qdd=None):
    import pinocchio as pin

    return _per_state(robot, q, lambda m, d, x, k: (pin.nonLinearEffects(m, d, x, qd[k])
                                                      - pin.computeGeneralizedGravity(m, d, x)).copy())


def _christoffel(robot, q, qd, qdd=None):
    """C_ij = sum_k Gamma_ijk qd_k from rnea's velocity probes: Gamma_ijj = rnea(q, e_j, 0) - g,
    Gamma_ijk = (rnea(q, e_j + e_k, 0) - g - Gamma_.jj - Gamma_.kk) / 2 (j != k)."""
    import pinocchio as pin

    def one(m, d, x, s):
        n = m.nv
        zero, eye = np.zeros(n), np.eye(n)
        g = pin.rnea(m, d, x, zero, zero).copy()
        diag = [pin.rnea(m, d, x, eye[j], zero) - g for j in range(n)]
        out = np.zeros((n, n))
        for j in range(n):
            out[:, j] += diag[j] * qd[s][j]
            for k in range(j + 1, n):
                half = 0.5 * (pin.rnea(m, d, x, eye[j] + eye[k], zero) - g - diag[j] - diag[k])
                out[:, j] += half * qd[s][k]
                out[:, k] += half * qd[s][j]
        return out
    return _per_state(robot, q, one)


def _vector(n: int) -> tuple[int, ...]:
    return (n,)


def _square(n: int) -> tuple[int, ...]:
    return (n, n)


BUILTIN = tuple(register_part(p).name for p in (
    Part("torque", "Torques tau [N·m or N] at positions q [rad or m], velocities qd [rad/s or m/s]\n"
                   "   and accelerations qdd [rad/s² or m/s²]; each array has CSTAB_{NAME}_DOF entries.",
         ("q", "qd", "qdd"), "tau", _vector, "N·m or N", (G, I, C), _torque_weights, _rnea),
    Part("gravity", "Gravity torques g = G(q) [N·m or N]: what holds the arm still at q.",
         ("q",), "g", _vector, "N·m or N", (G,),
         _weights(lambda kind, i, j, k, v, a: [(i, 1.0)] if kind == G else []), _gravity),
    Part("mass_matrix", "Mass matrix M(q) [kg·m² or kg]: CSTAB_{NAME}_DOF * CSTAB_{NAME}_DOF entries, row-major,\n"
                        "   full and symmetric (M[i * DOF + j] = M[j * DOF + i]).",
         ("q",), "M", _square, "kg·m² or kg, per row: sum_j |dM_ij|", (I,),
         # I_ij in row i and its symmetric twin in row j (the same entry when i == j)
         _weights(lambda kind, i, j, k, v, a: [(i, 1.0), (j, 1.0)] if kind == I else []), _crba, symmetric=True),
    Part("coriolis", "Coriolis and centrifugal torques cor_i = c_i = sum_{j<=k} C_ijk(q) qd_j qd_k [N·m or N]:\n"
                     "   tau = M qdd + c + g (+ friction, for a fitted robot).",
         ("q", "qd"), "cor", _vector, "N·m or N", (C,),
         _weights(lambda kind, i, j, k, v, a: [(i, v[j] * v[k])] if kind == C else []), _coriolis),
    Part("coriolis_matrix", "Coriolis matrix C(q, qd) [N·m·s or N·s], row-major, DOF * DOF: the Christoffel\n"
                            "   matrix C_ij = sum_k Gamma_ijk qd_k (Gamma_ijk = C_ijk / 2 for j != k, Gamma_ijj = "
                            "C_ijj),\n   so C qd = c and C + C^T = dM/dt.",
         ("q", "qd"), "C", _square, "N·m·s or N·s, per row: sum_j |dC_ij|", (C,), _weights(_christoffel_rule),
         _christoffel),
    Part("mass_matrix_inverse", "Inverse mass matrix M(q)^-1 [1/(kg·m²) or 1/kg], row-major, symmetric: an LDL^T of\n"
                                "   cstab_{name}_mass_matrix's M, inverted (forms/inverse.py; no libm).",
         ("q",), "Minv", _square, "1/(kg·m²) or 1/kg, per row: sum_j |dMinv_ij|",
         reference=inverse.inverse_reference, depends=("mass_matrix",),
         combine=lambda values, q, qd, dtype: inverse.inverse_values(values["mass_matrix"], dtype),
         c_body=inverse.inverse_body, bound=inverse.inverse_bound, operations=inverse.inverse_operations,
         reals=("float", "double"), facts=FACTS, unbounded=inverse.UNBOUNDED, loads=True),
    Part("forward_dynamics", "Forward dynamics: accelerations qdd [rad/s² or m/s²] solving M(q) qdd = tau - c(q, qd) - g(q)\n"
                             "   at torques tau [N·m or N] (no friction): an LDL^T of the header's M\n"
                             "   (forms/inverse.py); certified for |tau| within the joints' effort limits.",
         ("q", "qd", "tau"), "qdd", _vector, "rad/s² or m/s², over |tau_i| <= effort_i", reference=inverse.forward_reference,
         depends=("mass_matrix", "gravity", "coriolis"),
         combine=lambda values, q, qd, dtype, tau: inverse.forward_values(
             values["mass_matrix"], values["gravity"], values["coriolis"], tau, dtype),
         c_body=inverse.forward_body, bound=inverse.forward_bound, operations=inverse.forward_operations,
         reals=("float", "double"), facts=FACTS, unbounded=inverse.UNBOUNDED + ", or a joint without an effort limit",
         loads=True),
))


@dataclass(frozen=True)
class FramePart:
    """One part of a frame's kinematics (issue 33): no function of the dynamics (no Part: it takes
    a frame index, reads no coefficient), a header function cstab_<name>_<part>(int f, ...) of
    the frames a form carries (form.kinematics), form.<part>(q, ...) and `eval --quantity`."""

    name: str  # cstab_<robot>_<name>(), form.<name>(), HDF5 dataset, inspect key
    about: str  # its C comment ({NAME}, {name} as in Part.about)
    inputs: tuple[str, ...]  # of ("q", "qd"), after the frame index f
    output: str  # the C array it writes
    shape: Callable[[int], tuple[int, ...]]  # n joints -> the shape of its value at one state
    unit: str  # of its rows' bounds, as printed within [...]

    @property
    def quantity(self) -> str:
        return self.name.replace("_", "-")

    def size(self, n: int) -> int:
        return int(np.prod(self.shape(n)))

    def arguments(self, dof: str) -> tuple[str, ...]:
        """Its C arguments (R: the real type), the frame index, the inputs, the output."""
        return ("int f", *(f"const R {x}[{dof}]" for x in self.inputs),
                f"R {self.output}[{self.size_text(dof)}]")

    def size_text(self, dof: str) -> str:
        """Its size as C text in the macro `dof`: a constant, or a multiple of DOF (its shape has n
        at most once, as a factor)."""
        one, two = self.size(1), self.size(2)
        return str(one) if one == two else f"{two - one} * {dof}" if two == 2 * one else _too_complex(self.name)

    def row_names(self) -> list[str]:
        """The name of each row of its bound: the pose's 16 entries, the 6 rows of J and J̇ q̇."""
        if self.name == "pose":
            return [f"T[{r}][{c}]" for r in range(4) for c in range(4)]
        return ["vx", "vy", "vz", "wx", "wy", "wz"]


def _too_complex(name: str) -> str:
    raise CstabError(f"internal error: frame part {name}'s size is not a constant or a multiple of DOF")


FRAME_PARTS = {p.name: p for p in (
    FramePart("pose", "Frame f's pose at q: the 4x4 homogeneous transform from the frame to the base, row-major\n"
              "   (T[0..2][0..2] its rotation [1], T[0..2][3] its origin [m], the last row 0 0 0 1).",
              ("q",), "T", lambda n: (4, 4), "1 rotation, m origin"),
    FramePart("jacobian", "Frame f's Jacobian at q, 6 x DOF row-major: rows vx vy vz [m/s] wx wy wz [rad/s] per unit\n"
              "   joint rate, world-aligned axes at the frame's origin (Pinocchio's LOCAL_WORLD_ALIGNED,\n"
              "   libfranka's zeroJacobian).",
              ("q",), "J", lambda n: (6, n), "m/s or rad/s per unit rate, per row: sum_j |dJ_ij|"),
    FramePart("jacobian_dot_qd", "J̇ q̇ of frame f at (q, qd): its classical acceleration at q̈ = 0 in the Jacobian's\n"
              "   axes, vx vy vz [m/s²] wx wy wz [rad/s²] (ẍ = J q̈ + J̇ q̇).",
              ("q", "qd"), "a", lambda n: (6,), "m/s², rad/s²"),
)}

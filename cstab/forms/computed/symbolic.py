"""Recursive Newton-Euler inverse dynamics as a CasADi SX expression, specialised to one robot.

Constants are folded while the expression is built: a product with an exact 0 or ±1 is
never formed (frames.py makes placement entries within 1e-12 of 0 or ±1 exact). Common subexpressions are then
shared by `casadi.cse`. The expression's inputs are, per joint i, x[2i], x[2i+1] =
cos, sin of q_i + offset_i (revolute; the frames' angle offset) or q_i [m], unused (prismatic); then qd at 2n + i [rad/s or
m/s] and qdd at 3n + i [rad/s² or m/s²]. Its outputs are the n torques [N·m or N].

With a payload (model/payload.py) the input vector has 10 more entries after qdd, at 4n .. 4n + 9:
the load's mass [kg], com (3) [m] in its LINK's frame and inertia about the com (6) [kg·m²].
RNEA adds the load's Newton-Euler force to its body's (recursion.payload_force); the composite-
rigid-body algorithm adds its dynamic parameters to the body's (`payload_parameters`).

Joint i's frame sits at placement (R_p, p_p) in its parent's frame, then rotates about (or
slides along) its unit axis u (frames.py chooses the frames). The gravity enters as the base's
acceleration (-g), so every term of RNEA is here, including gravity. The recursions themselves
are model/recursion.py's, in this module's arithmetic (`Symbolic`).
"""

from __future__ import annotations

import numpy as np

from ...model.payload import INERTIA_MATRIX
from ...model.recursion import Arithmetic, Load, crba, rnea
from .frames import Frames, snap


# Arithmetic on Python floats (constants, folded at once) and SX scalars alike.
def _is_const(x) -> bool:
    return isinstance(x, float)


def add(a, b):
    if _is_const(a) and a == 0.0:
        return b
    if _is_const(b) and b == 0.0:
        return a
    return a + b


def neg(a):
    return -a if not (_is_const(a) and a == 0.0) else 0.0


def sub(a, b):
    if _is_const(b) and b == 0.0:
        return a
    if _is_const(a) and a == 0.0:
        return neg(b)
    return a - b


def mul(a, b):
    for x, y in ((a, b), (b, a)):
        if _is_const(x):
            if x == 0.0:
                return 0.0
            if x == 1.0:
                return y
            if x == -1.0:
                return neg(y)
    return a * b


def _sum(items):
    out = 0.0
    for x in items:
        out = add(out, x)
    return out


def vadd(u, v):
    return [add(a, b) for a, b in zip(u, v)]


def vsub(u, v):
    return [sub(a, b) for a, b in zip(u, v)]


def scale(s, v):
    return [mul(s, x) for x in v]


def cross(u, v):
    return [sub(mul(u[1], v[2]), mul(u[2], v[1])),
            sub(mul(u[2], v[0]), mul(u[0], v[2])),
            sub(mul(u[0], v[1]), mul(u[1], v[0]))]


def dot(u, v):
    return _sum(mul(a, b) for a, b in zip(u, v))


def matvec(m, v):
    """m (3x3 of floats or SX) times v."""
    return [_sum(mul(m[r][c], v[c]) for c in range(3)) for r in range(3)]


def transpose(m):
    return [[m[c][r] for c in range(3)] for r in range(3)]


def constant_matrix(m: np.ndarray):
    return [[float(x) for x in row] for row in m]


def joint_rotation(axis: np.ndarray, c, s):
    """Rotation by the angle whose cosine and sine are (c, s) about unit `axis`:
    Rodrigues' I + s K + (1 - c) K^2, with the exact zeros of K folded away."""
    x, y, z = (float(a) for a in axis)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    kk = k @ k
    one_minus_c = sub(1.0, c)
    return [[add(add(float(r == col), mul(s, float(k[r, col]))), mul(one_minus_c, float(kk[r, col])))
             for col in range(3)] for r in range(3)]


def _rotation(axis, c, s):
    """The joint rotation, its (1 - c) K^2 part written as c where the axis is a unit axis."""
    x, y, z = (abs(float(a)) for a in axis)
    if sorted((x, y, z)) == [0.0, 0.0, 1.0]:  # about a coordinate axis: only c and s appear
        i = int(np.argmax([x, y, z]))
        sign = float(np.sign(axis[i]))
        m = [[1.0 if r == cc else 0.0 for cc in range(3)] for r in range(3)]
        j, k = (i + 1) % 3, (i + 2) % 3
        ss = mul(sign, s)
        m[j][j], m[k][k], m[j][k], m[k][j] = c, c, neg(ss), ss
        return m
    return joint_rotation(axis, c, s)


def payload_parameters(raw, area: np.ndarray) -> list:
    """The 10 dynamic parameters, in the frame of the body the load rides on, of the load whose
    mass, com and inertia about the com (LINK's frame) are the SX entries `raw`: first about
    LINK's origin, h = m c and I_o = I_c + (h . c) 1 - h c^T (symmetric: h c^T = m c c^T),
    then through `area` (Frames.payload_map), a constant linear map."""
    m, c, inertia = raw[0], [raw[1], raw[2], raw[3]], [raw[4 + k] for k in range(6)]
    h = scale(m, c)
    hc = dot(h, c)
    about = [add(inertia[INERTIA_MATRIX[r][col]], sub(hc if r == col else 0.0, mul(h[r], c[col])))
             for r, col in ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))]
    link = [m, *h, *about]
    return [_sum(mul(float(area[row, k]), link[k]) for k in range(10)) for row in range(10)]


def _inputs(robot, frames: Frames, payload, as_parameters: bool):
    """The SX input vector (4n, or 4n + 10 with a payload) and each body's parameters' symbolic
    part: with `as_parameters`, the load's parameters on the body it rides on; zeros elsewhere."""
    import casadi as ca

    n = robot.dof
    x = ca.SX.sym("x", 4 * n + (0 if payload is None else 10))
    extra = [[0.0] * 10 for _ in range(n)]
    if payload is not None and as_parameters:
        extra[payload.joint] = payload_parameters([x[4 * n + k] for k in range(10)], frames.payload_map(payload))
    return x, extra


def link_placement(frames: Frames, spec) -> tuple[np.ndarray, np.ndarray]:
    """(rotation, translation [m]) of the load's LINK in the frame of the body it rides on."""
    rotation, translation = frames.joint_frames[spec.joint]
    return snap(rotation @ spec.rotation), snap(rotation @ spec.translation + translation)


def _positions(robot, frames: Frames, x, held: dict[int, float]):
    """position(i): (cos, sin) of joint i + its frame's offset, or (q, None) for a prismatic one;
    a held joint's as constants."""
    def position(i: int):
        if i in held:
            value = float(held[i])
            if robot.joints[i].type == "prismatic":
                return value, None
            angle = value + frames.links[i].offset
            return float(snap(np.cos(angle))), float(snap(np.sin(angle)))
        return x[2 * i], x[2 * i + 1]
    return position


def _sym(m):
    """A symmetric 3x3 (list of rows) from its upper triangle, folded constants kept."""
    return [[m[min(r, c)][max(r, c)] for c in range(3)] for r in range(3)]


def rotate_inertia(r, io):
    """R Io R^T for symmetric Io (the upper triangle computed, mirrored)."""
    a = [[_sum(mul(r[i][k], io[k][j]) for k in range(3)) for j in range(3)] for i in range(3)]
    return _sym([[_sum(mul(a[i][k], r[j][k]) for k in range(3)) if j >= i else 0.0 for j in range(3)]
                 for i in range(3)])


def shift_inertia(io, m, h, p):
    """Io about a point moved by constant-or-symbolic p, with h the first moment about the old
    origin (in the new axes): Io - [p]x[h]x - [h]x[p]x - m [p]x^2
    = Io + 2 (p.h) 1 - h p^T - p h^T + m (|p|^2 1 - p p^T)."""
    ph, pp = dot(p, h), dot(p, p)
    return _sym([[add(io[i][j], add(
        sub(mul(2.0, ph) if i == j else 0.0, add(mul(h[i], p[j]), mul(p[i], h[j]))),
        mul(m, sub(pp if i == j else 0.0, mul(p[i], p[j]))))) if j >= i else 0.0 for j in range(3)] for i in range(3)])


class Symbolic(Arithmetic):
    """The chain in CasADi SX expressions and Python floats, constants folded as they are built
    (model/recursion.py's arithmetic of the generated programs): a vector is 3 entries, a
    rotation its 3x3 entries. Joints in `held` are constants; `velocity`, `acceleration` and
    `gravity` False hold qd, qdd or the base's acceleration at an exact 0. With `payload` the
    load's 10 inputs are its parameters on its body where `as_parameters` (the composite-rigid-
    body algorithm), else its own force (`load`)."""

    def __init__(self, robot, frames: Frames, parameters: np.ndarray, held: dict[int, float] | None = None,
                 velocity: bool = True, acceleration: bool = True, gravity: bool = True, payload=None,
                 as_parameters: bool = False):
        self.links = frames.links
        self.frames, self.parameters, self.payload = frames, parameters, payload
        self.n = robot.dof
        self.x, self.extra = _inputs(robot, frames, payload, as_parameters)
        self.position = _positions(robot, frames, self.x, held or {})
        self.velocity, self.acceleration = velocity, acceleration
        self.gravity = [float(g) for g in snap(robot.gravity)] if gravity else [0.0] * 3
        self.as_parameters = as_parameters
        self.rotations: dict[int, list] = {}

    def zero(self):
        return [0.0] * 3

    def add(self, a, b):
        return vadd(a, b)

    def sub(self, a, b):
        return vsub(a, b)

    def cross(self, a, b):
        return cross(a, b)

    def scale(self, s, x):
        return scale(s, x)

    def turn(self, rotation, x):
        return matvec(rotation, x)

    def turn_back(self, rotation, x):
        return matvec(transpose(rotation), x)

    def placement(self, i: int) -> tuple:
        link = self.links[i]
        return constant_matrix(link.rotation), [float(t) for t in link.translation]

    def axis(self, i: int):
        return [float(a) for a in self.links[i].axis]

    def displacement(self, i: int):
        return self.position(i)[0]

    def joint_rotation(self, i: int):
        """The joint rotation, built once (the forward and backward passes share its entries)."""
        if i not in self.rotations:
            self.rotations[i] = _rotation(self.links[i].axis, *self.position(i))
        return self.rotations[i]

    def rates(self, i: int) -> tuple:
        n = self.n
        return (self.x[2 * n + i] if self.velocity else 0.0), (self.x[3 * n + i] if self.acceleration else 0.0)

    def base_acceleration(self):
        return [-g for g in self.gravity]

    def body(self, i: int) -> tuple:
        m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = (add(float(v), e) for v, e in zip(self.parameters[i],
                                                                                          self.extra[i]))
        return m, [hx, hy, hz], [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]

    def inertia(self, inertia, x):
        return matvec(inertia, x)

    def load(self, i: int) -> Load | None:
        spec = self.payload
        if spec is None or self.as_parameters or i != spec.joint:
            return None
        raw = [self.x[4 * self.n + k] for k in range(10)]
        rotation, translation = link_placement(self.frames, spec)
        inertia = [[raw[4 + INERTIA_MATRIX[r][col]] for col in range(3)] for r in range(3)]
        return Load(raw[0], [raw[1], raw[2], raw[3]], inertia, constant_matrix(rotation),
                    [float(t) for t in translation], not np.array_equal(rotation, np.eye(3)))

    def project(self, i: int, x):
        return dot(self.axis(i), x)

    def turn_inertia(self, rotation, inertia):
        return rotate_inertia(rotation, inertia)

    def shift_inertia(self, inertia, m, h, p):
        return shift_inertia(inertia, m, h, p)

    def add_inertia(self, a: tuple, b: tuple) -> tuple:
        return (add(a[0], b[0]), vadd(a[1], b[1]), [[add(x, y) for x, y in zip(ra, rb)] for ra, rb in zip(a[2], b[2])])


def _column(values):
    """An SX column of expressions and folded constants."""
    import casadi as ca

    return ca.vertcat(*[ca.SX(v) if _is_const(v) else v for v in values])


def crba_expression(robot, frames: Frames, parameters: np.ndarray, held: dict[int, float] | None = None,
                    payload=None):
    """(x, upper): SX input vector (4n, as rnea_expression's) and the mass matrix's upper triangle
    (n(n+1)/2, row by row) by the composite-rigid-body algorithm in `frames` (recursion.crba):
    each body's composite inertia (m, h = m c, Io about its origin) gathered into its parent's
    frame, then M_ii = S_i^T Ic_i S_i and, moving f = Ic_i S_i up the chain, M_ji = S_j^T f."""
    n = robot.dof
    ar = Symbolic(robot, frames, parameters, held, payload=payload, as_parameters=True)
    upper = crba(ar)
    return ar.x, _column([upper.get((i, j), 0.0) for i in range(n) for j in range(i, n)])


def rnea_expression(robot, frames: Frames, parameters: np.ndarray, held: dict[int, float] | None = None,
                    velocity: bool = True, acceleration: bool = True, gravity: bool = True, payload=None,
                    vectors: list | None = None):
    """(x, tau): SX input vector (4n) and output vector (n) of RNEA (recursion.rnea) in `frames`
    with `parameters` (n, 10) written in them. Without `velocity` (or `acceleration`) qd (or qdd)
    is held at an exact 0, and without `gravity` the base does not accelerate: the parts of the
    dynamics, gravity G(q) = rnea(q, 0, 0), M(q) qdd = rnea(q, 0, qdd) - G and
    c = rnea(q, qd, 0) - G, each folded to its own, shorter expression.

    Joints in `held` (index -> value [rad or m]) enter as that constant position: for a joint
    the dynamics cannot depend on (reduce.structural_independence) this is exact, and its
    rotation folds away. With `payload` (a PayloadSpec) the load is 10 more inputs (the module's
    docstring), its force added to its body's (recursion.payload_force).

    With a list `vectors`, each body's 3-vectors are appended to it as (kind, body, components):
    "v", "w", "a", "dw" its motion after its joint, "f", "n" its own force, "F", "N" the
    force its joint transmits (its own and its children's), and "Fp", "Np" that force moved to
    its parent's frame, for pruning/values.py's bounds.
    """
    ar = Symbolic(robot, frames, parameters, held, velocity, acceleration, gravity, payload)
    record = None if vectors is None else (lambda kind, body, vector: vectors.append((kind, body, vector)))
    return ar.x, _column(rnea(ar, record))


def inputs(robot, offsets: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
           load: np.ndarray | None = None, dtype=np.float64, sincos=None) -> np.ndarray:
    """(N, 4n) program inputs at states (N, n): cos/sin of q + offset (or q) pairs, qd, qdd; and
    (N, 4n + 10) with a load's 10 numbers (payload.Payload.vector, (10,) or (N, 10)) after them.
    With `sincos` ((sin, cos) of angles already in `dtype`: sincos.header_sincos), as a header
    of that type computes them: every input cast to it, a periodic joint's q wrapped in it
    (forms/wrap.py), q + offset added in it (q itself where the offset is 0); else in float64
    with numpy's cos and sin (q wrapped in float64)."""
    from ..wrap import wrap

    t = np.dtype(dtype).type
    q = np.atleast_2d(np.asarray(q, dtype=np.float64)).astype(t)
    n = q.shape[1]
    for i, joint in enumerate(robot.joints):  # as the header wraps its periodic joints (forms/wrap.py)
        if joint.periodic and joint.type != "prismatic":
            q[:, i] = wrap(q[:, i], joint.lower, joint.upper, t)
    out = np.zeros((q.shape[0], 4 * n + (0 if load is None else 10)), dtype=t)
    if load is not None:
        out[:, 4 * n :] = np.asarray(load, dtype=np.float64).astype(t)
    turning = [i for i, joint in enumerate(robot.joints) if joint.type != "prismatic"]
    sliding = [i for i, joint in enumerate(robot.joints) if joint.type == "prismatic"]
    out[:, [2 * i for i in sliding]] = q[:, sliding]
    if turning:  # every angle at once: elementwise, so each is what it is alone
        offset = np.array([offsets[i] for i in turning], dtype=t)
        angle = np.where(offset == 0.0, q[:, turning], q[:, turning] + offset)  # q itself where the offset is 0
        s, c = (np.sin(angle), np.cos(angle)) if sincos is None else sincos(angle, t)
        out[:, [2 * i for i in turning]], out[:, [2 * i + 1 for i in turning]] = c, s
    out[:, 2 * n : 3 * n] = np.asarray(qd, dtype=np.float64).astype(t)
    out[:, 3 * n : 4 * n] = np.asarray(qdd, dtype=np.float64).astype(t)
    return out


def input_box(robot, offsets: np.ndarray, payload=None) -> tuple[np.ndarray, np.ndarray]:
    """(bounds, angle) of the program's 4n inputs over the state bounds: |cos|, |sin| <= 1,
    |q| of a prismatic joint within its range, |qd| <= velocity, |qdd| <= acceleration; and
    for cos and sin the largest |q + offset| [rad] in the joint's range (0 elsewhere). With a
    `payload` (PayloadSpec), 10 more: the load's over its box (PayloadSpec.input_bounds)."""
    n = robot.dof
    bounds = np.zeros(4 * n + (0 if payload is None else 10))
    angle = np.zeros(len(bounds))
    if payload is not None:
        bounds[4 * n :] = payload.input_bounds()
    for i, (j, offset) in enumerate(zip(robot.joints, offsets)):
        if j.type == "prismatic":
            bounds[2 * i] = max(abs(j.lower), abs(j.upper))
        else:
            bounds[2 * i : 2 * i + 2] = 1.0
            angle[2 * i : 2 * i + 2] = max(abs(j.lower + offset), abs(j.upper + offset))
        bounds[2 * n + i] = j.velocity
        bounds[3 * n + i] = j.acceleration
    return bounds, angle


def part_rows(part: str, n: int) -> np.ndarray:
    """(outputs,) the row of each output of a part program: for the matrices, the row sums of
    the per-row measures take an upper-triangle entry into row i and row j."""
    from .. import parts as registry

    p = registry.part(part)
    if p.symmetric:
        return np.array([(i, j) for i in range(n) for j in range(i, n)])
    per_row = p.size(n) // p.rows(n)
    return np.array([(o // per_row, o // per_row) for o in range(p.size(n))])


def row_measure(part: str, n: int, per_output: np.ndarray) -> np.ndarray:
    """(rows,) the part's per-row measure from a bound per output (vectors: the output itself;
    matrices: sum_j over the row, an off-diagonal M_ij of a symmetric one counting in rows i and j)."""
    from .. import parts as registry

    p = registry.part(part)
    out = np.zeros(p.rows(n))
    for (i, j), b in zip(part_rows(part, n).tolist(), per_output):
        out[i] += b
        if p.symmetric and i != j:
            out[j] += b
    return out

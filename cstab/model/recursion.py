"""One chain recursion over many arithmetics: RNEA and the composite-rigid-body algorithm, written once.

As Pinocchio writes each algorithm once, templated on its scalar type, the recursions over a
robot's bodies are written here once, against `Arithmetic`, and each user brings its own
numbers:

- `Symbolic` (forms/computed/symbolic.py): CasADi SX expressions, constants folded as they are
  built; a vector is 3 SX or float entries, a rotation its 9 entries. It runs `rnea` (the torque
  and every part's flags, a payload's force) and `crba` (a payload as parameters).
- `Balls` (forms/computed/rounding.py): the vector-norm rounding bound; a vector is a `Ball`
  (norm N, error E), a rotation rho (its computed entries' error), an inertia its norms. It runs
  `rnea`, a payload anywhere in its box.
- `Norms` (forms/computed/pruning/parameters.py): bounds of |x| over the state box; a vector is a
  float, a rotation nothing (lengths are kept). It runs `forward`, `own_forces` and `backward`.

`Norms` serves two users: the parameters' sensitivities (pruning/parameters.py: the motion
from `forward`, then each parameter's force per unit, moved to the joints above along the
lever arms `Norms.offset`) and the value bounds (pruning/values.py: each vector's norm, RNEA in
`Norms` itself). Before this module each of them wrote its own copy of the passes.

Body i's frame sits at placement (R_p, p_p) in its parent's frame, then turns about (revolute:
R_j, the joint rotation) or slides along (prismatic: t = q u) its unit axis u; joint i's motion
subspace is S = (0, u) or (u, 0) (linear part first). Gravity enters as the base's
acceleration (-g), so every term is in RNEA. What the recursions ask of an arithmetic:

- vector algebra: `zero`, `add`, `sub`, `cross`, `scale` (scalar times vector), `turn` and
  `turn_back` (R x and R^T x for a rotation of the arithmetic);
- the robot in its numbers: `placement` (R_p, p_p), `axis` u, `displacement` (q of a prismatic
  joint; `slide` = q u), `joint_rotation` R_j, `rates` (qd, qdd), `base_acceleration`,
  `body` (m, h = m c, I_o about the origin) and `inertia` (I_o times a vector), `load` (a
  payload's mass, com and inertia, or None), `project` (the torque u . x of a force part);
- for the composite-rigid-body algorithm only: `turn_inertia` (R I_o R^T), `shift_inertia`
  (I_o about a point moved by p) and `add_inertia`.

The shared algebra (a body's force from its inertia, a payload's Newton-Euler force, a force
moved to the parent's frame, a composite inertia moved through a joint) is written once below
in those operations, in the order symbolic.py's programs have always performed them: the
rounding bound follows the program step by step, and the expressions are the same ones.

Frame kinematics reuse `forward`: it yields each body's `Body`, its placement (R_p, p_p), its
joint (R_j, or the slide t) and its motion after the joint (v, w, a, dw: linear and angular
velocity and acceleration in its own frame, gravity in a). A frame's pose composes them from the
base, oR_i = oR_p R_p R_j and op_i = op_p + oR_p (p_p + R_p t); its velocity is its body's moved
to the frame's point (v + w x r); J̇ q̇ is its acceleration from `forward` with qdd = 0 and the
base at rest (`rates`, `base_acceleration`; spatial, the classical one adds w x v), and column j
of the Jacobian its velocity at qd = e_j. Composing rotations is one more operation an arithmetic
would add (a rotation times a rotation).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Body:
    """One body after `forward`, in its arithmetic's numbers: its placement (rotation R_p,
    translation p_p [m]) in its parent's frame, its joint (the rotation R_j of a revolute joint,
    the slide t = q u [m] of a prismatic one), and its motion after the joint in its own frame:
    linear and angular velocity v [m/s], w [rad/s], accelerations a [m/s², gravity included]
    and dw [rad/s²]."""

    index: int
    rotation: Any
    translation: Any
    joint: Any
    v: Any
    w: Any
    a: Any
    dw: Any


@dataclass(frozen=True)
class Load:
    """A payload on a body, in its arithmetic's numbers: mass [kg], com [m] and inertia about
    the com [kg·m²] in LINK's axes, LINK's rotation and translation [m] in the body's frame, and
    whether that rotation turns at all (an unturned LINK skips the rotations)."""

    mass: Any
    com: Any
    inertia: Any
    rotation: Any
    translation: Any
    turned: bool


class Arithmetic(ABC):
    """A robot's chain written in one kind of number. `links` are the bodies as the recursion
    sees them (forms/computed/frames.Link: parent, prismatic, axis, rotation, translation)."""

    links: tuple

    # --- vectors ----------------------------------------------------------------------------
    @abstractmethod
    def zero(self): ...

    @abstractmethod
    def add(self, a, b): ...

    @abstractmethod
    def sub(self, a, b): ...

    @abstractmethod
    def cross(self, a, b): ...

    @abstractmethod
    def scale(self, s, x):
        """Scalar s times vector x."""

    @abstractmethod
    def turn(self, rotation, x):
        """R x."""

    @abstractmethod
    def turn_back(self, rotation, x):
        """R^T x."""

    # --- the robot in this arithmetic -------------------------------------------------------
    @abstractmethod
    def placement(self, i: int) -> tuple:
        """(R_p, p_p [m]): body i's frame in its parent's."""

    def inner_translation(self, i: int):
        """p_p in body i's placement axes, R_p^T p_p [m], where the arithmetic has it and it is
        shorter (the frames' kinematics: a Denavit-Hartenberg link's (a, 0, d)); None: use p_p."""

    @abstractmethod
    def axis(self, i: int): ...

    @abstractmethod
    def displacement(self, i: int):
        """q_i [m] of a prismatic joint."""

    def slide(self, i: int):
        """t = q_i u [m], a prismatic joint's slide."""
        return self.scale(self.displacement(i), self.axis(i))

    @abstractmethod
    def joint_rotation(self, i: int):
        """R_j of a revolute joint."""

    @abstractmethod
    def rates(self, i: int) -> tuple:
        """(qd_i, qdd_i) [rad/s, rad/s² or m/s, m/s²]."""

    @abstractmethod
    def base_acceleration(self):
        """The base's linear acceleration: -g, or nothing without gravity [m/s²]."""

    @abstractmethod
    def body(self, i: int) -> tuple:
        """(m [kg], h = m c [kg·m], I_o [kg·m²] about the frame's origin) of body i."""

    @abstractmethod
    def inertia(self, inertia, x):
        """An inertia (a body's I_o, a load's I_c) times vector x."""

    def load(self, i: int) -> Load | None:
        """The payload body i carries, or None."""
        return None

    @abstractmethod
    def project(self, i: int, x):
        """Joint i's torque [N·m] or force [N] from the force part x along its axis: u . x."""

    # --- the composite-rigid-body algorithm only ----------------------------------------------
    def turn_inertia(self, rotation, inertia):
        """R I_o R^T."""
        raise NotImplementedError(f"{type(self).__name__} runs no composite-rigid-body algorithm")

    def shift_inertia(self, inertia, m, h, p):
        """I_o about a point moved by p, h the first moment about the old origin."""
        raise NotImplementedError(f"{type(self).__name__} runs no composite-rigid-body algorithm")

    def add_inertia(self, a: tuple, b: tuple) -> tuple:
        """(m, h, I_o) of two bodies in one frame, together."""
        raise NotImplementedError(f"{type(self).__name__} runs no composite-rigid-body algorithm")


Record = Callable[[str, int, Any], None]  # (kind, body, vector): what a pass shows its caller


def _ignore(kind: str, body: int, vector) -> None:
    return None


def placed(ar: Arithmetic, i: int, parent: Body | None) -> tuple:
    """(R_p, p_p, v, w, a, dw): body i's placement and its parent's motion (None: the base, at rest
    but for the base acceleration) moved into the placement frame, before body i's joint."""
    if parent is None:
        pv, pw, pa, pdw = ar.zero(), ar.zero(), ar.base_acceleration(), ar.zero()
    else:
        pv, pw, pa, pdw = parent.v, parent.w, parent.a, parent.dw
    rp, pp = ar.placement(i)
    inner = ar.inner_translation(i)
    if inner is not None:  # R_p^T (x - p_p x y) = R_p^T x - (R_p^T p_p) x (R_p^T y)
        w, dw = ar.turn_back(rp, pw), ar.turn_back(rp, pdw)
        v, a = ar.sub(ar.turn_back(rp, pv), ar.cross(inner, w)), ar.sub(ar.turn_back(rp, pa), ar.cross(inner, dw))
        return rp, pp, v, w, a, dw
    v, w = ar.turn_back(rp, ar.sub(pv, ar.cross(pp, pw))), ar.turn_back(rp, pw)
    a, dw = ar.turn_back(rp, ar.sub(pa, ar.cross(pp, pdw))), ar.turn_back(rp, pdw)
    return rp, pp, v, w, a, dw


def revolute(ar: Arithmetic, i: int, v, w, a, dw) -> tuple:
    """Body i's revolute joint's own motion added to (v, w, a, dw) given in axes its axis u is
    constant in (the body's, or its placement frame's: R_j u = u): v x (S qd) with S = (0, u) is
    (v x u qd, w x u qd) (v's own S qd part drops out, u x u = 0), then S qdd and S qd."""
    u = ar.axis(i)
    qd, qdd = ar.rates(i)
    a = ar.add(a, ar.scale(qd, ar.cross(v, u)))
    dw = ar.add(ar.add(dw, ar.scale(qdd, u)), ar.scale(qd, ar.cross(w, u)))
    return v, ar.add(w, ar.scale(qd, u)), a, dw


def forward(ar: Arithmetic) -> Iterator[Body]:
    """Each body's placement, joint and motion (`Body`), base first, yielded as soon as it is
    known (RNEA computes a body's force before the next body's motion): the parent's motion moved
    into the placement frame, R_p^T (lin - p_p x ang) and R_p^T ang, then through the joint, with
    v x (S qd) added to the acceleration and S qd to the velocity."""
    bodies: list[Body] = []
    for i, link in enumerate(ar.links):
        rp, pp, v, w, a, dw = placed(ar, i, bodies[link.parent] if link.parent >= 0 else None)
        if link.prismatic:
            u = ar.axis(i)
            qd, qdd = ar.rates(i)
            joint = t = ar.slide(i)  # in the placement frame
            v, a = ar.sub(v, ar.cross(t, w)), ar.sub(a, ar.cross(t, dw))
            # v x (S qd) with S = (u, 0): (w x u qd, 0)
            a = ar.add(ar.add(a, ar.scale(qdd, u)), ar.scale(qd, ar.cross(w, u)))
            v = ar.add(v, ar.scale(qd, u))
        else:
            joint = r = ar.joint_rotation(i)
            v, w, a, dw = ar.turn_back(r, v), ar.turn_back(r, w), ar.turn_back(r, a), ar.turn_back(r, dw)
            v, w, a, dw = revolute(ar, i, v, w, a, dw)
        body = Body(i, rp, pp, joint, v, w, a, dw)
        bodies.append(body)
        yield body


def body_force(ar: Arithmetic, body: Body) -> tuple:
    """(f_lin, f_ang) = I a + v x* (I v) of one body, with the products that cancel left out.

    With I v = (m v - h x w, I_o w + h x v) and v x* F = (w x F_lin, w x F_ang + v x F_lin):
    f_lin = m a - h x dw + w x (m v - h x w) and
    f_ang = I_o dw + h x a + w x (I_o w + h x v) - v x (h x w), since v x (m v) = 0.
    """
    m, h, io = ar.body(body.index)
    v, w, a, dw = body.v, body.w, body.a, body.dw
    h_w = ar.cross(h, w)
    f_lin = ar.add(ar.sub(ar.scale(m, a), ar.cross(h, dw)), ar.cross(w, ar.sub(ar.scale(m, v), h_w)))
    spin = ar.add(ar.inertia(io, w), ar.cross(h, v))
    f_ang = ar.sub(ar.add(ar.add(ar.inertia(io, dw), ar.cross(h, a)), ar.cross(w, spin)), ar.cross(v, h_w))
    return f_lin, f_ang


def payload_force(ar: Arithmetic, load: Load, body: Body) -> tuple:
    """The spatial force (f_lin, f_ang) about the body's origin that `load` needs for the body's
    motion: Newton-Euler at the com c (in the body's frame), cheaper than the load's parameters in
    body_force, F = m (a + w x v + dw x c + w x (w x c)) and n = R (I_c dw' + w' x (I_c w')) + c x F,
    with w' = R^T w, dw' = R^T dw in LINK's axes."""
    v, w, a, dw = body.v, body.w, body.a, body.dw
    c = ar.add(ar.turn(load.rotation, load.com) if load.turned else load.com, load.translation)
    acc = ar.add(ar.add(ar.add(a, ar.cross(w, v)), ar.cross(dw, c)), ar.cross(w, ar.cross(w, c)))
    force = ar.scale(load.mass, acc)
    if load.turned:
        w, dw = ar.turn_back(load.rotation, w), ar.turn_back(load.rotation, dw)
    moment = ar.add(ar.inertia(load.inertia, dw), ar.cross(w, ar.inertia(load.inertia, w)))
    if load.turned:
        moment = ar.turn(load.rotation, moment)
    return force, ar.add(moment, ar.cross(c, force))


def to_parent(ar: Arithmetic, i: int, fl, fa) -> tuple:
    """A spatial force (fl, fa) in body i's frame, moved to its parent's frame: through the joint
    (the slide, or the joint rotation) and then the placement (R_p f, R_p n + p_p x R_p f)."""
    if ar.links[i].prismatic:
        fa = ar.add(fa, ar.cross(ar.slide(i), fl))
    else:
        r = ar.joint_rotation(i)
        fl, fa = ar.turn(r, fl), ar.turn(r, fa)
    rp, pp = ar.placement(i)
    pl = ar.turn(rp, fl)
    return pl, ar.add(ar.turn(rp, fa), ar.cross(pp, pl))


def own_forces(ar: Arithmetic, record: Record | None = None) -> tuple[list[Body], list[list]]:
    """(bodies, each body's own force [f_lin, f_ang]): `forward`, and at each body its force
    (body_force, plus its load's: payload_force). `record` sees each body's "v", "w", "a", "dw"
    and its own force "f", "n" as (kind, body, vector)."""
    record = record or _ignore
    bodies, forces = [], []
    for body in forward(ar):
        fl, fa = body_force(ar, body)
        load = ar.load(body.index)
        if load is not None:
            pl, pa = payload_force(ar, load, body)
            fl, fa = ar.add(fl, pl), ar.add(fa, pa)
        for kind, vector in zip(("v", "w", "a", "dw", "f", "n"), (body.v, body.w, body.a, body.dw, fl, fa)):
            record(kind, body.index, vector)
        bodies.append(body)
        forces.append([fl, fa])
    return bodies, forces


def backward(ar: Arithmetic, forces: list[list], record: Record | None = None) -> list:
    """Each joint's torque (`project`) from the bodies' own forces, last body first: the force a
    joint transmits is its body's and its children's, moved to its frame (to_parent). `forces` is
    updated in place to the transmitted ones; `record` sees "F", "N" (transmitted) and "Fp", "Np"
    (moved to the parent's frame) as (kind, body, vector)."""
    record = record or _ignore
    tau: list = [None] * len(ar.links)
    for i in reversed(range(len(ar.links))):
        link = ar.links[i]
        fl, fa = forces[i]
        record("F", i, fl), record("N", i, fa)
        tau[i] = ar.project(i, fl if link.prismatic else fa)
        if link.parent < 0:
            continue
        pl, pa = to_parent(ar, i, fl, fa)
        record("Fp", i, pl), record("Np", i, pa)
        p = link.parent
        forces[p] = [ar.add(forces[p][0], pl), ar.add(forces[p][1], pa)]
    return tau


def rnea(ar: Arithmetic, record: Record | None = None) -> list:
    """The joint torques [N·m or N] of recursive Newton-Euler in `ar`: own_forces, then backward."""
    _, forces = own_forces(ar, record)
    return backward(ar, forces, record)


def move_inertia(ar: Arithmetic, i: int, composite: tuple) -> tuple:
    """(m, h, I_o) of body i's composite inertia written in its parent's frame: through the joint
    (shifted by the slide, or turned by R_j) and then the placement (turned by R_p, shifted by p_p)."""
    m, h, io = composite
    if ar.links[i].prismatic:
        t = ar.slide(i)
        io, h = ar.shift_inertia(io, m, h, t), ar.add(h, ar.scale(m, t))
    else:
        r = ar.joint_rotation(i)
        io, h = ar.turn_inertia(r, io), ar.turn(r, h)
    rp, pp = ar.placement(i)
    io, h = ar.turn_inertia(rp, io), ar.turn(rp, h)
    io, h = ar.shift_inertia(io, m, h, pp), ar.add(h, ar.scale(m, pp))
    return m, h, io


def subspace_force(ar: Arithmetic, i: int, composite: tuple) -> tuple:
    """f = Ic_i S_i of body i's composite inertia (m, h, I_o): S = (u, 0) gives (m u, h x u);
    S = (0, u) gives (-h x u, I_o u)."""
    m, h, io = composite
    u = ar.axis(i)
    if ar.links[i].prismatic:
        return ar.scale(m, u), ar.cross(h, u)
    return ar.cross(u, h), ar.inertia(io, u)


def crba(ar: Arithmetic) -> dict:
    """(i, j) -> M_ij for i <= j where the mass matrix can be nonzero, by the composite-rigid-body
    algorithm: each body's composite inertia (`body`) gathered into its parent's frame
    (move_inertia), then M_ii = S_i^T Ic_i S_i and, moving f = Ic_i S_i up the chain (to_parent),
    M_ji = S_j^T f."""
    chain = ar.links
    n = len(chain)
    composite = [ar.body(i) for i in range(n)]
    for i in range(n):  # each joint rotation first, as the expressions have always been built
        if not chain[i].prismatic:
            ar.joint_rotation(i)
    for i in reversed(range(n)):
        if chain[i].parent < 0:
            continue
        p = chain[i].parent
        composite[p] = ar.add_inertia(composite[p], move_inertia(ar, i, composite[i]))
    upper = {}
    for i, link in enumerate(chain):
        fl, fa = subspace_force(ar, i, composite[i])
        upper[i, i] = ar.project(i, fl if link.prismatic else fa)
        j = i
        while chain[j].parent >= 0:
            fl, fa = to_parent(ar, j, fl, fa)
            j = chain[j].parent
            upper[min(i, j), max(i, j)] = ar.project(j, fl if chain[j].prismatic else fa)
    return upper

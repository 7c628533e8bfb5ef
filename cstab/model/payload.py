"""A payload known only at run time: the link it rides on, the box it is certified over, and a load.

The dynamics are linear in the payload's inertial parameters, tau = tau_0(q, qd, qdd) +
Y_p(q, qd, qdd) pi_p, so a form can take the load as an input (libfranka's `Model` does).
A load is given as a rigid body rigidly attached to LINK, a link or frame on the chain's last
moving body (tool0, a flange):

    mass [kg]; com (3,) [m] in LINK's frame; inertia (6,) [kg·m²] about the com, in LINK's
    axes, in the order xx, xy, yy, xz, yz, zz

LINK's axes within 1e-9 of a signed permutation of its body's are taken as exactly that (a URDF's
rpy="1.5707963 0 0" means a quarter turn): a load's com and inertia are given in those axes.
`PayloadSpec` is LINK and the box a form certifies its error over: every load of mass <= MAX
whose com lies within R of LINK's origin and whose inertia about its com is positive
semi-definite with trace <= 2 mass R² (that of a body within radius R of its com).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError, quantity_of

DEFAULT_MAX_MASS = 1.0  # [kg] of --payload-mass
DEFAULT_RADIUS = 0.1  # [m] of --payload-offset
INERTIA_ORDER = ("xx", "xy", "yy", "xz", "yz", "zz")
INERTIA_MATRIX = ((0, 1, 3), (1, 2, 4), (3, 4, 5))  # inertia[INERTIA_MATRIX[r][c]] is entry (r, c)
RAW = 10  # the load's numbers as given: mass, com (3), inertia about the com (6)
EDGE = 1e-9  # relative: the box every bound covers is the stated one grown by this (PayloadSpec.box)
# The one in-box check, as expressions that read the same in Python and in C (evaluated in IEEE
# double, left to right, in both): PayloadSpec.contains evaluates them, the header's
# payload_in_range() is printed from them (cgen/header.py), so the two agree on every load, its
# box's exact edge included. Names: m, c0..c2 (com), i0..i5 (inertia: xx, xy, yy, xz, yz, zz);
# max_mass and radius2 are the grown box's mass and squared radius, printed as exact double literals; the
# principal minors, off by a few roundings at a rank-deficient inertia, are allowed EDGE trace².
BOX_TERMS = (("trace", "i0 + i2 + i5"), ("tol", "edge * trace * trace"))
BOX_CONDITIONS = (
    "m >= 0.0", "m <= max_mass", "c0 * c0 + c1 * c1 + c2 * c2 <= radius2", "trace <= 2.0 * m * radius2",
    "i0 >= 0.0", "i2 >= 0.0", "i5 >= 0.0",
    "i0 * i2 - i1 * i1 >= -tol", "i0 * i5 - i3 * i3 >= -tol", "i2 * i5 - i4 * i4 >= -tol",
    "i0 * (i2 * i5 - i4 * i4) - i1 * (i1 * i5 - i4 * i3) + i3 * (i1 * i4 - i2 * i3) >= -tol * trace",
)
SQUARE = 1e-9  # LINK's axes within this of the body's (permuted, signed) are taken as exactly those


@dataclass(frozen=True)
class Payload:
    """One load: mass [kg], com (3,) [m] in LINK's frame, inertia (6,) [kg·m²] about the com in
    LINK's axes (xx, xy, yy, xz, yz, zz); the inertia defaults to a point mass's (zeros)."""

    mass: float
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[float, ...] = (0.0,) * 6

    def __post_init__(self):
        com = tuple(float(c) for c in np.ravel(self.com))
        inertia = tuple(float(c) for c in np.ravel(self.inertia))
        if len(com) != 3 or len(inertia) != 6:
            raise InputError(f"a payload has a com of 3 numbers and an inertia of 6 ({', '.join(INERTIA_ORDER)}), "
                             f"not {len(com)} and {len(inertia)}")
        values = (float(self.mass),) + com + inertia
        if not all(np.isfinite(values)):
            raise InputError("a payload's mass, com and inertia must be finite numbers")
        if float(self.mass) < 0:
            raise InputError(f"a payload's mass must be zero or positive, not {float(self.mass):g} kg")
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "com", com)
        object.__setattr__(self, "inertia", inertia)

    @classmethod
    def parse(cls, text: str, option: str = "--load") -> "Payload":
        """'MASS,CX,CY,CZ[,IXX,IXY,IYY,IXZ,IYZ,IZZ]' -> a Payload, or a one-line InputError."""
        try:
            values = [float(v) for v in str(text).replace(" ", "").split(",")]
        except ValueError:
            values = []
        if len(values) not in (4, 10):
            raise InputError(f" {text!r}: give MASS,CX,CY,CZ [kg, m] and optionally the six inertia entries "
                             "IXX,IXY,IYY,IXZ,IYZ,IZZ [kg·m²] about the com", quantity_of(option))
        return cls(values[0], tuple(values[1:4]), tuple(values[4:]) if len(values) == 10 else (0.0,) * 6)

    @property
    def vector(self) -> np.ndarray:
        """(10,) the load's numbers as a form takes them: mass, com, inertia about the com."""
        return np.array((self.mass,) + self.com + self.inertia)

    @property
    def inertia_matrix(self) -> np.ndarray:
        """(3, 3) the inertia about the com [kg·m²], LINK's axes."""
        return np.array([[self.inertia[INERTIA_MATRIX[r][c]] for c in range(3)] for r in range(3)])


def as_payload(value) -> Payload:
    """A Payload from a Payload or 10 numbers (mass, com, inertia about the com)."""
    if isinstance(value, Payload):
        return value
    values = np.ravel(np.asarray(value, dtype=float))
    if len(values) != RAW:
        raise InputError(f"a payload is a cstab.Payload or its {RAW} numbers (mass, com, inertia), not {len(values)}")
    return Payload(values[0], tuple(values[1:4]), tuple(values[4:]))


@dataclass(frozen=True)
class PayloadSpec:
    """LINK, where it sits on the last moving body, and the box a form is certified over."""

    frame: str  # LINK: a link or frame of the model
    joint: int  # index of the joint whose body carries it (the chain's last moving joint)
    rotation: np.ndarray  # (3, 3) LINK's axes in that joint's Pinocchio frame
    translation: np.ndarray  # (3,) [m] LINK's origin in that frame
    max_mass: float = DEFAULT_MAX_MASS  # [kg]
    radius: float = DEFAULT_RADIUS  # [m] com within this of LINK's origin; body within it of its com

    @property
    def box(self) -> tuple[float, float]:
        """(mass [kg], radius [m]) of the box every bound is derived over: the stated one grown by
        EDGE, so that each load contains() accepts is covered."""
        return self.max_mass * (1 + EDGE), self.radius * (1 + EDGE)

    def box_constants(self) -> dict[str, float]:
        """The constants BOX_CONDITIONS read: max_mass, radius2 (the grown box) and edge."""
        mass, radius = self.box
        return {"max_mass": mass, "radius2": radius * radius, "edge": EDGE}

    def contains(self, load: Payload) -> bool:
        """Is `load` inside the certified box (mass <= MAX, |com| <= R, inertia positive
        semi-definite with trace <= 2 mass R², grown by EDGE)? BOX_CONDITIONS in double, as the
        header's payload_in_range() evaluates them."""
        names = dict(self.box_constants(), m=float(load.mass))
        names.update({f"c{k}": float(v) for k, v in enumerate(load.com)})
        names.update({f"i{k}": float(v) for k, v in enumerate(load.inertia)})
        for name, expression in BOX_TERMS:
            names[name] = eval(expression, {"__builtins__": {}}, names)  # noqa: S307 (our own constant text)
        return all(eval(condition, {"__builtins__": {}}, names) for condition in BOX_CONDITIONS)  # noqa: S307

    def describe(self, load: Payload) -> str:
        """Why `load` is outside the box (or '' where it is inside)."""
        if self.contains(load):
            return ""
        return (f"payload {load.mass:g} kg at com ({', '.join(f'{c:g}' for c in load.com)}) m is outside the certified "
                f"box (mass <= {self.max_mass:g} kg, com within {self.radius:g} m of {self.frame}, inertia of a body "
                f"within {self.radius:g} m of its com): the error bound does not cover it")

    def input_bounds(self) -> np.ndarray:
        """(10,) bounds of |mass|, |com_i|, |inertia entry| over the box: an inertia with trace
        <= 2 m R² that is positive semi-definite has diagonal entries <= 2 m R² and off-diagonal
        ones |I_ij| <= sqrt(I_ii I_jj) <= trace / 2 <= m R²."""
        m, r = self.box
        diagonal, off = 2 * m * r * r, m * r * r
        return np.array([m, r, r, r, diagonal, off, diagonal, off, off, diagonal])

    def to_dict(self) -> dict:
        return {"frame": self.frame, "max_mass": self.max_mass, "radius": self.radius,
                "rotation": np.asarray(self.rotation).tolist(), "translation": np.asarray(self.translation).tolist()}


def payload_spec(robot, link: str, max_mass: float = DEFAULT_MAX_MASS, radius: float = DEFAULT_RADIUS) -> PayloadSpec:
    """LINK of `robot` as a payload's frame, checked: it exists (else did-you-mean), it rides on the
    chain's last moving body, MAX > 0 and R > 0; one-line InputErrors."""
    from .per_joint import suggest

    if not max_mass > 0 or not np.isfinite(max_mass):
        raise InputError(f" {max_mass:g}: must be positive [kg]", "payload_mass")
    if not radius > 0 or not np.isfinite(radius):
        raise InputError(f" {radius:g}: must be positive [m]", "payload_offset")
    model = robot.model
    import pinocchio as pin

    frames = [f for f in model.frames if f.name != "universe"]
    last = [j for j in range(1, model.njoints) if j not in set(model.parents[1:])]
    if len(last) != 1:
        raise InputError(f" {link}: {robot.name} is a tree with {len(last)} last moving bodies "
                          f"({', '.join(model.names[j] for j in last[:4])}{' ...' if len(last) > 4 else ''}); "
                         "a payload rides on the last moving body of a serial chain", "payload")
    # what is accepted: the links (then the other frames) on the chain's last moving body
    on = [f for f in frames if f.parentJoint == last[0]]
    accepted = ([f.name for f in on if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)]
                + [f.name for f in on if f.type not in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)])
    if link not in {f.name for f in frames}:
        raise InputError(f" {link!r}: {robot.name} has no link or frame of that name; "
                         f"{suggest(link, accepted, 'links (on the last moving body)')}", "payload")
    frame = model.frames[model.getFrameId(link)]
    jid = int(frame.parentJoint)
    if jid != last[0]:
        where = "the fixed base" if jid == 0 else f"the body of joint {model.names[jid]}"
        raise InputError(f" {link}: it rides on {where}, not on the chain's last moving body; "
                         f"give one of {', '.join(accepted[:6])}" + (" ..." if len(accepted) > 6 else ""), "payload")
    placement = frame.placement
    return PayloadSpec(link, jid - 1, square(np.array(placement.rotation)), np.array(placement.translation),
                       float(max_mass), float(radius))


def square(rotation: np.ndarray) -> np.ndarray:
    """A rotation within SQUARE of a signed permutation (URDF's rpy="1.5707963 0 0" for a quarter
    turn) made that permutation exactly, so a load's com and inertia turn into the body's axes
    without arithmetic; any other rotation as it is."""
    snapped = np.round(rotation)
    exact = np.abs(snapped).sum(axis=0)
    if np.all(np.abs(rotation - snapped) <= SQUARE) and np.all(exact == 1) and np.all(np.abs(snapped).sum(axis=1) == 1):
        return snapped + 0.0
    return rotation


def dynamic_parameters(raw: np.ndarray, rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """(10,) Pinocchio's dynamic parameters (m, m c, I about the origin: xx, xy, yy, xz, yz, zz) of
    a load given as `raw` (mass, com, inertia about the com in LINK's frame), written in a frame in
    which LINK sits at (rotation, translation)."""
    raw = np.asarray(raw, dtype=float)
    m, com = raw[0], raw[1:4]
    inertia = np.array([[raw[4 + INERTIA_MATRIX[r][c]] for c in range(3)] for r in range(3)])
    c = rotation @ com + translation
    i_c = rotation @ inertia @ rotation.T
    i_o = i_c + m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
    return np.array([m, *(m * c), i_o[0, 0], i_o[0, 1], i_o[1, 1], i_o[0, 2], i_o[1, 2], i_o[2, 2]])


def model_rotation(robot, spec: PayloadSpec) -> np.ndarray:
    """(3, 3) LINK's axes in its joint's frame as the model has them (before square())."""
    model = robot.model
    if not model.existFrame(spec.frame):
        return np.asarray(spec.rotation)
    return np.array(model.frames[model.getFrameId(spec.frame)].placement.rotation)


def squaring_bounds(robot, spec: PayloadSpec) -> np.ndarray:
    """(10,) bounds over the box of how far a load's dynamic parameters in its joint's frame move
    when LINK's axes are the squared ones (spec.rotation) instead of the model's: with
    e = |R_model - R_squared| (Frobenius), m c moves by <= M e R; R I_c R^T by <= (2e + e²) 2 M R²;
    m (|c|² - c c^T), c = R com + t with |c| <= R + |t|, by <= 2 M (2 |c| e R + e² R²) an entry."""
    e = float(np.linalg.norm(model_rotation(robot, spec) - np.asarray(spec.rotation)))
    m, r = spec.box
    c = r + float(np.linalg.norm(spec.translation))
    moment = m * e * r
    inertia = (2 * e + e * e) * 2 * m * r * r + 2 * m * (2 * c * e * r + e * e * r * r)
    return np.array([0.0, moment, moment, moment] + [inertia] * 6)


def attached(robot, spec: PayloadSpec, load: Payload):
    """A copy of `robot`'s Pinocchio model with `load` added to the body LINK rides on, at LINK as
    the model places it (its axes as they are, not squared): the truth every loaded form is
    checked against. The forms compute in the squared axes; squaring_bounds is in their bounds."""
    return with_parameters_added(robot, spec, dynamic_parameters(load.vector, model_rotation(robot, spec),
                                                                 spec.translation))


def with_parameters_added(robot, spec: PayloadSpec, parameters: np.ndarray):
    """A copy of `robot`'s Pinocchio model with dynamic `parameters` (10, in the carrying joint's
    frame) added to the body LINK rides on."""
    import pinocchio as pin

    model = robot.model.copy()
    jid = spec.joint + 1
    model.inertias[jid] = pin.Inertia.FromDynamicParameters(
        np.asarray(model.inertias[jid].toDynamicParameters()) + np.asarray(parameters, dtype=float))
    return model


def sample_payloads(spec: PayloadSpec, count: int, seed: int) -> list[Payload]:
    """`count` loads in the box, seeded: first its corners (the largest mass, the com at R along an
    axis, the inertia at the trace's limit along one axis), then random ones (mass uniform, com
    uniform in the ball, a random positive semi-definite inertia with trace up to 2 m R²)."""
    rng = np.random.default_rng(seed)
    m, r = spec.max_mass, spec.radius
    out = []
    for k in range(min(count, 6)):
        com = np.zeros(3)
        com[k % 3] = r if k < 3 else -r
        inertia = np.zeros((3, 3))
        inertia[(k + 1) % 3, (k + 1) % 3] = 2 * m * r * r
        out.append(Payload(m, tuple(com), inertia_entries(inertia)))
    while len(out) < count:
        mass = float(rng.uniform(0.0, m))
        direction = rng.normal(size=3)
        com = direction / np.linalg.norm(direction) * r * float(rng.uniform()) ** (1 / 3)
        a = rng.normal(size=(3, 3))
        inertia = a @ a.T
        inertia *= float(rng.uniform()) * 2 * mass * r * r / max(float(np.trace(inertia)), 1e-300)
        out.append(Payload(mass, tuple(com), inertia_entries(inertia)))
    return out[:count]


def inertia_entries(inertia: np.ndarray) -> tuple[float, ...]:
    """A symmetric (3, 3) inertia's six numbers in INERTIA_ORDER: xx, xy, yy, xz, yz, zz."""
    return tuple(float(inertia[r, c]) for r, c in ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)))

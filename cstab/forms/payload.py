"""A payload for the forms that store coefficients (grids, plans): the load as 10 point masses.

A computed form takes the load's 10 numbers as inputs of its programs. A grid or a plan stores
the payload's coefficients instead. A load's dynamic parameters about LINK's origin, in LINK's
axes, pi = (m, m c, I_c + m (|c|² 1 - c c^T)), are a linear combination of those of ten 1 kg
point masses at fixed points p_j around LINK's origin (the origin, ±2R along each axis and √2 R
on three diagonals, points on which quadratics are unisolvent; at 2R rather than R the weights
are about a quarter as large): pi = Phi w, w = Phi^-1 pi.
The torques are linear in pi, so

    tau_loaded = tau + sum_j w_j tau_j,

tau_j the torque of the arm with every body massless but a 1 kg point mass at p_j, compiled as a
form of the same family (its own certified error e_j; its mass matrix is only semi-definite).
Over the payload box |w_j| <= W_j (Phi^-1 against the box's parameter bounds), so the loaded
part's error is at most the plain part's plus sum_j W_j e_j, derived, not sampled.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..model.payload import Payload, PayloadSpec, as_payload, dynamic_parameters
from ..model.robots import Robot
from . import parts as registry
from .reals import REALS

BASIS = 10  # point masses: the load's 10 dynamic parameters
POINT_MASS = 1.0  # [kg] of each basis point
SPREAD = 2.0  # the points lie up to SPREAD R from LINK's origin


def points(radius: float) -> np.ndarray:
    """(10, 3) [m] the basis points in LINK's frame, with r = SPREAD R: the origin, ±r e_x, ±r e_y,
    ±r e_z, and r/√2 (e_x + e_y), (e_x + e_z), (e_y + e_z)."""
    radius = SPREAD * radius
    a = radius / math.sqrt(2.0)
    out = [np.zeros(3)]
    for axis in np.eye(3):
        out += [radius * axis, -radius * axis]
    out += [np.array([a, a, 0.0]), np.array([a, 0.0, a]), np.array([0.0, a, a])]
    return np.array(out)


def point_parameters(p: np.ndarray) -> np.ndarray:
    """(10,) dynamic parameters about LINK's origin of a 1 kg point mass at p: m, m p, m (|p|² 1 - p p^T)."""
    return dynamic_parameters(point_load(p), np.eye(3), np.zeros(3))


def link_parameters(load: Payload) -> np.ndarray:
    """(10,) the load's dynamic parameters about LINK's origin, in LINK's axes."""
    return dynamic_parameters(load.vector, np.eye(3), np.zeros(3))


def parameter_bounds(spec: PayloadSpec) -> np.ndarray:
    """(10,) bounds of |pi_k| over the box: m <= M, |m c_i| <= M R, and I about LINK's origin:
    a diagonal entry <= 2 M R² (I_c, PSD with trace <= 2 M R²) + 2 M R² (m (|c|² - c_i²)),
    an off-diagonal one <= M R² + M R² / 2 (m |c_i c_j| <= m |c|² / 2)."""
    m, r = spec.box  # the stated box grown by model.payload.EDGE, as contains() accepts
    diagonal, off = 4 * m * r * r, 1.5 * m * r * r
    return np.array([m, m * r, m * r, m * r, diagonal, off, diagonal, off, off, diagonal])


def inverse(radius: float) -> np.ndarray:
    """(10, 10) Phi^-1 of the points for a box of `radius` [m]."""
    return np.linalg.inv(np.column_stack([point_parameters(p) for p in points(radius)]))


def weight_bounds(spec: PayloadSpec) -> np.ndarray:
    """(10,) W_j >= |w_j| for every load in spec's box: |Phi^-1| times the parameters' bounds."""
    return np.abs(inverse(spec.radius)) @ parameter_bounds(spec)


@dataclass
class PayloadBasis:
    """The payload of a grid or plan: LINK and its box, the basis points, and a form per point."""

    spec: PayloadSpec
    forms: tuple  # BASIS forms of the form's own family, one per point, of the arm massless but the point
    magnitude: dict = dataclasses.field(default_factory=dict)  # part -> (n,) bound of the arm's exact part
    point_magnitude: dict = dataclasses.field(default_factory=dict)  # part -> (10, n): each point's

    @property
    def points(self) -> np.ndarray:
        return points(self.spec.radius)

    @property
    def inverse(self) -> np.ndarray:
        """(10, 10) Phi^-1: the weights of the points from a load's parameters."""
        return inverse(self.spec.radius)

    def weights(self, load) -> np.ndarray:
        """(10,) w with sum_j w_j (point j's parameters) = the load's."""
        return self.inverse @ link_parameters(as_payload(load))

    @property
    def weight_bounds(self) -> np.ndarray:
        """(10,) W_j >= |w_j| for every load in the box."""
        return weight_bounds(self.spec)

    @property
    def stored_numbers(self) -> int:
        return sum(f.stored_numbers for f in self.forms)

    @property
    def bytes(self) -> int:
        return sum(f.bytes for f in self.forms)


def point_robot(robot: Robot, spec: PayloadSpec, p: np.ndarray, index: int) -> Robot:
    """`robot` with every body massless but a 1 kg point mass at p (LINK's frame) on LINK's body,
    without friction: the torque of that point alone."""
    import pinocchio as pin

    model = robot.model.copy()
    for j in range(1, model.njoints):
        model.inertias[j] = pin.Inertia.Zero()
    com = spec.rotation @ p + spec.translation
    model.inertias[spec.joint + 1] = pin.Inertia(POINT_MASS, com, np.zeros((3, 3)))
    return dataclasses.replace(robot, model=model, friction=None, identified=None, payload=None,
                               name=f"{robot.name} point mass {index}")


def basis_targets(spec: PayloadSpec, target: np.ndarray, share: float) -> np.ndarray:
    """(10, n) each point form's target [N·m or N]: `share` of `target` split evenly over the points,
    each divided by its weight's bound, so that sum_j W_j target_j = share * target."""
    w = weight_bounds(spec)
    return share * np.asarray(target)[None, :] / (BASIS * np.maximum(w[:, None], 1e-300))


SHARE = 0.5  # of the target the point forms' errors may take together; the form itself keeps the rest


def with_payload(robot: Robot, target: np.ndarray, make, what: str):
    """A grid or plan of `robot` carrying its payload (robot.payload): `make(robot, target, definite)`
    compiles one form of the family with per-joint `target` [N·m or N] (the plain form at
    1 - SHARE of it, each point form at its share, basis_targets); a point form that cannot meet
    its share says so in one line. The loaded parts are then checked against rnea with loads of
    the box attached (verify.check_loaded), as every form's bound is."""
    from ..errors import ModelError, TooLargeError, UnmetTarget
    from .verify import check_loaded

    spec = robot.payload
    plain = dataclasses.replace(robot, payload=None)
    form = make(plain, (1.0 - SHARE) * target, True)
    forms = []
    for j, (p, share) in enumerate(zip(points(spec.radius), basis_targets(spec, target, SHARE))):
        try:
            forms.append(make(point_robot(plain, spec, p, j), share, False))
        except (UnmetTarget, ModelError, TooLargeError) as exc:
            raise UnmetTarget(f": the {what} of the payload's point mass {j} (at {np.round(p, 4).tolist()} m "
                              f"on {spec.frame}) cannot meet its share of the target: {exc}", "payload") from None
    form.payload_basis = PayloadBasis(spec, tuple(forms), *magnitudes(plain, spec))
    form.tolerance = np.asarray(target, dtype=float)
    for mode in form.modes:
        if form.certified_loaded(mode) is not None:
            form.measured[f"loaded_{mode}"] = check_loaded(form, robot, 4, 40, 7, mode, what=f"{mode} {what}")
    return form


def magnitudes(robot: Robot, spec: PayloadSpec) -> tuple[dict, dict]:
    """(part -> (n,), part -> (10, n)): derived bounds of each exact part (its per-row measure) over
    the ranges and state bounds, of the arm and of each point mass alone: |parameter| times the
    bound of the part's sensitivity to it (computed/pruning/parameters.py), summed."""
    from .computed.frames import pinocchio_frames
    from .computed.pruning.parameters import parameter_weights, part_weights

    chosen = pinocchio_frames(robot)
    weights = {"torque": parameter_weights(robot, chosen.links), **part_weights(robot, chosen.links)}
    arm = {part: np.einsum("jk,jki->i", np.abs(chosen.parameters), weights[part]) for part in registry.loadable()}
    own = np.array([np.abs(dynamic_parameters(point_load(p), spec.rotation, spec.translation))
                    for p in points(spec.radius)])  # (10, 10): each point's parameters in the joint frame
    point = {part: own @ weights[part][spec.joint] for part in registry.loadable()}
    return arm, point


def point_load(p: np.ndarray) -> np.ndarray:
    """(10,) a 1 kg point mass at p as a load's numbers (mass, com, inertia about the com: zero)."""
    return np.array([POINT_MASS, *p, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def header_loaded_bounds(form, real: str, interp: str, rounding) -> dict[str, np.ndarray] | None:
    """Part -> (n,) derived bound of a grid's or plan's <part>_loaded in a `real` header: the form's
    own header bound, each point's times its weight's bound plus the weights' own rounding (the
    load's parameters, then Phi^-1 times them: gamma_10 + 12 u of W_j), and the sums' (2 u a point
    on everything summed). `rounding(form, part)` is what a header adds to a form's bound."""
    basis = form.payload_basis
    mode = interp if interp in form.modes else None
    own = form.certified_parts(mode)
    points_ = [f.certified_parts(mode) for f in basis.forms]
    if own is None or any(p is None for p in points_):
        return None
    unit = REALS[real].unit
    w = basis.weight_bounds
    dw = (10 * unit / (1 - 10 * unit) + 12 * unit) * w
    out = {}
    for part in registry.loadable():
        e = own[part] + rounding(form, part)
        ej = np.array([p[part] + rounding(f, part) for p, f in zip(points_, basis.forms)])  # (10, n)
        size = basis.point_magnitude[part] + ej
        total = basis.magnitude[part] + e + ((w + dw)[:, None] * size).sum(axis=0)
        out[part] = (e + ((w + dw)[:, None] * ej).sum(axis=0) + (dw[:, None] * basis.point_magnitude[part]).sum(axis=0)
                     + 2 * (BASIS + 1) * unit * total)
    return out

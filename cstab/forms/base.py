"""The compiled form: what every form (grid table, lazy table, plan, computed RNEA) is and does.

A form maps a state (q, qd, qdd) to torques through coefficients that depend on q alone:

    tau_i = G_i(q) + sum_j I_ij(q) qdd_j + sum_{j<=k} C_ijk(q) qd_j qd_k   [N·m or N]

`Form` holds what they share and writes it once: the provenance of the robot the form was
made from, state checks, the torque loop, the error bound and the mode check. Each form
says how it gets its coefficients (`coefficient_values`), what it stores (`bytes`,
`stored_numbers`, `storage_type`), which joints it reads (`read_joints`) and which error
it certifies (`certified_error`). Writers (hdf5, cgen, summary, report, simulate) dispatch
on the form's class once, never on a `kind` string.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import singledispatch
from typing import ClassVar

import numpy as np

from ..errors import InputError, PartError, UnknownPart
from ..model.coefficients import CoefficientSet
from ..model.friction import Friction
from ..model.robots import HasJoints, Joint
from ..reduce.economies import PRUNED, DroppedJoint, state_bounds
from . import parts as registry
from .reals import REALS

CHUNK = 8192  # states evaluated at once

# form class -> `(form, mode) -> native.Library | None`: its header compiled for this host (forms/native.py)
_NATIVE = singledispatch(lambda form, mode: None)


def register_native(cls: type, library: Callable) -> None:
    """Forms of class `cls` evaluate through `library(form, mode)` (forms/native.py) where it gives one."""
    _NATIVE.register(cls, library)


@dataclass(frozen=True)
class Provenance:
    """The robot a form was made from, as every form records it (HDF5 root attributes)."""

    robot: str  # the robot's name
    source: str  # URDF path, "example-robot-data:<file>" or "builtin:<name>"
    sha256: str  # of the URDF bytes the model was read from (a built-in rod: of its filled URDF text)
    parameters: dict[str, float]  # a built-in model's parameters
    locked: dict[str, float]  # joints fixed at a value [rad or m]
    gravity: np.ndarray  # (3,) [m/s²]
    joints: tuple[Joint, ...]  # in model order, with the ranges and state bounds the form covers
    cstab_version: str
    friction: Friction | None = None  # an identified robot's joint friction, added to every torque
    identified: object = None  # identify.Identification of a fitted robot: the fit's record

    @classmethod
    def of(cls, robot) -> "Provenance":
        """The provenance of a `Robot` as this cstab builds it."""
        from ..version import __version__

        return cls(robot.name, robot.source, robot.sha256, dict(robot.parameters), dict(robot.locked),
                   robot.gravity, robot.joints, __version__, robot.friction, robot.identified)


class Form(HasJoints, ABC):
    """A compiled form of a robot's inverse dynamics. Subclasses are dataclasses whose first
    field is `provenance`; `dropped` and `reference` say which joints are held, and where."""

    kind: ClassVar[str]  # "grid", "plan" or "compute": the HDF5 `kind` attribute
    payload_basis = None  # forms.payload.PayloadBasis of a grid or plan built with --payload (set after building)
    kinematics = None  # the frames' kinematics (computed/kinematics: Kinematics, set after building), or None
    notes = ()  # one-line notices of its build that a user should read (a fallback taken); not stored
    eigenvalue_floor = None  # derived lower bound of lambda_min of the exact M over the ranges [kg·m² or kg] (forms/definite/)
    node_floor = None  # a grid's: derived lower bound of lambda_min of every node's stored M, rounding included [kg·m² or kg]
    convex_modes: ClassVar[tuple[str, ...]] = ()  # modes whose M mixes node matrices with non-negative weights
    modes: ClassVar[tuple[str, ...]]  # evaluation modes; the first is the default

    provenance: Provenance
    dropped: tuple[DroppedJoint, ...]
    reference: np.ndarray  # (n,) value a dropped joint is held at [rad or m]
    tolerance: np.ndarray  # (n,) the budget or target per joint [N·m or N]
    tolerance_spec: str
    cost: np.ndarray  # (K, n) worst torque error each reduction adds [N·m or N] (a field or a property)

    # --- provenance, read through -------------------------------------------------------------
    robot = property(lambda self: self.provenance.robot)
    source = property(lambda self: self.provenance.source)
    sha256 = property(lambda self: self.provenance.sha256)
    parameters = property(lambda self: self.provenance.parameters)
    locked = property(lambda self: self.provenance.locked)
    gravity_vector = property(lambda self: self.provenance.gravity)  # (3,) [m/s²] in the base frame
    joints = property(lambda self: self.provenance.joints)
    cstab_version = property(lambda self: self.provenance.cstab_version)

    def __repr__(self) -> str:  # the arrays would print for pages
        return (f"<cstab {self.kind} of {self.robot}: {self.dof} joints, {self.bytes:,} bytes, "
                f"error bound {float(np.max(self.error_bound)):.3g}>")

    # --- what each form says ------------------------------------------------------------------
    @property
    @abstractmethod
    def bytes(self) -> int:
        """Storage of the numbers the form needs, in its own storage types [bytes]."""

    @property
    @abstractmethod
    def stored_numbers(self) -> int:
        """How many numbers a C header of the form holds (each in the header's real type)."""

    @property
    @abstractmethod
    def storage_type(self) -> str:
        """The number type of what is stored: float64, float32, or a plan's storage mix."""

    @property
    @abstractmethod
    def counts(self) -> dict[str, int]:
        """What the form is made of: coefficients kept/constant/pruned, or a program's operations."""

    @property
    @abstractmethod
    def read_joints(self) -> list[int]:
        """Joints whose value the form reads (a dropped joint is not read), in order."""

    @abstractmethod
    def certified_error(self, mode: str | None = None) -> np.ndarray | None:
        """(n,) derived worst-case torque error per joint [N·m or N] in `mode` (an interpolation,
        or a real type for a computed form), or None where the form has no derived bound."""

    @abstractmethod
    def coefficient_values(self, q: np.ndarray, mode: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(ids (k, 4), values (N, k)) of the coefficients that are not pruned, at q (N, n)."""

    # --- written once -------------------------------------------------------------------------
    @property
    def coefficients(self) -> CoefficientSet:
        return CoefficientSet(self.dof)

    @property
    def ids(self) -> np.ndarray:
        return self.coefficients.ids

    def coefficient_torque(self, ids: np.ndarray, values: np.ndarray, qd=None, qdd=None) -> np.ndarray:
        """Torques [N·m or N] G + I qdd + C qd qd from what `coefficient_values(q)` returns, in its
        order: `ids, values = form.coefficient_values(q)`, then `form.coefficient_torque(ids,
        values, qd, qdd)`; qd and qdd (n,) or (N, n) [rad/s, rad/s² or m/s, m/s²] default to 0.
        A fitted robot's friction is not a coefficient: `torque` adds it."""
        values = np.asarray(values, dtype=float)
        single = values.ndim == 1
        values = np.atleast_2d(values)
        rest = np.zeros((values.shape[0], self.dof))
        qd = rest if qd is None else np.broadcast_to(np.atleast_2d(np.asarray(qd, dtype=float)), rest.shape)
        qdd = rest if qdd is None else np.broadcast_to(np.atleast_2d(np.asarray(qdd, dtype=float)), rest.shape)
        out = self.coefficients.torque(values, np.asarray(ids), qd, qdd)
        return out[0] if single else out

    @property
    def error_bound(self) -> np.ndarray:
        """(n,) worst-case torque error of the reduction over the state bounds [N·m or N]."""
        return sum((d.bound for d in self.dropped), np.zeros(self.dof)) + self.cost.sum(axis=0)

    @property
    def bounded_joints(self) -> list[int]:
        """Joints the form reads whose range its bound needs (what in_range() checks): the bounded
        ones. A periodic joint is wrapped by every header before it is read (forms/wrap.py), so
        its bound holds at any angle up to the wrap's certified |q| (state_in_range() checks that)."""
        return [j for j in self.read_joints if not self.joints[j].periodic]

    def live(self) -> np.ndarray:
        """(K,) bool: coefficients that are not pruned, canonical order."""
        return self.status != PRUNED

    def mode(self, mode: str | None) -> str:
        """`mode`, or the form's default, or a one-line InputError naming the modes it has."""
        if mode is None:
            return self.modes[0]
        if mode not in self.modes:
            raise InputError(f"a {self.kind} form evaluates {' or '.join(self.modes)}, not {mode!r}")
        return mode

    def torque(self, q, qd=None, qdd=None, mode: str | None = None, payload=None, native: bool = True) -> np.ndarray:
        """Torques [N·m or N] at states q, qd, qdd, each (n,) or (N, n); qd and qdd default to 0
        (rest: the gravity torques), as on the command line. `payload` (model.payload.Payload)
        is the load carried, for a form built with one (`payload_in_range` says if it is inside
        the certified box). With `native` (the default) the form's own C header evaluates, compiled
        for this host (forms/native.py), where there is a compiler and the mode is a header's."""
        single = np.ndim(q) == 1
        qd = np.zeros_like(np.asarray(q, dtype=float)) if qd is None else qd
        qdd = np.zeros_like(np.asarray(q, dtype=float)) if qdd is None else qdd
        q, qd, qdd = self._checked(q, qd, qdd)
        mode = self.mode(mode)
        load = self._load(payload)
        out = self._native("torque", mode, q, qd, qdd, load) if native else None
        if out is not None:  # the header's torque, a fitted robot's friction included
            return out[0] if single else out
        out = np.empty_like(q)
        friction = self.provenance.friction
        for s in range(0, q.shape[0], CHUNK):
            e = s + CHUNK
            out[s:e] = (self._torque(q[s:e], qd[s:e], qdd[s:e], mode) if load is None else
                        self._loaded("torque", q[s:e], qd[s:e], qdd[s:e], mode, load))
            if friction is not None:  # as the C header adds it: tau += (viscous qd + coulomb s(qd)) + offset
                out[s:e] += friction.torque(qd[s:e])
        return out[0] if single else out

    def _native(self, part: str, mode: str, q, qd, qdd, load) -> np.ndarray | None:
        """`part` at the states by the form's header compiled for this host, or None (numpy evaluates)."""
        library = _NATIVE(self, mode)
        return None if library is None else library.evaluate(part, q, qd, qdd, load)

    def _torque(self, q, qd, qdd, mode: str) -> np.ndarray:
        ids, values = self.coefficient_values(q, mode)
        return self.coefficients.torque(values, ids, qd, qdd)

    # --- a payload known at run time (build --payload) ------------------------------------------
    @property
    def payload(self):
        """model.payload.PayloadSpec of the load the form takes as an input, or None."""
        return None if self.payload_basis is None else self.payload_basis.spec

    def payload_in_range(self, payload) -> bool:
        """Is the load inside the box the form's loaded error bound covers?"""
        from ..model.payload import as_payload

        return self._payload_spec().contains(as_payload(payload))

    def certified_loaded(self, mode: str | None = None) -> dict[str, np.ndarray] | None:
        """Part -> (n,) derived bound (the part's per-row measure) of the loaded parts, over the
        ranges, the state bounds and the whole payload box; None for a form without a payload
        (or without a derived bound). A grid's or plan's: its own part's bound plus each point
        form's times that point's weight bound (forms/payload.py)."""
        basis = self.payload_basis
        if basis is None:
            return None
        own = self.certified_parts(mode)
        points = [f.certified_parts(mode) for f in basis.forms]
        if own is None or any(p is None for p in points):
            return None
        return self.with_derived({part: own[part] + sum(w * p[part] for w, p in zip(basis.weight_bounds, points))
                                   for part in registry.loadable()}, mode, loaded=True)

    def loaded_magnitude(self, part: str, mode: str | None = None) -> np.ndarray | None:
        """(rows,) derived bound of the loaded part's per-row measure of |value| over the ranges, the state
        bounds and the payload box, its error apart: a grid's or plan's own part's and each point form's
        times that point's weight bound (forms/payload.py); None without one."""
        basis = self.payload_basis
        if basis is None:
            return None
        sizes = [f.part_magnitude(part, mode) for f in (self, *basis.forms)]
        if any(m is None for m in sizes):
            return None
        return sizes[0] + sum(w * m for w, m in zip(basis.weight_bounds, sizes[1:]))

    def loaded_mass_matrix_eigenvalue_bound(self, rows: np.ndarray) -> float | None:
        """Derived lower bound of lambda_min of the form's loaded M, within `rows` of the exact loaded M,
        for a physical load (its inertia positive semi-definite) [kg·m² or kg]: the exact arm's
        (`eigenvalue_floor`) less the largest row, a physical body adding a positive semi-definite
        matrix (its kinetic energy is never negative); None without it."""
        from .definite.search import form_floor

        return form_floor(self.eigenvalue_floor, rows)

    def _payload_spec(self):
        if self.payload is None:
            raise InputError(f"this {self.kind} form takes no payload: build it with --payload LINK "
                             "(computed forms take the load as an input)")
        return self.payload

    def _load(self, payload) -> np.ndarray | None:
        """The load's 10 numbers (payload.Payload.vector), or None without one."""
        if payload is None:
            return None
        from ..model.payload import as_payload

        self._payload_spec()
        return as_payload(payload).vector

    def _loaded(self, part: str, q, qd, qdd, mode: str, load: np.ndarray) -> np.ndarray:
        """`part` with the load, at states of one chunk: the form's own plus each point form's times
        its weight (forms/payload.py); a computed form computes it with the load as an input."""
        basis = self.payload_basis
        if basis is None:
            raise InputError(f"this {self.kind} form takes no payload")

        def of(form):
            return form._torque(q, qd, qdd, mode) if part == "torque" else form._part(part, q, qd, mode)

        out = of(self)
        for w, form in zip(basis.weights(load), basis.forms):
            out = out + w * of(form)
        return out

    # --- the frames' kinematics (forms/parts.py FRAME_PARTS), computed as the header computes them ------
    @property
    def kinematics_convention(self) -> str:
        """The body frames (computed/frames.py) its frames' programs are compiled in: a computed
        form's own (so that a fixed32 header has one binary point of q), else "dh"."""
        return "dh"

    @property
    def frame_names(self) -> list[str]:
        """The frames the form (and its header: CSTAB_<NAME>_FRAME_<FRAME>) carries, in index order."""
        return [] if self.kinematics is None else self.kinematics.names

    def pose(self, q, frame=None, mode: str | None = None, real: str | None = None) -> np.ndarray:
        """Frame `frame`'s (a name or index; None: the first) pose at q: (4, 4) or (N, 4, 4), the
        transform to the base frame (rotation [1], origin [m]), as a `real` header computes it."""
        return self._kinematic("pose", q, None, frame, mode, real)

    def jacobian(self, q, frame=None, mode: str | None = None, real: str | None = None) -> np.ndarray:
        """Its Jacobian at q, (6, n) or (N, 6, n): rows vx vy vz, wx wy wz, world-aligned axes at the
        frame's origin (Pinocchio's LOCAL_WORLD_ALIGNED)."""
        return self._kinematic("jacobian", q, None, frame, mode, real)

    def jacobian_dot_qd(self, q, qd, frame=None, mode: str | None = None, real: str | None = None) -> np.ndarray:
        """J̇ q̇ at (q, qd), (6,) or (N, 6) [m/s², rad/s²]: the frame's classical acceleration at q̈ = 0."""
        return self._kinematic("jacobian_dot_qd", q, qd, frame, mode, real)

    def _kinematic(self, part: str, q, qd, frame, mode, real) -> np.ndarray:
        """A kinematics part, in `real` (default: the mode's real type for a computed form, else
        double), in numpy with the header's own operations (its bits)."""
        if self.kinematics is None:
            raise InputError(f"this {self.kind} form carries no frames: build it with --frame NAME (by default "
                             "the tip frame; --frame none leaves them out)", "frame")
        single, q, qd = self._positions(q, qd)
        mode = self.mode(mode)
        real = real or (mode if mode in REALS else "double")
        if real not in REALS:
            raise InputError(f" {real!r}: choose {', '.join(REALS)}", "real")
        out = self.kinematics.evaluate(frame, part, q, qd, real)
        return out[0] if single else out

    # --- the model's parts (forms/parts.py), friction apart --------------------------
    def gravity(self, q, mode: str | None = None, payload=None, native: bool = True) -> np.ndarray:
        """G(q) [N·m or N] at q, (n,) or (N, n)."""
        return self.part("gravity", q, None, mode, payload, native)

    def mass_matrix(self, q, mode: str | None = None, payload=None, native: bool = True) -> np.ndarray:
        """M(q), (n, n) or (N, n, n), symmetric [kg·m² or kg]."""
        return self.part("mass_matrix", q, None, mode, payload, native)

    def coriolis(self, q, qd, mode: str | None = None, payload=None, native: bool = True) -> np.ndarray:
        """c(q, qd) = sum_{j<=k} C_ijk qd_j qd_k [N·m or N], (n,) or (N, n)."""
        return self.part("coriolis", q, qd, mode, payload, native)

    def coriolis_matrix(self, q, qd, mode: str | None = None, payload=None, native: bool = True) -> np.ndarray:
        """The Christoffel matrix C(q, qd), (n, n) or (N, n, n): C qd = c, C + C^T = dM/dt."""
        return self.part("coriolis_matrix", q, qd, mode, payload, native)

    def mass_matrix_inverse(self, q, mode: str | None = None, payload=None, native: bool = True) -> np.ndarray:
        """M(q)^-1, (n, n) or (N, n, n), symmetric [1/(kg·m²) or 1/kg]: an LDL^T of the form's own M
        (forms/inverse.py), in the mode's real type."""
        return self.part("mass_matrix_inverse", q, None, mode, payload, native)

    def forward_dynamics(self, q, qd, tau, mode: str | None = None, payload=None, native: bool = True) -> np.ndarray:
        """qdd [rad/s² or m/s²] solving M(q) qdd = tau - c(q, qd) - g(q) at torques tau [N·m or N], each
        (n,) or (N, n): the form's own M, c and g (no friction), factorised (forms/inverse.py)."""
        return self.part("forward_dynamics", q, qd, mode, payload, native, tau=tau)

    def friction(self, qd) -> np.ndarray:
        """A fitted robot's joint friction [N·m or N] at qd ((n,) or (N, n)); 0 without friction.
        torque() includes it; the other parts do not."""
        single = np.ndim(qd) == 1
        qd = self._states(qd, "qd")
        fr = self.provenance.friction
        out = np.zeros_like(qd) if fr is None else fr.torque(qd)
        return out[0] if single else out

    def part(self, part: str, q, qd=None, mode: str | None = None, payload=None, native: bool = True,
             tau=None) -> np.ndarray:
        """One of the parts (forms/parts.py) but the torque, which has its own call, at states q (and
        qd, and torques tau [N·m or N], for the parts that read them), each (n,) or (N, n); with
        `payload` (a form built with one), carrying that load; with `native`, by the form's header
        compiled for this host, as `torque`. A derived part is computed from its dependencies'
        values (in the mode's real type, for a computed form's float or double)."""
        p = registry.part(part)
        part = p.name
        if part == "torque":
            raise UnknownPart(f"part {part!r}: the torque is form.torque(q, qd, qdd)", None, part)  # no option's
        single, q, qd = self._positions(q, qd)
        mode = self.mode(mode)
        if p.derived:
            if mode in REALS and mode not in p.reals:  # a mode that is a header's real type: only where it has the part
                raise PartError(f" {part}: not computed in {mode} (no {mode} header has it); use mode "
                                f"{' or '.join(p.reals)}", "quantity", part)
            extra = {}
            if "tau" in p.inputs:
                if tau is None:
                    raise InputError(f" is missing: {part} reads torques, {self.dof} per state [N·m or N]", "tau")
                extra["tau"] = self._states(tau, "tau")
                if extra["tau"].shape != q.shape:
                    raise InputError(f" has {len(extra['tau'])} states but q has {len(q)}", "tau")
            load = self._load(payload)  # the header's own function where it has one (no loaded derived parts)
            out = self._native(part, mode, q, qd, extra.get("tau"), load) if native and load is None else None
            if out is None:
                values = {d: self.part(d, q, qd, mode, payload, native) for d in p.depends}
                out = p.combine(values, q, qd, self._dtype(mode), **extra)
            return out[0] if single else out
        load = self._load(payload)
        out = self._native(part, mode, q, qd, None, load) if native else None
        if out is not None:
            return out[0] if single else out
        out = np.empty((q.shape[0],) + p.shape(self.dof))
        for s in range(0, q.shape[0], CHUNK):
            e = s + CHUNK
            out[s:e] = (self._part(part, q[s:e], qd[s:e], mode) if load is None else
                        self._loaded(part, q[s:e], qd[s:e], np.zeros_like(q[s:e]), mode, load))
        return out[0] if single else out

    def __getattr__(self, name: str):
        """form.<part>(q[, qd], mode, payload, native) for a part registered beyond the methods above."""
        if name.startswith("_") or name not in registry.names() or name == "torque":
            raise AttributeError(name)
        reads_qd = "qd" in registry.part(name).inputs

        def method(q, *args, **kwargs):
            if reads_qd:
                return self.part(name, q, *args, **kwargs)
            return self.part(name, q, None, *args, **kwargs)
        return method

    @staticmethod
    def _dtype(mode: str) -> type:
        """The numpy type a derived part is computed in: a computed form's mode's real type, else double."""
        real = REALS.get(mode)
        return real.dtype if real is not None and real.floating else np.float64

    def part_magnitude(self, part: str, mode: str | None = None) -> np.ndarray | None:
        """(rows,) derived bound of the part's per-row measure of |value| over the ranges and the state
        bounds, as the form computes it (its error apart), for a derived part's rounding bound: the
        coefficients' magnitudes times the part's weights; None where the form has none."""
        size = self.coefficient_magnitudes(mode)
        if size is None:
            return None
        velocity, acceleration = state_bounds(self)
        return size @ registry.part(part).weights(self.coefficients, velocity, acceleration)

    def coefficient_magnitudes(self, mode: str | None = None) -> np.ndarray | None:
        """(K,) derived bound of |coefficient| as evaluated over the ranges (canonical order); None
        where the form has none (the default)."""
        return None

    def _part(self, part: str, q, qd, mode: str) -> np.ndarray:
        """The part from the coefficients; a form with its own code for the part overrides this."""
        ids, values = self.coefficient_values(q, mode)
        return self.coefficients.part(part, values, ids, qd)

    def certified_parts(self, mode: str | None = None) -> dict[str, np.ndarray] | None:
        """Part -> (n,) derived bound per row of what the form's part may differ from the robot's
        (forms/parts.py: |error| for the vectors, sum_j |error_ij| for the matrices), over the ranges
        and the state bounds; None without a derived bound."""
        errors = self.coefficient_errors(mode)
        if errors is None:
            return None
        velocity, acceleration = state_bounds(self)
        out = {"torque": self.certified_error(mode)}
        for part in registry.primitive()[1:]:
            weights = registry.part(part).weights(self.coefficients, velocity, acceleration)
            out[part] = errors @ weights + self._dropped_part(part)
        return self.with_derived(out, mode)

    def with_derived(self, bounds: dict[str, np.ndarray], mode: str | None, loaded: bool = False,
                      unit: float | None = None) -> dict[str, np.ndarray]:
        """`bounds` (part -> (rows,)) and each derived part's, from its dependencies' bounds and
        magnitudes, in the arithmetic its Python evaluation uses (the mode's real type, or double;
        `unit`, a header's); `loaded`: of the loaded parts (those with a _loaded function, Part.loads)."""
        velocity, acceleration = state_bounds(self)
        unit = float(np.finfo(self._dtype(self.mode(mode))).eps) / 2 if unit is None else unit
        size = self.loaded_magnitude if loaded else self.part_magnitude
        for name in registry.derived():
            p = registry.part(name)
            if not all(d in bounds for d in p.depends) or (loaded and not p.loads) or (
                    mode in REALS and mode not in p.reals):  # as part(): a real type without the part has no bound of it
                continue
            magnitudes = {d: size(d, mode) for d in p.depends}
            if any(m is None for m in magnitudes.values()):
                continue
            magnitudes = {d: m + bounds[d] for d, m in magnitudes.items()}
            bounds[name] = registry.derived_bound(p, bounds, magnitudes, velocity, acceleration, unit, self, mode,
                                                  loaded=loaded)
        return bounds

    def mass_matrix_eigenvalue_bound(self, mode: str | None = None, rows: np.ndarray | None = None) -> float | None:
        """Derived lower bound of lambda_min(M_form(q)) over the ranges in `mode` [kg·m² or kg]: the exact
        M's (`eigenvalue_floor`) less the form's largest mass-matrix row bound (`rows`, by default
        the mode's certified one: Weyl, definite/search.py), or in a mode mixing node matrices with
        non-negative weights the least node's (`node_floor`, lambda_min being concave) where larger;
        None without either."""
        from .definite.search import form_floor

        if rows is None:
            parts = self.certified_parts(mode)
            rows = None if parts is None else parts["mass_matrix"]
        found = [b for b in (form_floor(self.eigenvalue_floor, rows),
                             self.node_floor if (mode or self.modes[0]) in self.convex_modes else None)
                 if b is not None]
        return max(found) if found else None

    def coefficient_errors(self, mode: str | None = None) -> np.ndarray | None:
        """(K,) derived bound of |error| of each coefficient over the ranges (canonical order), all
        causes but dropped joints included; None where the form has none (the default)."""
        return None

    def _dropped_part(self, part: str) -> np.ndarray:
        """(n,) what the dropped joints cost `part`. Their bounds are torque bounds, sums over
        coefficients of |change| times the coefficient's torque weight (G: 1, I_ij: |qdd_j|,
        C_ijk: |qd_j qd_k|, at the state bounds), so the part's own weights bound it through
        their largest ratio to the torque's: 1 for gravity and the Coriolis vector, 1 / min
        |qdd| for the mass matrix, max (qd_j + qd_k) / (2 qd_j qd_k) for the Coriolis matrix."""
        torque = sum((d.bound for d in self.dropped), np.zeros(self.dof))
        velocity, acceleration = state_bounds(self)
        if part == "mass_matrix":
            return torque / max(float(acceleration.min()), 1e-300)
        if part == "coriolis_matrix":
            v = np.maximum(velocity, 1e-300)
            return torque * float((0.5 * (v[:, None] + v[None, :]) / (v[:, None] * v[None, :])).max())
        return torque

    def _positions(self, q, qd) -> tuple[bool, np.ndarray, np.ndarray]:
        """(one state given?, q (N, n), qd (N, n): 0 where None) checked, for a part of q and qd."""
        single = np.ndim(q) == 1
        q = self._states(q, "q")
        qd = np.zeros_like(q) if qd is None else self._states(qd, "qd")
        if qd.shape != q.shape:
            raise InputError(f"{q.shape=} and {qd.shape=} must be equal")
        return single, q, qd

    def _states(self, x, name: str) -> np.ndarray:
        """x as (N, n) floats, or a one-line InputError naming the problem."""
        arr = np.atleast_2d(np.asarray(x, dtype=float))
        if arr.ndim != 2 or arr.shape[1] != self.dof:
            raise InputError(f"{name} has shape {np.shape(x)} but the table has dof={self.dof} joints")
        if not np.all(np.isfinite(arr)):
            raise InputError(f"{name} contains NaN or infinity")
        return arr

    def _checked(self, q, qd, qdd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, qd, qdd = (self._states(x, name) for x, name in ((q, "q"), (qd, "qd"), (qdd, "qdd")))
        if not q.shape == qd.shape == qdd.shape:
            raise InputError(f"{q.shape=}, {qd.shape=} and {qdd.shape=} must be equal")
        return q, qd, qdd


def measured_field():
    """A dataclass field for measured errors: mode or state set -> max |error| per joint."""
    return field(default_factory=dict)

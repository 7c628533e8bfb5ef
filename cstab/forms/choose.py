"""Store or compute? Compile every form that can meet the error target and keep the one with the
fewest operations, counted from the code each would emit.

Candidates are the plan (plan/compile.py: coefficients as exact trigonometric expansions) and the
computed form (computed/compile.py: RNEA specialised and pruned). Grid tables are not candidates for
--max-error under auto: a grid certified within the target is far larger than a plan or computed
form (the build summary says which M each interpolation mode would need, `grid_reason`);
`--method grid --max-error E` builds that grid where it fits (grid/build.certified_build).
A candidate that cannot be compiled, or that exceeds --budget, says why instead; so does a plan
whose expansion would be too large (found before it is expanded) or that provably needs more
operations than the computed form (found before it is pruned and checked; plan/compile.py). A
target of 0 is exact up to the real type's rounding (reduce/target.py): a form qualifies when
nothing is pruned or dropped by measure and its header bound is derived, the rounding alone.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import CstabError, InputError, ModelError, RefutedBound, TooLargeError, UnmetTarget, UnsupportedReal
from ..reduce.stages import stage
from ..reduce.target import EXACT, Target
from .reals import REALS

METHODS = ("auto", "grid", "plan", "compute")


@dataclass
class Candidate:
    """One form considered: its operations per call, bytes, and why it lost (or None)."""

    method: str
    form: object | None
    operations: dict[str, int] = field(default_factory=dict)
    bytes: int | None = None
    reason: str | None = None
    error: CstabError | None = None  # what refused it, where the compiler did
    seconds: float | None = None  # [s] wall time its compilation took (measured)

    @property
    def total(self) -> int:
        return sum(self.operations.values()) if self.operations else 0


def candidate(method: str, robot, max_error: Target, budget: int | None, real: str,
              beat: int | None = None, among: bool = False) -> Candidate:
    """Compile `method` ("plan" or "compute") for the target; a failure becomes the reason. With
    `beat`, the operations of a candidate already compiled, a plan that provably needs more is
    not compiled to the end; `among` others (auto), a form the build's own check refutes is not
    a candidate, and says why, instead of stopping the build."""
    from ..cgen import header_bound, operation_count

    if not REALS[real].supports(method):
        return Candidate(method, None, reason="--real fixed32 is emitted for computed forms only (a plan's sums are "
                                               "float or double)")
    start = time.perf_counter()
    try:
        if method == "plan":
            from .plan.compile import compile_plan

            with stage(f"{robot.name}: plan"):
                form = compile_plan(robot, max_error, budget, beat=beat)
        else:
            from .computed.compile import compile_computation

            form = compile_computation(robot, max_error)
    except (UnmetTarget, ModelError, UnsupportedReal, TooLargeError) as exc:  # this form fails; bad input stops
        return Candidate(method, None, reason=str(exc), error=exc, seconds=time.perf_counter() - start)
    except RefutedBound as exc:  # the build's own check refuted a bound: among candidates, the others answer
        if not among:
            raise
        return Candidate(method, None, reason=f"{exc} (so it is not a candidate)")
    if real not in form.modes and real == "fixed32":
        return Candidate(method, None, reason="--real fixed32: a fitted robot's friction (its smooth sign divides) is "
                                              "not in fixed point; use --real float or double")
    part = "torque_loaded" if form.payload is not None else "torque"  # what a form built for a load is for
    found = Candidate(method, form, operation_count(form, part, interp="exact", real=real),
                      form.bytes + payload_bytes(form), seconds=time.perf_counter() - start)
    bound = header_bound(form, interp="exact", real=real)
    if not max_error.is_zero and bound is None:
        found.reason = "its error has no derived bound (a joint was dropped by sampling), so no target can be promised"
    elif not max_error.is_zero and (bound > form.tolerance).any():  # one rule for every form: the header's bound
        worst = int(np.argmax(bound / np.maximum(form.tolerance, 1e-300)))
        found.reason = (f"its certified error in {real} ({bound[worst]:.3g} on {form.joints[worst].name}, rounding "
                        f"included) exceeds the target {form.tolerance[worst]:.3g}; raise --max-error"
                        + (" or use --real double" if real == "float" else ""))
    elif not max_error.is_zero and form.payload is not None and (loaded_bound(form, real) > form.tolerance).any():
        bound = loaded_bound(form, real)
        worst = int(np.argmax(bound / np.maximum(form.tolerance, 1e-300)))
        found.reason = (f"its loaded torque's certified error in {real} ({bound[worst]:.3g} on "
                        f"{form.joints[worst].name}, over the whole payload box) exceeds the target "
                        f"{form.tolerance[worst]:.3g}; lower --payload-mass or raise --max-error"
                        + (" or use --real double" if real == "float" else ""))
    elif budget is not None and found.bytes > budget:
        found.reason = f"needs {found.bytes:,} bytes, over --budget {budget:,}"
    return found


def loaded_bound(form, real: str) -> np.ndarray:
    """(n,) the certified error of the header's torque_loaded in `real` over the payload box."""
    from ..cgen import header_loaded, header_rounding

    if form.payload_basis is not None:
        bounds = header_loaded(form, interp="exact", real=real)
        return np.full(form.dof, np.inf) if bounds is None else bounds["torque"]
    return form.certified_loaded(real)["torque"] + header_rounding(form, "torque_loaded", interp="exact", real=real)


def payload_bytes(form) -> int:
    """What a grid's or plan's payload point forms store [bytes]; 0 for other forms."""
    return 0 if form.payload_basis is None else form.payload_basis.bytes


def choose(robot, max_error: Target | None, budget: int | None, method: str = "auto",
           real: str = "float") -> tuple[object, list[Candidate]]:
    """(chosen form, every candidate in order of operations) for `cstab build --max-error`; no
    target (None) is exact, for --method compute."""
    if method not in METHODS:
        raise InputError(f" {method!r}: choose one of {', '.join(METHODS)}", "method", method)
    if method == "grid":
        raise InputError(" grid: a grid is not chosen among the forms: forms.grid.build.certified_build builds the "
                         "grid certified within --max-error (`cstab build --method grid --max-error E`)", "method",
                         method)
    if max_error is None:
        if method != "compute":
            raise InputError(f" {method} needs --max-error, e.g. --max-error 1%", "method", method,
                             option="--max-error")
        max_error = EXACT
    found = []
    for m in ["compute", "plan"] if method == "auto" else [method]:  # the computed form first: it is quick,
        won = [c.total for c in found if c.reason is None]  # and a plan that cannot beat it is cut short
        found.append(candidate(m, robot, max_error, budget, real, min(won) if won else None, method == "auto"))
    fit = sorted((c for c in found if c.reason is None), key=lambda c: c.total)
    if not fit:
        if len(found) == 1:  # one form asked for: its own refusal
            raise found[0].error or UnmetTarget(found[0].reason)
        raise UnmetTarget("; ".join(f"{c.method}: {c.reason}" for c in found))
    if method == "auto" and robot.payload is None:
        with stage(f"{robot.name}: the grid the target would need"):
            found.append(Candidate("grid", None, reason=grid_reason(robot, fit[0].form.tolerance)))
    order = fit + [c for c in found if c.reason is not None]
    return fit[0].form, order


def target_note(form, target: Target | None) -> str | None:
    """Which joints' percentage `target` was taken of the torque they need, not of their limit."""
    if target is None or not target.percent or target.is_zero:
        return None
    spec, share = str(target), target.value / 100.0
    below = [(j, t / share) for j, t in zip(form.joints, form.tolerance)
             if j.effort and t < share * j.effort * (1 - 1e-9)]
    if not below:
        return None
    return (f"target   {spec} of the torque a joint needs where its effort limit is larger: "
            + ", ".join(f"{j.name} needs {need:.3g} of {j.effort:g}" for j, need in below))


def grid_reason(robot, target) -> str:
    """Why no grid table is compiled for the target: the resolution its certified bound needs."""
    from ..model.coefficients import CoefficientSet
    from ..model.dynamics import Dynamics
    from ..units import human_size
    from .grid.certify import sections_needed

    if not np.all(np.asarray(target) > 0):
        return "an exact target (0) needs an infinitely fine grid: a grid interpolates, it is never exact"
    need = sections_needed(Dynamics(robot), robot, target)  # the expansion the reduction made (reduce/memo.py)
    if need is None:
        return "no exact expansion of this robot's coefficients, so no certified grid"
    axes = len([j for j in robot.joints])
    size = CoefficientSet(robot.dof).size * 8
    def amount(nbytes: float) -> str:
        return human_size(int(nbytes)) if nbytes < 2**50 else f"{nbytes:.2g} bytes"

    def grid_bytes(m: int) -> float:  # as a float, without overflow (10^308 bytes and beyond: inf)
        return float(np.exp(min(np.log(size) + axes * np.log(m + 1.0), 709.0)))

    parts = [f"{mode} needs M = {m:,} per joint (up to {amount(grid_bytes(m))})"
             for mode, m in need.items()]
    return "certified within the target, " + "; ".join(parts) + " (build it with --resolution M)"


def describe(candidates: list[Candidate], real: str, target: Target | None = None) -> list[str]:
    """Lines for the build summary: the chosen form and the runners-up, with their counts."""
    note = target_note(candidates[0].form, target) if candidates and candidates[0].form is not None else None
    lines = [note] if note else []
    for rank, c in enumerate(candidates):
        head = "form    " if rank == 0 else "        "
        if c.reason is None:
            ops = c.operations
            tag = "chosen" if rank == 0 else "runner-up"
            what = " of torque_loaded" if c.form.payload is not None else ""
            lines.append(f"{head} {tag}: {c.method:<8}{c.total:>9,} operations per call{what} ({ops['multiplications']:,} "
                         f"multiplications + {ops['additions']:,} additions, in {real}), {c.bytes:,} bytes")
        else:
            lines.append(f"{head} not:    {c.method:<8} {c.reason}")
    return lines

"""`cstab build --max-error`: the smallest plan whose torque error stays within a target per joint."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ...errors import IndefiniteAtSample, ModelError, OutmatchedError, UnmetTarget
from ...model.coefficients import CoefficientSet, I
from ...model.expansion import EXACT, MAX_NODES, exact_fit, multi_indices
from ...model.memo import form as form_once
from ...model.robots import Robot
from ...reduce.economies import (
    cheapest_first,
    coefficient_weights,
    diagonal_inertia,
    state_bounds,
    structural_independence,
)
from ...reduce.stages import stage
from ...reduce.step import reduce_robot
from ...reduce.target import Target
from .. import parts as registry
from ..base import Provenance
from ..definite.floor import robot_floor
from ..verify import check_against_rnea, check_parts
from .plan import Plan
from .storage import STORAGE, STORAGE_BYTES, quantize

PRUNE_SHARE = 0.6  # of the budget left after dropped joints; the rest pays for rounding
MASS_SHARE = 0.5  # of a tight eigenvalue bound of the exact M a repaired plan's mass-matrix rows may take
DROP_SHARE = 0.5  # of the target the dropped joints may take


def compile_plan(
    robot: Robot,
    max_error: Target,
    budget: int | None = None,
    samples: int = 2000,
    seed: int = 0,
    storage: Sequence[str] = STORAGE,
    definite: bool = True,
    beat: int | None = None,
) -> Plan:
    """Compile `robot` to a Plan whose worst-case error is within `max_error` per joint.

    max_error (reduce/target.py) is N·m (or N) or a percentage of each joint's effort limit (of
    its peak torque where smaller), as for --tolerance; a plan is never exact (its coefficients are
    stored rounded), so it needs a target above 0. The bound is checked against
    rnea on `samples` seeded states and as many held-out ones, and (`definite`) the mass
    matrix positive definite there. A robot with a payload (build --payload) gets a plan
    per basis point too (forms/payload.py).

    With `beat` (the operations of a form already compiled, `cstab build`'s choice), a plan
    that provably needs more is refused before it is pruned and checked (OutmatchedError): a
    term whose worst torque alone exceeds the pruning budget on a joint is never pruned, and
    each such term of a non-constant product is a multiplication of its own. (A plan with a
    payload, its point plans compiled one by one, is not cut.) Before any expansion, a plan
    whose expansion would exceed MAX_NODES samples on the joints it cannot drop is refused
    (_within_size): a tree's hand cannot be expanded.

    Compiled once a process per robot content and arguments (model/memo.py's `form`): a copy is
    returned.
    """
    return form_once(robot, ("plan", max_error, budget, samples, seed, tuple(storage), definite, beat),
                     lambda: _compile(robot, max_error, budget, samples, seed, storage, definite, beat))


def _compile(robot: Robot, max_error: Target, budget: int | None, samples: int, seed: int, storage: Sequence[str],
             definite: bool, beat: int | None) -> Plan:
    """compile_plan's compilation."""
    if robot.payload is not None:
        from ..payload import with_payload

        target = reduce_robot(robot, max_error, drop_share=None).target
        form = with_payload(robot, target, lambda r, t, d: compile_plan(r, Target.absolute(t), budget, samples, seed,
                                                                        storage, d), "plan")
        form.tolerance_spec = str(max_error)
        return form
    step = reduce_robot(robot, max_error, drop_share=DROP_SHARE,
                        before_expansion=lambda effects, target: _within_size(robot, effects, target))
    dyn, effects, target, dropped, reference, left = (step.dyn, step.effects, step.target, step.dropped,
                                                      step.reference, step.left)
    if np.any(target <= 0):
        raise UnmetTarget(f" {max_error}: a plan needs a target above 0: it stores its coefficients rounded, so it is "
                          "never exact (0 is exact up to the real type's rounding: the computed form)", "max_error",
                          max_error)
    gone = {d.joint for d in dropped}
    weights = coefficient_weights(robot)  # (K, n)
    with stage(f"{robot.name}: plan's exact expansion over {robot.dof - len(gone)} joints"):
        bases, coef, zeroed = exact_fit(dyn, robot, [j for j in range(robot.dof) if j not in gone], reference,
                                        weights, np.maximum(1e-6 * left, EXACT * effects.peak), seed, zero_noise=False)
    alpha = multi_indices(bases)
    if beat is not None:  # before the (terms x joints) arrays below: a tree's plan has millions of terms
        kept = _never_pruned(coef, alpha, weights, PRUNE_SHARE * left)
        if kept > beat:
            raise OutmatchedError(f"cannot win: at this target its exact expansion keeps at least {kept:,} terms, "
                                  f"a multiplication each, against {beat:,} operations")
    rows, cols = np.nonzero(coef)
    bound = np.abs(coef[rows, cols])[:, None] * weights[cols]  # (T, n) worst torque of each term
    diagonal = diagonal_inertia(CoefficientSet(robot.dof).ids)[cols] & ~alpha[rows].any(axis=1)

    floor, tight = robot_floor(robot, dyn) if definite else (None, False)  # [kg·m² or kg] the exact M's (forms/definite/)

    # (K, n) how much an error of 1 in each coefficient moves each row of M's bound (sum_j |dM_ij|: rows i and j of
    # I_ij), and so (T, n) each term's share of them
    mass_weights = registry.part("mass_matrix").weights(CoefficientSet(robot.dof), *state_bounds(robot))
    mass_rows = np.abs(coef[rows, cols])[:, None] * mass_weights[cols]

    def pruned(protect: np.ndarray, last: bool = False, mass: bool = False) -> Plan:
        """The exact expansion pruned within the budget, `protect`ed terms kept, stored and checked
        (IndefiniteAtSample where its mass matrix is not positive definite at a seeded state); with
        `mass`, the mass matrix's row bounds kept within MASS_SHARE of the exact M's tight eigenvalue
        bound too (pruning, the fit's noise and storage: its derived bound stays positive)."""
        mass_left = None
        if mass:
            mass_left = MASS_SHARE * floor - zeroed @ mass_weights  # less the fit's noise in M's rows
            keep = _prune(np.hstack([bound, mass_rows]), np.concatenate([PRUNE_SHARE * left, PRUNE_SHARE * np.maximum(mass_left, 0.0)]),
                          protect=protect)
            mass_left = mass_left - mass_rows[~keep].sum(axis=0)
        else:
            keep = _prune(bound, PRUNE_SHARE * left, protect=protect)  # I_ii's constant term stays
        cost = zeroed[:, None] * weights  # nothing: the fit's noise terms are pruned here, at their cost
        np.add.at(cost, cols[~keep], bound[~keep])
        kept_rows, kept_cols = rows[keep], cols[keep]
        values, kinds, scales, rounding = _choose_storage(coef, kept_rows, kept_cols, weights, left - cost.sum(axis=0),
                                                          storage, None if mass_left is None else (mass_weights, mass_left))
        cost += rounding
        order = np.lexsort((kept_rows, kept_cols))
        kept_rows, kept_cols, values = kept_rows[order], kept_cols[order], values[order]
        used = np.unique(kept_rows)
        remap = np.full(len(alpha), -1)
        remap[used] = np.arange(len(used))
        plan = Plan(
            provenance=Provenance.of(robot), bases=tuple(bases),
            reference=reference, alpha=alpha[used].astype(np.int64), term_coefficient=kept_cols.astype(np.int64),
            term_alpha=remap[kept_rows].astype(np.int64), value=values, storage=kinds, scale=scales, cost=cost,
            dropped=tuple(dropped), tolerance=target, tolerance_spec=str(max_error), measured={},
        )
        if budget is not None and plan.bytes > budget:
            best = _best_within(plan, bound[keep][order], budget)
            raise UnmetTarget(
                f" {max_error} needs {plan.bytes:,} bytes, over --budget {budget:,}; within the budget "
                f"the best worst-case error is {best:.3g} (largest per joint); raise --budget to {plan.bytes:,}",
                "max_error", max_error, option="--budget")
        derived = plan.error_bound  # derived; with a joint dropped by sampling, its sampled part
        if np.any(derived > target * (1 + 1e-12)):
            worst = int(np.argmax(derived / target))
            raise UnmetTarget(f" {max_error}: the plan's bound reaches {derived[worst]:.3g} on "
                              f"{robot.joints[worst].name} (pruning, storage and the dropped joints), over the target "
                              f"{target[worst]:.3g}; raise --max-error", "max_error", max_error, option="--max-error")
        plan.eigenvalue_floor = floor
        smallest = plan.mass_matrix_eigenvalue_bound()
        if tight and smallest is not None and smallest <= 0 and not last:  # the derived promise fails: keep more of M
            error = IndefiniteAtSample(f"the plan's mass matrix is not proven positive definite: its derived smallest "
                                       f"eigenvalue bound is {smallest:.3g} kg·m²", smallest)
            error.derived = True  # by the bound, not at a sampled state
            raise error
        plan.measured = check_against_rnea(plan, dyn, robot, derived, {"samples": seed, "held_out": seed + 1}, samples,
                                           what="plan")  # its own bound, which the target holds
        check_parts(plan, dyn, robot, 200, seed + 2, what="plan", definite=definite)
        return plan

    def unproven(plan: Plan) -> tuple[str, ...]:
        """The note of a plan whose mass matrix's derived bound is not positive, though a converged search's."""
        smallest = plan.mass_matrix_eigenvalue_bound()
        if not (tight and smallest is not None and smallest <= 0):
            return ()
        return ((f"its mass matrix's derived smallest eigenvalue bound is {smallest:.3g} kg·m² (the exact M's "
                 f"{floor:.3g} less its mass-matrix row bound): not proven positive definite"),)

    try:
        return pruned(diagonal)
    except IndefiniteAtSample as error:  # huge velocity limits make inertia terms small beside the target, and pruning
        first = error                    # them can leave M indefinite (or unproven): prune M within the bound, or keep
    if tight and floor is not None:      # every inertia term, as grids do
        try:
            plan = pruned(diagonal, mass=True)
        except IndefiniteAtSample:
            pass
        else:
            plan.notes = (("pruning the mass matrix's terms as the target allows left it indefinite at a seeded state "
                           "or its derived eigenvalue bound not positive: its terms are pruned within "
                           f"{MASS_SHARE:g} of the exact M's eigenvalue bound {floor:.3g} kg·m²"),)
            return plan
    plan = pruned(diagonal | (CoefficientSet(robot.dof).ids[cols, 0] == I), last=True)
    if unproven(plan) and getattr(first, "derived", False):  # keeping every term does not prove it: the pruned plan
        try:
            pruned_plan = pruned(diagonal, last=True)
            pruned_plan.notes = unproven(pruned_plan)
            return pruned_plan
        except IndefiniteAtSample:  # indefinite at a seeded state: the plan with every inertia term, as below
            pass
    plan.notes = (("pruning the mass matrix's terms left it indefinite at a seeded state or its derived eigenvalue "
                   "bound not positive: every inertia term is kept"),) + unproven(plan)
    return plan


def _within_size(robot: Robot, effects, target: np.ndarray) -> None:
    """Before any expansion: refuse the plan whose exact expansion would exceed MAX_NODES samples
    on the joints it cannot drop. A joint is kept where its sampled effect (a lower bound of the
    derived one, which decides) alone exceeds DROP_SHARE of the target and the expansion's noise
    on some joint; its axis has at least 5 basis functions (3 for a prismatic joint)."""
    threshold = np.maximum(DROP_SHARE * target, EXACT * effects.peak) * (1 + 1e-6) + 1e-12 * effects.peak
    structural = structural_independence(robot)
    kept = [j for j in range(robot.dof) if j not in structural and np.any(effects.effect[j] > threshold)]
    nodes = math.prod(3 if robot.joints[j].type == "prismatic" else 5 for j in kept)
    if nodes > MAX_NODES:
        count = f"{nodes:,}" if nodes < 10**12 else f"{float(nodes):.3g}"
        raise ModelError(f"an exact plan over at least {len(kept)} joints (those no share of the target can "
                          f"drop) needs at least {count} samples (over {MAX_NODES:,}); lock or drop joints "
                          "(--lock), or use a grid table (no --max-error)")


def _never_pruned(coef: np.ndarray, alpha: np.ndarray, weights: np.ndarray, limit: np.ndarray,
                  block_bytes: int = 64 * 2**20) -> int:
    """How many nonzero terms of a non-constant basis product have a worst torque alone over
    `limit` (n,) on some joint (|coef| weights[c] > limit: _prune never drops them), counted a
    block of coefficients at a time, without the (terms x joints) array."""
    varying = np.flatnonzero(alpha.any(axis=1))
    step = max(1, block_bytes // max(8 * len(varying), 1))
    count = 0
    for start in range(0, coef.shape[1], step):
        part = np.abs(coef[varying, start : start + step])
        over = np.zeros(part.shape, dtype=bool)
        for i in range(len(limit)):
            over |= part * weights[start : start + step, i] > limit[i]
        count += int(np.count_nonzero(over & (part != 0)))
    return count


def _prune(bound: np.ndarray, budget: np.ndarray, protect: np.ndarray) -> np.ndarray:
    """Keep-mask over terms: drop the cheapest while each joint's total stays within budget (the
    fit's rounding noise first, as the cheapest, but only within the budget too: at a target
    below the noise the noise terms are the model); `protect`ed terms (each joint's own mean
    inertia) always stay."""
    keep = np.ones(len(bound), dtype=bool)
    left = budget.copy()
    safe = np.where(budget > 0, budget, np.inf)
    order = cheapest_first((bound / safe).max(axis=1))
    order = order[~protect[order]]
    # the greedy, exactly (the same subtractions in the same order), fast: the leading run of terms
    # that each fit what the ones before left, at once; then only the terms that still fit
    steps = np.subtract.accumulate(np.vstack([left[None, :], bound[order]]), axis=0)  # left after each drop
    fits = np.all(bound[order] <= steps[:-1], axis=1)
    run = len(order) if fits.all() else int(np.argmin(fits))
    keep[order[:run]] = False
    left = steps[run].copy()
    for t in order[run:][np.all(bound[order[run:]] <= left, axis=1)]:  # left only shrinks: the rest never fit
        if np.all(bound[t] <= left):
            keep[t] = False
            left = left - bound[t]
    return keep


def _choose_storage(coef, rows, cols, weights, budget, storage, mass=None):
    """Per coefficient the smallest storage type whose rounding fits what is left of the budget (and,
    with `mass` = ((K, n) M's row weights of each coefficient, (n,) what is left of the mass matrix's
    row bounds), of those too: an inertia coefficient's rounding moves rows i and j of M)."""
    values = np.empty(len(rows))
    kinds = [""] * coef.shape[1]
    scales = np.ones(coef.shape[1])
    rounding = np.zeros_like(weights)
    left = np.maximum(budget, 0.0)
    present = np.unique(cols)
    order = present[cheapest_first([-np.abs(coef[rows[cols == c], c]).max() for c in present])]
    for c in order:
        sel = cols == c
        exact = coef[rows[sel], c]
        moved = None if mass is None else mass[0][c]  # the rows of M this coefficient's rounding moves
        for kind in storage:
            stored, scale = quantize(exact, kind)
            size = np.abs(stored - exact).sum()
            err = size * weights[c]
            if (np.all(err <= left) and (moved is None or np.all((size * moved <= mass[1]) | (moved == 0)))
                    or kind == storage[-1]):
                break
        values[sel], kinds[c], scales[c] = stored, kind, scale
        rounding[c] = err
        left = np.maximum(left - err, 0.0)
        if moved is not None:
            mass[1][:] = mass[1] - size * moved
    return values, kinds, scales, rounding


def _best_within(plan: Plan, bound: np.ndarray, budget: int) -> float:
    """Worst-case error (largest joint) keeping the most important terms that fit in `budget`.

    `bound` (T, n) is in the plan's term order; each term costs its value in its coefficient's
    storage type plus its 2-byte product index, the rest of the plan's bytes are fixed.
    """
    cost = np.array([STORAGE_BYTES[plan.storage[c]] + 2 for c in plan.term_coefficient])
    left = budget - (plan.bytes - int(cost.sum()))
    dropped = np.zeros(plan.dof)
    for t in cheapest_first(-bound.max(axis=1)):
        if cost[t] <= left:
            left -= cost[t]
        else:
            dropped += bound[t]
    return float((plan.error_bound + dropped).max())

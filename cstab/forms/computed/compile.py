"""`cstab build --method compute`: figure 7's full calculation, generated and pruned to an error target.

The robot's RNEA is written out symbolically (symbolic.py) with its constants folded and
common subexpressions shared, then turned into a straight-line program (program.py).
Inertial parameters whose worst-case effect (pruning/parameters.py) fits the per-joint budget are
set to zero, largest savings first, as Armstrong, Khatib & Burdick (1986) simplified the
PUMA's model by hand, with two guards: a body's spatial inertia stays positive definite
(so the mass matrix does), and a part of the budget is kept for rounding in float. What the
parameters leave buys operations: values of the program are replaced by constants within
derived bounds (pruning/values.py). A value often buys more than a parameter for the same
N·m, so the parameters are given several shares of the budget and the shortest program kept.
The result is checked against rnea on seeded and held-out states; a miss beyond the derived
bound is an internal error, never a printed number.
"""

from __future__ import annotations

import numpy as np

from ...errors import IndefiniteAtSample, IndefiniteMassMatrix, RefutedBound
from ...model.memo import form as form_once
from ...model.memo import once
from ...model.robots import Robot
from ...reduce.economies import cheapest_first
from ...reduce.stages import say_done, stage
from ...reduce.step import reduce_robot
from ...reduce.target import EXACT, Target
from ..base import Provenance
from ..definite.floor import robot_floor
from ..verify import check_against_rnea, check_loaded, check_parts
from .computation import UNIT_ROUNDOFF, Computation, sincos_error
from .frames import CONVENTIONS, PARAMETERS_PER_BODY, Frames, express_map, frames
from .program import Program, from_casadi, rounding_bound, shapes
from .pruning.parameters import parameter_weights, part_weights
from .pruning.values import (
    Vectors,
    input_intervals,
    prune_values,
    vector_bounds,
    with_vectors,
)
from .regroup import regroup
from .rounding import model_error, part_flags
from .rounding import rounding_bound as vector_rounding_bound
from .symbolic import crba_expression, input_box, rnea_expression, row_measure

# what share of the budget the inertial parameters may spend before the program's values get the
# rest: all of it saves the most in every part, but a value often buys more operations per N·m
PARAMETER_SHARES = (1.0, 0.5, 0.25, 0.0)
AXIAL = (4, 6, 9)  # I_xx, I_yy, I_zz among the dynamic parameters: the inertia about x, y or z
ROUNDING_SHARE = 0.1  # of the target kept for rounding (the float rounding bound must fit in it)
MASS_SHARE = 0.01  # of a tight eigenvalue bound of the exact M that pruning may take from the parts' M (a row's bound)
BALL_PARTS = ("torque", "gravity", "coriolis")  # parts whose programs are RNEA (rounding.part_flags)


def program_for(robot: Robot, chosen: Frames, parameters: np.ndarray, held: dict[int, float],
                payload=None) -> Program:
    """The straight-line program of RNEA in these frames with these parameters, subexpressions
    shared; with `payload` (a PayloadSpec), the load's 10 numbers are inputs too. Made once per
    robot and arguments (model/memo.py): the targets of a sweep, the attempts of one build and the
    candidates of `auto` ask for the same exact programs again."""
    import casadi as ca

    def make():
        x, tau = rnea_expression(robot, chosen, parameters, held, payload=payload)
        return from_casadi(ca.Function("rnea", [x], [ca.cse(tau)]))

    if payload is not None and payload is not robot.payload:  # a load the robot does not carry: not memoised
        return make()
    return once(robot, ("rnea program", _key(chosen, parameters, held), payload is None), make)


def _key(chosen: Frames, parameters: np.ndarray, held: dict[int, float]) -> tuple:
    """What a program of these frames, parameters and held joints is made from, as a memo key."""
    return (chosen.convention, np.asarray(parameters, dtype=float).tobytes(), tuple(sorted(held.items())))


def program_with_vectors(robot: Robot, chosen: Frames, parameters: np.ndarray,
                         held: dict[int, float]) -> tuple[Program, Vectors]:
    """program_for's program (no payload) and what RNEA's vectors tell about its values
    (pruning.values.Vectors): the expression is built once more with every vector as an output."""
    import casadi as ca

    def make():
        records: list = []
        x, tau = rnea_expression(robot, chosen, parameters, held, vectors=records)
        components = [c for _, _, vector in records for c in vector]
        everything = ca.vertcat(tau, *[ca.SX(c) if isinstance(c, float) else c for c in components])
        program = from_casadi(ca.Function("rnea", [x], [ca.cse(everything)]))
        norms, gradients = vector_bounds(robot, chosen, parameters)
        return with_vectors(program, records, norms, gradients, robot.dof,
                            tuple(link.parent for link in chosen.links))

    return once(robot, ("rnea program with vectors", _key(chosen, parameters, held)), make)


def part_programs(robot: Robot, chosen: Frames, parameters: np.ndarray, held: dict[int, float],
                  payload=None) -> dict[str, Program]:
    """Each primitive part of the model (forms/parts.py) but the torque as its own straight-line
    program over the same 4n inputs: gravity is RNEA at rest; the mass matrix the composite-rigid-
    body algorithm (symbolic.crba_expression), its upper triangle row by row (i <= j); the Coriolis
    vector RNEA without gravity or acceleration; the Christoffel matrix half the Jacobian of that
    vector in qd, n x n row by row (c is quadratic in qd: dc/dqd = 2 C). Constants fold as each
    expression is built, so a part computes only what it needs."""
    import casadi as ca

    n = robot.dof

    def program(name: str, x, out) -> Program:
        return from_casadi(ca.Function(name, [x], [ca.cse(ca.densify(out))]))

    x, g = rnea_expression(robot, chosen, parameters, held, velocity=False, acceleration=False, payload=payload)
    out = {"gravity": program("gravity", x, g)}
    x, upper = crba_expression(robot, chosen, parameters, held, payload=payload)
    out["mass_matrix"] = program("mass_matrix", x, upper)
    x, c = rnea_expression(robot, chosen, parameters, held, acceleration=False, gravity=False, payload=payload)
    out["coriolis"] = program("coriolis", x, c)
    jac = ca.jacobian(c, x[2 * n : 3 * n])
    out["coriolis_matrix"] = program("coriolis_matrix", x, ca.vertcat(*[0.5 * jac[i, j] for i in range(n)
                                                                        for j in range(n)]))
    return out


def part_rounding(robot, programs: dict[str, Program], chosen: Frames, parameters: np.ndarray,
                  held: dict[int, float], payload=None) -> dict[str, dict[str, np.ndarray]]:
    """Part -> real -> (n,) derived rounding bound of the part's program (the flat running error
    bound, plus the model's own error: rounding.model_error), in the part's per-row measure; with
    a `payload` (PayloadSpec) over its whole box (the load's numbers exact as given). For the parts
    that are RNEA (BALL_PARTS: torque, gravity, Coriolis vector) the smaller of that and
    rounding.py's vector-norm bound (in which a load's force carries the box's norms): on a long
    branch the flat bound compounds worst cases through every rotation."""
    bounds, angle = input_box(robot, chosen.offsets, payload)
    out = {}
    for part, prog in programs.items():
        out[part] = {}
        model = model_error(robot, chosen, parameters, held, part, payload)
        for real, unit in UNIT_ROUNDOFF.items():
            errors = input_errors(robot, chosen.offsets, real, len(angle))
            flat = rounding_bound(prog, bounds, errors, unit, constants_rounded=real == "float")
            out[part][real] = row_measure(part, robot.dof, flat) + model
            if part in BALL_PARTS:
                norms = vector_rounding_bound(robot, chosen, parameters, held, unit, real == "float",
                                              errors[0 : 2 * robot.dof : 2], payload, **part_flags(robot, part)[0])
                out[part][real] = np.minimum(out[part][real], norms)
    return out


def input_errors(robot, offsets: np.ndarray, real: str, size: int) -> np.ndarray:
    """(size,) bound of each program input's error as the header of `real` computes it [1]: cos and
    sin of q + offset are off by the rounding of the sum and the sincos's own error (sincos_error); a
    periodic joint's q is wrapped first (forms/wrap.py), so its |q| is at most wrap.angle_size and
    its angle off by the wrap's error besides. Other inputs are exact (0)."""
    from ..wrap import angle_size, wrap_of

    _, angle = input_box(robot, offsets)
    errors = np.zeros(size)
    errors[: len(angle)] = np.where(angle > 0, sincos_error(real, angle), 0.0)
    for i, joint in enumerate(robot.joints):
        if joint.periodic and joint.type != "prismatic":
            size_i = angle_size(joint, real) + abs(float(offsets[i]))
            errors[2 * i : 2 * i + 2] = sincos_error(real, size_i) + wrap_of(real).error
    return errors


def rounding_errors(robot, chosen: Frames, parameters: np.ndarray, held: dict[int, float]) -> dict[str, np.ndarray]:
    """Per real type, the derived rounding bound (n,) of program_for's program as the header
    evaluates it: the smaller of the flat program's running error bound (plus the model's own
    error, rounding.model_error) and rounding.py's vector-norm bound, the inputs off by
    input_errors. Made once per robot and arguments, as the program is."""
    def make():
        flat = flat_rounding(robot, program_for(robot, chosen, parameters, held), chosen, parameters, held)
        _, angle = input_box(robot, chosen.offsets)
        out = {}
        for real, unit in UNIT_ROUNDOFF.items():
            errors = input_errors(robot, chosen.offsets, real, len(angle))
            norms = vector_rounding_bound(robot, chosen, parameters, held, unit, real == "float",
                                          errors[0 : 2 * robot.dof : 2])
            out[real] = np.minimum(flat[real], norms)
        return out

    return once(robot, ("rounding", _key(chosen, parameters, held)), make)


def loaded_rounding(robot, programs: dict[str, Program], chosen: Frames, parameters: np.ndarray,
                    held: dict[int, float]) -> dict[str, dict[str, np.ndarray]]:
    """Part -> real -> (n,) derived rounding bound of the loaded programs over the payload box
    (part_rounding's), plus what squaring the load's axes changes (squaring_error)."""
    if not programs:
        return {}
    out = part_rounding(robot, programs, chosen, parameters, held, robot.payload)
    squared = squaring_error(robot, chosen)
    for part in out:
        for real in out[part]:
            out[part][real] = out[part][real] + squared[part]
    return out


def squaring_error(robot, chosen: Frames) -> dict[str, np.ndarray]:
    """Part -> (n,) derived bound of what computing the load in LINK's squared axes (model.payload.square)
    changes over the box: the parameters' change (squaring_bounds), written in the chosen frame of
    the body it rides on (|A| |d pi|), times each parameter's sensitivity (pruning/parameters.py)."""
    from ...model.payload import squaring_bounds

    spec = robot.payload
    change = np.abs(express_map(*chosen.joint_frames[spec.joint])) @ squaring_bounds(robot, spec)  # chosen frame
    weights = {"torque": parameter_weights(robot, chosen.links), **part_weights(robot, chosen.links)}
    return {part: change @ w[spec.joint] for part, w in weights.items()}


def prune_program(robot: Robot, chosen: Frames, regrouped: np.ndarray, held: dict[int, float], target: np.ndarray,
                  reserve: np.ndarray, cost: np.ndarray,
                  values: bool = True) -> tuple[Program, np.ndarray, int, dict[str, np.ndarray]]:
    """(program, value cost (n,), values replaced, rounding per real type): the torque program of
    these parameters with values replaced by constants (pruning/values.py) within what the target leaves
    after the parameters' cost and the rounding reserve. With nothing replaced it is program_for's
    program, with its own bounds (rounding_errors).

    A program with values replaced is no longer the one rounding.py's vector-norm bound follows:
    an output it changed has the flat running error bound of the changed program (a constant
    carries no more error than the value it replaces, and no magnitude grows, so the budget
    reserves the unchanged program's flat bound), one it left the same operations (program.shapes)
    keeps program_for's. The flat bound compounds worst cases through every rotation of a long
    branch (on tiago's arm joints, in float, 64 to 2.2e3 N·m where the vector-norm one is 2e-3
    to 1.1e-2), so the outputs whose flat bound leaves no budget are kept: no value they read is
    replaced."""
    exact = rounding_errors(robot, chosen, regrouped, held)

    def unchanged():
        return program_for(robot, chosen, regrouped, held), np.zeros(robot.dof), 0, exact

    if not values or not np.any(target - reserve - cost > 0):  # --max-error 0, or nothing left after the parameters
        return unchanged()
    program, vectors = program_with_vectors(robot, chosen, regrouped, held)
    flat = flat_rounding(robot, program, chosen, regrouped, held)["float"]
    budget = np.maximum(target - np.maximum(reserve, flat) - cost, 0.0)
    if not np.any(budget > 0):
        return unchanged()
    lo, hi = input_intervals(robot, chosen.offsets)
    shorter, spent, replaced = prune_values(program, lo, hi, budget, robot.dof, vectors, keep=budget <= 0)
    if replaced == 0:
        return unchanged()
    return shorter, spent, replaced, changed_rounding(robot, shorter, chosen, regrouped, held, exact)


def changed_rounding(robot, shorter: Program, chosen: Frames, parameters: np.ndarray, held: dict[int, float],
                     exact: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per real type, the rounding bound (n,) of `shorter`, program_for's program with values
    replaced: its flat running error bound, and for an output that is still program_for's
    operations (program.shapes) the smaller of that and program_for's own bound `exact`."""
    table: dict = {}
    same = np.array(shapes(program_for(robot, chosen, parameters, held), table)) == np.array(shapes(shorter, table))
    flat = flat_rounding(robot, shorter, chosen, parameters, held)
    return {real: np.where(same, np.minimum(flat[real], exact[real]), flat[real]) for real in flat}


def flat_rounding(robot, program: Program, chosen: Frames, parameters: np.ndarray,
                  held: dict[int, float]) -> dict[str, np.ndarray]:
    """Per real type, the flat running error bound (n,) of `program` over the state bounds, plus
    the model's own error (rounding.model_error)."""
    bounds, angle = input_box(robot, chosen.offsets)
    model = model_error(robot, chosen, parameters, held)
    out = {}
    for real, unit in UNIT_ROUNDOFF.items():
        errors = input_errors(robot, chosen.offsets, real, len(angle))
        out[real] = rounding_bound(program, bounds, errors, unit, constants_rounded=real == "float") + model
    return out


def positive_definite(parameters: np.ndarray) -> bool:
    """Is the spatial inertia of these 10 dynamic parameters positive definite?"""
    import pinocchio as pin

    matrix = np.asarray(pin.Inertia.FromDynamicParameters(np.asarray(parameters, dtype=float)).matrix())
    return bool(np.linalg.eigvalsh(0.5 * (matrix + matrix.T)).min() > 0.0)


def prune_parameters(parameters: np.ndarray, weights: np.ndarray, budget: np.ndarray,
                     links, mass: tuple[np.ndarray, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(kept parameters, cost (n,)): zero the parameters whose bound fits the budget, cheapest
    first, never making a body's spatial inertia indefinite, and never dropping a body's mass
    or its inertia about its own joint axis (the joint's own term of the mass matrix). With `mass`
    (M's weights (n, 10, n), part_weights' "mass_matrix", and a bound [kg·m² or kg]), no row of the
    mass matrix's pruning bound (sum_j |dM_ij|) goes over that bound either: the form's mass matrix
    stays within it of the exact one, so its eigenvalue bound stays positive (floor.robot_floor)."""
    out = parameters.copy()
    axial = {body: AXIAL[int(np.argmax(np.abs(link.axis)))] for body, link in enumerate(links)}
    cost_each = np.abs(parameters)[:, :, None] * weights  # (n, 10, n)
    mass_each = None if mass is None else np.abs(parameters)[:, :, None] * mass[0]
    spent = np.zeros(budget.shape)
    mass_spent = np.zeros(budget.shape)
    safe = np.where(budget > 0, budget, np.inf)
    for flat in cheapest_first((cost_each / safe).max(axis=2)):
        body, k = divmod(int(flat), PARAMETERS_PER_BODY)
        if out[body, k] == 0.0 or k in (0, axial[body]) or np.any(spent + cost_each[body, k] > budget):
            continue
        if mass_each is not None and np.any(mass_spent + mass_each[body, k] > mass[1]):
            continue
        trial = out[body].copy()
        trial[k] = 0.0
        if positive_definite(parameters[body]) and not positive_definite(trial):
            continue
        out[body] = trial
        spent = spent + cost_each[body, k]
        if mass_each is not None:
            mass_spent = mass_spent + mass_each[body, k]
    return out, spent


def _parts_parameters(robot: Robot, dyn, chosen: Frames, kept: np.ndarray, weights: np.ndarray,
                      mass_weights: np.ndarray, budget: np.ndarray) -> np.ndarray:
    """The parameters the parts (M, g, c and what derives from them: M^-1, the forward dynamics) are
    computed from: the torque's `kept`, unless a tight bound of the exact M's least eigenvalue
    (floor.robot_floor) is there and `kept` takes more than MASS_SHARE of it from a row of M; then
    pruned again (the torque's `weights`) within the torque's `budget` and that share, so that the parts' M is proven positive
    definite whatever the torque's own pruning took (the torque keeps its fewest operations)."""
    floor, tight = robot_floor(robot, dyn)
    if not tight or floor is None:
        return kept
    bound = MASS_SHARE * floor
    if np.einsum("jk,jki->i", np.abs(chosen.parameters - kept), mass_weights).max(initial=0.0) <= bound:
        return kept
    found, _ = prune_parameters(chosen.parameters, weights, budget, chosen.links, (mass_weights, bound))
    return found


def _fewest(robot: Robot, found: list, held: dict[int, float], target: np.ndarray) -> tuple:
    """The candidate (size, frames, kept, program, ...) with the fewest torque operations; of those,
    the fewest in the other parts (what pruning the parameters buys them); then the least budget
    spent. Returned with its parts' programs."""
    fewest = min(c[0] for c in found)
    ranked = []
    for c in (c for c in found if c[0] == fewest):
        chosen, kept, cost, spent = c[1], c[2], c[5], c[7]
        parts = part_programs(robot, chosen, regroup(chosen.links, kept, robot.gravity), held)
        share = float(np.max(np.divide(cost + spent, target, out=np.zeros_like(target), where=target > 0)))
        ranked.append((sum(p.size for p in parts.values()), share, len(ranked), c + (parts,)))
    return min(ranked)[-1]


def compile_computation(robot: Robot, max_error: Target = EXACT, samples: int = 2000, seed: int = 0) -> Computation:
    """RNEA for `robot` as a pruned straight-line program within `max_error` per joint (0: exact): in
    Pinocchio's frames and in Denavit-Hartenberg ones, the parameters given each of PARAMETER_SHARES
    of the budget and the program's values the rest, keeping the one with the fewest operations.

    Every bound is derived, and the build checks it against rnea (verify.py). Should that check
    refute one, the form is built again with no value replaced, then with nothing pruned, and
    `form.notes` says so: a user's arm gets a sound form, and the internal error is left for
    what neither can fix.

    Compiled once a process per robot content and arguments (model/memo.py's `form`): a copy is
    returned."""
    return form_once(robot, ("computed", max_error, samples, seed),
                     lambda: _attempts(robot, max_error, samples, seed))


def _attempts(robot: Robot, max_error: Target, samples: int, seed: int) -> Computation:
    """compile_computation's attempts: with values replaced and parameters pruned, then without."""
    attempts = ((True, True), (False, True), (False, False))  # (values replaced, parameters pruned)
    for k, (values, parameters) in enumerate(attempts):
        try:
            with stage(f"{robot.name}: computed form", len(CONVENTIONS) * len(PARAMETER_SHARES)):
                form = _compile(robot, max_error, samples, seed, values, parameters)
        except RefutedBound as error:  # IndefiniteAtSample among them
            if k == len(attempts) - 1:
                raise
            refuted = error
            continue
        if k:
            what = "with no value of the program replaced" if parameters else "with nothing pruned"
            why = (f"the build's check against rnea refuted a pruning bound ({refuted.detail})"
                   if isinstance(refuted, RefutedBound) else str(refuted))
            form.notes = [f"{why}; built {what} instead: {form.program.size:,} operations"]
        return form
    raise AssertionError("unreachable")


def _compile(robot: Robot, max_error: Target, samples: int, seed: int, values: bool, parameters: bool) -> Computation:
    """compile_computation's one attempt: with or without values replaced and parameters pruned."""
    step = reduce_robot(robot, max_error, drop_share=None)  # target 0: exact, nothing pruned
    dyn, target, reference = step.dyn, step.target, step.reference
    held = {d.joint: float(reference[d.joint]) for d in step.dropped}
    found, reserves = [], {}  # convention -> (its rounding reserve, its parameter weights)
    for convention in CONVENTIONS:
        chosen = frames(robot, convention)
        gravity = robot.gravity
        regrouped = regroup(chosen.links, chosen.parameters, gravity)
        reserve = np.maximum(ROUNDING_SHARE * target, rounding_errors(robot, chosen, regrouped, held)["float"])
        if robot.payload is not None:  # the loaded torque's float rounding, over the payload box, must fit too
            loaded = {"torque": program_for(robot, chosen, regrouped, held, robot.payload)}
            reserve = np.maximum(reserve, loaded_rounding(robot, loaded, chosen, regrouped, held)["torque"]["float"])
        weights = parameter_weights(robot, chosen.links)
        reserves[convention] = reserve, weights
        tried = set()
        for share in PARAMETER_SHARES if np.any(target > reserve) and parameters and values else (1.0,):
            kept, cost = prune_parameters(chosen.parameters, weights,
                                          share * np.maximum(target - reserve, 0.0) * parameters, chosen.links)
            if kept.tobytes() in tried:  # the same parameters as a larger share kept: the same program
                continue
            tried.add(kept.tobytes())
            regrouped = regroup(chosen.links, kept, gravity)
            program, spent, replaced, rounding = prune_program(robot, chosen, regrouped, held, target, reserve, cost,
                                                               values)
            loaded_torque = None if robot.payload is None else program_for(robot, chosen, regrouped, held,
                                                                           robot.payload)
            size = program.size + (0 if loaded_torque is None else loaded_torque.size)
            found.append((size, chosen, kept, program, loaded_torque, cost, rounding, spent, replaced))
            say_done(len(found), len(CONVENTIONS) * len(PARAMETER_SHARES))
    _, chosen, kept, program, loaded_torque, cost, rounding, spent, replaced, parts = _fewest(robot, found, held, target)
    regrouped = regroup(chosen.links, kept, robot.gravity)
    # the loaded programs take robot.payload's 10 numbers as inputs after the state
    loaded = {} if loaded_torque is None else {"torque": loaded_torque,
                                               **part_programs(robot, chosen, regrouped, held, robot.payload)}
    sensitivity = part_weights(robot, chosen.links)
    reserve, weights = reserves[chosen.convention]
    parts_kept = _parts_parameters(robot, dyn, chosen, kept, weights, sensitivity["mass_matrix"],
                                   np.maximum(target - reserve, 0.0) * parameters)
    parts_regrouped = regrouped
    if parts_kept is not kept:
        parts_regrouped = regroup(chosen.links, parts_kept, robot.gravity)
        parts = part_programs(robot, chosen, parts_regrouped, held)
    removed = np.abs(chosen.parameters - parts_kept)  # (n, 10) what pruning took away from the parts
    part_pruning = {part: np.einsum("jk,jki->i", removed, w) for part, w in sensitivity.items()}
    form = Computation(
        provenance=Provenance.of(robot), program=program,
        frames=chosen.convention, offsets=chosen.offsets,
        inertial=kept, pruned=(kept == 0.0) & (chosen.parameters != 0.0), pruning_cost=cost,
        value_cost=spent, values_replaced=replaced,
        rounding=rounding,
        parts=parts, part_pruning=part_pruning,
        part_rounding=part_rounding(robot, parts, chosen, parts_regrouped, held),
        dropped=step.dropped,
        reference=reference, tolerance=target, tolerance_spec=str(max_error),
        payload=robot.payload, loaded=loaded,
        loaded_rounding=loaded_rounding(robot, loaded, chosen, regrouped, held),
    )
    form.eigenvalue_floor, tight = robot_floor(robot, dyn) if form.parts else (None, False)
    smallest = form.mass_matrix_eigenvalue_bound("double")
    if tight and smallest is not None and smallest <= 0:  # the derived promise fails: pruning less repairs it, or refused
        text = (f"the computed form's mass matrix is not proven positive definite: its derived smallest eigenvalue "
                f"bound is {smallest:.3g} kg·m² (the exact M's {form.eigenvalue_floor:.3g} less its mass-matrix row "
                "bound)")
        if not (values or parameters):
            raise IndefiniteMassMatrix(text + " with nothing pruned")
        raise IndefiniteAtSample(text, smallest)
    with stage(f"{robot.name}: computed form checked against rnea"):
        form.measured = check_against_rnea(form, dyn, robot, form.certified_error("double"),
                                           {"samples": seed, "held_out": seed + 1}, samples, what="computed form")
        for real in ("double", "float"):
            check_parts(form, dyn, robot, 200, seed + 2, real, what="computed form")
            if loaded:
                form.measured[f"loaded_{real}"] = check_loaded(form, robot, 8, 60, seed + 3, real,
                                                               what="computed form")
    return form

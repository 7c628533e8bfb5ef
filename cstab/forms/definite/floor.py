"""The exact mass matrix's smallest-eigenvalue bound a build takes [kg·m² or kg], once per robot.

The largest of what search.py, articulated.py and pivots.py derive: the branch
and bound over the exact expansion (search.exact_floor) where M depends on at most SEARCHED_JOINTS
joints, the articulated-body recursion's bound of a serial chain of revolute joints
(articulated.articulated_floor, no search: under a second), the tip-first pivots' proof
(pivots.pivot_search) where PIVOT_SECONDS allows it, and a serial chain's bound from its link
inertias (search.chain_floor), with whether it is tight (a converged search's, or a recursion's or
pivots' bound of at least TIGHT_SHARE of the least eigenvalue seen): only then is a form whose own
bound it leaves not positive repaired or refused.
"""

from __future__ import annotations

from ...model.memo import model_key
from ...reduce.stages import stage
from .articulated import articulated_floor
from .pivots import pivot_search
from .search import chain_floor, exact_floor

_FOUND: dict[tuple, tuple[float | None, bool]] = {}  # a build compiles several forms of one robot: its search runs once
SEARCHED_JOINTS = 4  # the search runs on at most this many joints M depends on (see robot_floor)
TIGHT_SHARE = 0.5  # a pivots' bound at least this share of the least eigenvalue seen is tight
# the pivots' search in a build [s] where M depends on more than SEARCHED_JOINTS joints: 0 leaves it out, for on
# 2 shared cores no listed arm's proof ends within seconds (UR5: share 0.8 after some 90,000 cells, about a minute)
PIVOT_SECONDS = 0.0


def robot_floor(robot, dyn) -> tuple[float | None, bool]:
    """(bound, tight): the derived lower bound of lambda_min of `robot`'s exact M over its ranges
    [kg·m² or kg], the largest of the search's (exact_floor), the recursion's (articulated_floor),
    the pivots' (pivot_search) and the chain's (chain_floor), None where none is positive; tight
    where the search's converged (within TIGHTNESS of the smallest eigenvalue it computed) or the
    recursion's proved at least TIGHT_SHARE of the least eigenvalue it saw, so that a form's bound it
    leaves not positive says the form's own error is as large as lambda_min, not that the bound is
    loose: only then is a form repaired or refused.

    Where M depends on more than SEARCHED_JOINTS joints the pivots' proof (pivot_search) runs too
    when PIVOT_SECONDS > 0, tight where it proved at least TIGHT_SHARE of the least eigenvalue seen.

    The search is left out where M depends on more than SEARCHED_JOINTS joints: on UR5 (5) a cell at
    the minimiser needs half-widths near 0.1 rad before its bound is positive (0.01580 kg·m² there of
    lambda_min's 0.015825; -0.21 at 0.3 rad, the pan entry's second-order remainder alone 0.43), some
    10^6 to 10^7 cells over its five full turns: 3 s of search end at -2.12 kg·m² (8,191 cells), 20 s
    at -0.376 (57,855; the first-order certificate alone, -0.57 after 60,415 cells in 3 s). The
    chain's bound, instant and positive but far looser, is the one such a robot has."""
    if robot.payload is not None:  # its point forms' mass matrices are semi-definite: the loaded one is not bounded here
        return None, False
    # the joints' kinds and axes too (model_key): two robots of the same bodies and placements whose joints turn
    # about other axes have other mass matrices
    key = (model_key(robot.model), repr(robot.joints))
    if key not in _FOUND:
        with stage(f"{robot.name}: the mass matrix's smallest eigenvalue bound"):
            _FOUND[key] = _found(robot, dyn)
    return _FOUND[key]


def _found(robot, dyn) -> tuple[float | None, bool]:
    """robot_floor's (bound, tight), computed."""
    from ...reduce.economies import structural_independence

    depends = robot.dof - len(structural_independence(robot))
    searched = exact_floor(robot, dyn) if depends <= SEARCHED_JOINTS else None
    pivoted = pivot_search(robot, dyn, PIVOT_SECONDS) if depends > SEARCHED_JOINTS and PIVOT_SECONDS > 0 else None
    chained = chain_floor(robot)
    recursed = articulated_floor(robot)
    found = [b for b in (None if searched is None else searched.bound, None if pivoted is None else pivoted.bound,
                         None if recursed is None else recursed.bound, chained) if b is not None and b > 0]
    return (max(found) if found else None,
            bool(searched is not None and searched.converged and searched.bound > 0)
            or any(x is not None and x.bound is not None and x.share >= TIGHT_SHARE for x in (pivoted, recursed)))

"""Every form's derived bound, checked against rnea where it was built: a miss is a bug in cstab.

The bound is derived, never sampled (grid/certify.py, computed/sensitivity.py, computed/rounding.py); this check
only makes a wrong derivation fail loudly at build time instead of printing a false number.
The slack is rnea's own rounding, 1e-12 of the largest torque.
"""

from __future__ import annotations

import numpy as np

from ..errors import CstabError
from ..model.sampling import sample_states

SLACK = 1e-12  # relative: rnea's own rounding, and the double evaluation of the form


def check_against_rnea(form, dyn, robot, bound: np.ndarray, sets: dict[str, int], samples: int,
                       mode: str | None = None, what: str = "form") -> dict[str, list[float]]:
    """{set name: max |form - rnea| per joint} over `samples` seeded states per set (name -> seed);
    a joint beyond `bound` [N·m or N] raises an internal error naming it."""
    out = {}
    for name, seed in sets.items():
        q, qd, qdd = sample_states(robot, samples, seed)
        truth = dyn.torque(q, qd, qdd)
        err = np.abs(form.torque(q, qd, qdd, mode) - truth).max(axis=0)
        slack = SLACK * np.abs(truth).max(axis=0) + SLACK
        if np.any(err > bound + slack):
            worst = int(np.argmax(err - bound))
            raise CstabError(f"internal error: the {what} misses {robot.joints[worst].name} by {err[worst]:.3g} on the "
                             f"{name.replace('_', '-')} states, over its bound {bound[worst]:.3g}; please report it")
        out[name] = [float(x) for x in err]
    return out

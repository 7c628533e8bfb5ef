"""The plan's part of `cstab inspect`: terms, basis products, storage mix and errors."""

from __future__ import annotations

from ...files.summary import coefficient_lines, coefficient_summary, storage_line, unit
from ...model.coefficients import MEMO_SECTIONS
from .plan import Plan
from ...units import upward


def summary(plan: Plan) -> dict:
    """What only plans have: terms, products, storage mix, measured errors, the memo's equivalent."""
    out = coefficient_summary(plan, MEMO_SECTIONS, [], 4)  # storage beside the memo's table at its m = 16
    joints_per = [int(plan.alpha[plan.term_alpha[plan.term_coefficient == c]].any(axis=0).sum())
                  for c in sorted(set(plan.term_coefficient.tolist()))]
    out["plan"] = {
        "terms": plan.terms,
        "products": int(len(plan.alpha)),
        "storage": {k: plan.storage.count(k) for k in sorted({s for s in plan.storage if s})},
        "joints_per_coefficient": {str(k): joints_per.count(k) for k in sorted(set(joints_per))},
        "max_error": [float(x) for x in plan.tolerance],
        "measured": plan.measured,
    }
    bound = plan.certified_error()
    return out | ({"certified_error": {"exact": [float(b) for b in bound]}} if bound is not None else {})


def text(plan: Plan, s: dict) -> list[str]:
    pl = s["plan"]
    per = ", ".join(f"{v} on {k}" for k, v in pl["joints_per_coefficient"].items())
    lines = [f"plan     exact trigonometric expansion: {pl['terms']:,} terms over {pl['products']} basis "
             f"products; coefficients depending on k joints: {per}",
             "         values as " + ", ".join(f"{k} ({v} coefficients)" for k, v in pl["storage"].items())]
    lines += coefficient_lines(s) + [storage_line(s)]
    width = max(len(j.name) for j in plan.joints)
    m = pl["measured"]
    lines.append("error    per joint: guaranteed bound | measured max on seeded and held-out states | target:")
    for i, (j, bound, tol) in enumerate(zip(plan.joints, s["error_bound"], s["tolerance"])):
        lines.append(f"  {j.name:<{width}}  {upward(bound)} | {m['samples'][i]:.3g}, {m['held_out'][i]:.3g} | "
                     f"{tol:.3g} {unit(j.type)}")
    return lines

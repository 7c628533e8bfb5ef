"""What the property tests tried, and the worst they found: each check records its robot, target,
method, real type (the form's mode), part, how many states it checked and its worst measured
error against its certified bound [N·m or N, the part's unit], one JSON line in a file of its
process (so that pytest-xdist's workers never share one) under the session's shared base
directory. conftest.py's terminal summary reads them back and prints how many robots and states
were tried and the worst error / bound, with where it occurred. Every figure is a test's own
measurement: nothing here computes an error.
"""

from __future__ import annotations

import functools
import json
import math
import os
from pathlib import Path

import numpy as np

_root: list = []  # () -> the session's shared base directory, set by conftest.pytest_configure


def start(root) -> None:
    """root: () -> Path, called at the first record (so that a session that records none makes no directory)."""
    _root[:] = [functools.cache(root)]


def record(robot: str, target: str, method: str, real: str, part: str, states: int, err, limit, bound=None) -> None:
    """One check: err (states, k) or (k,) its measured errors, limit (k,) or like err what it
    asserted them under (bound and slack), bound the certified bound (limit's shape; limit when
    omitted). Records the entry of the largest err / limit, its index k the joint or coefficient."""
    if not _root:
        return
    err, limit = np.asarray(err, float), np.broadcast_to(np.asarray(limit, float), np.shape(err))
    bound = limit if bound is None else np.broadcast_to(np.asarray(bound, float), np.shape(err))
    ratio = np.where(limit > 0, err / np.where(limit > 0, limit, 1.0), np.where(err > 0, np.inf, 0.0))
    at = np.unravel_index(int(np.argmax(ratio)), ratio.shape) if ratio.size else ()
    line = {"robot": robot, "target": target, "method": method, "real": real, "part": part, "states": int(states),
            "ratio": float(ratio[at]) if ratio.size else 0.0, "error": float(err[at]) if ratio.size else 0.0,
            "bound": float(bound[at]) if ratio.size else 0.0, "index": int(at[-1]) if ratio.size else 0}
    name = f"fuzz-records-{os.environ.get('PYTEST_XDIST_WORKER', 'main')}.jsonl"
    with open(_root[0]() / name, "a") as out:
        out.write(json.dumps(line) + "\n")


def read(root: Path) -> list[dict]:
    return [json.loads(line) for path in sorted(root.glob("fuzz-records-*.jsonl")) for line in path.open()]


def summary(records: list[dict]) -> list[str]:
    """The terminal summary's lines: totals, the worst ratio overall, then the worst of each part, and of
    each method and real type."""
    if not records:
        return []
    robots = {r["robot"] for r in records}
    states = sum(r["states"] for r in records)
    over = sum(r["ratio"] > 1.0 for r in records)
    lines = [(f"{len(robots)} robots, {len(records)} checks (robot x target x method x real type x part), "
              f"{states:,} states checked in all; {over} check{'s' * (over != 1)} over its limit"),
             ("ratio = measured error / limit, the limit = the certified bound + the slack of the reference's own "
              "rounding; ratio and bound rounded up")]

    def where(r: dict) -> str:
        return (f"{up(r['ratio'])} (measured error {r['error']:.4g}, certified bound {up(r['bound'])}) on "
                f"{r['robot']} at {r['target']}, {r['method']}, {r['real']}, {r['part']}[{r['index']}]")

    lines.append("worst ratio: " + where(max(records, key=lambda r: r["ratio"])))
    for label, key in (("part", lambda r: r["part"]), ("method, real type", lambda r: f"{r['method']}, {r['real']}")):
        lines.append(f"worst by {label}:")
        for value in sorted({key(r) for r in records}):
            mine = [r for r in records if key(r) == value]
            lines.append(f"  {value} ({len(mine)} checks): " + where(max(mine, key=lambda r: r["ratio"])))
    return lines


def up(x: float, digits: int = 4) -> str:
    """x in `digits` significant digits, rounded up (a bound, or a ratio to a bound, never printed below itself)."""
    if not np.isfinite(x) or x <= 0:
        return f"{x:.{digits}g}"
    scale = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    units = math.ceil(x / scale * (1 - 1e-15))  # the quotient's own rounding may push an exact x a unit up
    text = f"{units * scale:.{digits}g}"
    return text if float(text) >= x else f"{(units + 1) * scale:.{digits}g}"

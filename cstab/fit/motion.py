"""Recorded motion: a robot's log of t, q, qd, tau (and maybe qdd), read, checked and filtered.

The CSV (schemas/csv.md) has columns `t`, `q1..qn`, `qd1..qdn`, `tau1..taun`, and optionally
`qdd1..qddn` [s, rad or m, rad/s or m/s, N·m or N, rad/s² or m/s²], named by an optional
header row (without one: t, q, qd[, qdd], tau in that order); lines that start with `#` are
comments. Without qdd columns the accelerations are estimated by a
Savitzky-Golay derivative of qd (a zero-phase local quadratic fit), and q, qd and tau are
smoothed by the same filter so that every signal has the same delay: none.

`excitation.py` makes the motion to record, and such a log from a robot whose parameters are known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataError, quantity_of
from ..files.columns import names, read_rows
from ..model.robots import Robot

DEFAULT_WINDOW = 0.05  # [s] of the Savitzky-Golay filter
JITTER = 0.25  # largest |dt - median dt| / median dt before the log is resampled to a uniform rate
GAP = 20.0  # a step this many times the median is a gap in the recording, not jitter


@dataclass(frozen=True)
class Log:
    """A robot's recorded motion, filtered as `filtering` says."""

    t: np.ndarray  # (N,) [s]
    q: np.ndarray  # (N, n) [rad or m]
    qd: np.ndarray  # (N, n) [rad/s or m/s]
    qdd: np.ndarray  # (N, n) [rad/s² or m/s²]
    tau: np.ndarray  # (N, n) measured torques [N·m or N]
    source: str  # the file it came from
    filtering: str  # how qdd was found (measured, or the filter)

    def __len__(self) -> int:
        return len(self.t)

    def split(self, holdout: float) -> tuple["Log", "Log"]:
        """(first 1 - holdout, last holdout) in time: training and held-out data."""
        cut = int(round(len(self) * (1.0 - holdout)))
        return self.part(slice(0, cut)), self.part(slice(cut, len(self)))

    def part(self, rows: slice) -> "Log":
        return Log(self.t[rows], self.q[rows], self.qd[rows], self.qdd[rows], self.tau[rows], self.source,
                   self.filtering)


def columns(n: int, accelerations: bool) -> list[str]:
    """A log's column names in their headerless order: t, q, qd[, qdd], tau."""
    return ["t", *names("q", n), *names("qd", n), *(names("qdd", n) if accelerations else []), *names("tau", n)]


def read_log(path: Path, robot: Robot, window: float = DEFAULT_WINDOW) -> Log:
    """The log at `path` for `robot`, checked; one-line DataErrors name what is wrong and where."""
    path = Path(path)
    n = robot.dof
    layout = (f": t, q1..q{n}, qd1..qd{n}, tau1..tau{n}, or t, q, qd, qdd1..qdd{n}, tau without a header, "
              f"for the {n} joints of {robot.name}")
    rows = read_rows(path, "--data", (1 + 3 * n, 1 + 4 * n), layout)
    if rows.header is None:  # by position: t, q, qd[, qdd], tau
        header = columns(n, accelerations=rows.data.shape[1] == 1 + 4 * n)
    else:
        header = rows.header
        missing = [c for c in columns(n, accelerations=False) if c not in header]
        if missing:
            raise DataError(f" {path}: missing column{'s' if len(missing) > 1 else ''} {', '.join(missing)} "
                            f"(a header row names t, q1..q{n}, qd1..qd{n}, tau1..tau{n} and optionally "
                            f"qdd1..qdd{n} for the {n} joints of {robot.name})", "data")
    data = rows.data
    col = {name: data[:, header.index(name)] for name in header}
    t = col["t"]
    if len(t) < 3:
        raise DataError(f" {path}: {len(t)} rows; a fit needs many more", "data")
    step = np.diff(t)
    if np.any(step <= 0):
        k = int(np.argmax(step <= 0))
        raise DataError(f"{path}:{rows.lines[k + 1]}: time {t[k + 1]:g} s does not increase (previous row {t[k]:g} s); "
                        "sort the log by time and drop repeated rows")
    stack = lambda prefix: np.stack([col[f"{prefix}{i}"] for i in range(1, n + 1)], axis=1)  # noqa: E731
    q, qd, tau = stack("q"), stack("qd"), stack("tau")
    check_units(path, robot, q, qd)
    if all(f"qdd{i}" in col for i in range(1, n + 1)):
        return Log(t, q, qd, stack("qdd"), tau, str(path), "qdd as recorded (no filtering)")
    median = float(np.median(step))
    if step.max() > GAP * median:
        k = int(np.argmax(step))
        raise DataError(f"{path}:{rows.lines[k + 1]}: a gap of {step[k]:.3g} s in the recording ({step[k] / median:.0f}x the "
                        f"median step); fit the parts on either side separately, or give qdd1..qdd{n} columns")
    resampled = ""
    if np.max(np.abs(step - median)) > JITTER * median:  # jitter: linear interpolation onto a uniform clock
        uniform = t[0] + median * np.arange(int((t[-1] - t[0]) / median) + 1)
        q, qd, tau = (np.stack([np.interp(uniform, t, x[:, i]) for i in range(n)], axis=1) for x in (q, qd, tau))
        t = uniform
        resampled = f"resampled linearly to a uniform {median:.3g} s (steps varied {step.min():.3g}-{step.max():.3g} s); "
    width = _window(window, median, len(t))
    smooth = lambda x: savitzky_golay(x, width, 0, median)  # noqa: E731
    qdd = savitzky_golay(qd, width, 1, median)
    how = (f"{resampled}qdd by a Savitzky-Golay derivative of qd (quadratic, {width} samples = {width * median:.3g} s); "
           "q, qd and tau smoothed by the same zero-phase filter")
    return Log(t, smooth(q), smooth(qd), qdd, smooth(tau), str(path), how)


def _window(seconds: float, dt: float, rows: int) -> int:
    width = max(5, int(round(seconds / dt)) | 1)
    if width > rows:
        raise DataError(f"the log has {rows} rows, fewer than the filter's {width}; record longer or give qdd columns")
    return width


def check_units(path: Path, robot: Robot, q: np.ndarray, qd: np.ndarray, option: str = "--data") -> None:
    """Refuse positions or velocities that read as degrees: a revolute joint outside its range
    (by 0.2 rad) whose values in radians would fit, or velocities 57x the joint's limit."""
    for i, j in enumerate(robot.joints):
        if j.type == "prismatic":
            continue
        low, high = float(q[:, i].min()), float(q[:, i].max())
        outside = low < j.lower - 0.2 or high > j.upper + 0.2
        if outside and not j.periodic:
            scaled = (math.radians(low), math.radians(high))
            hint = ("; the values look like degrees: give radians" if j.lower - 0.2 <= scaled[0] and scaled[1] <= j.upper + 0.2
                    else "; check the joint order and units")
            raise DataError(f" {path}: q{i + 1} ({j.name}) spans [{low:.4g}, {high:.4g}] beyond its range "
                            f"[{j.lower:.4g}, {j.upper:.4g}] rad{hint}", quantity_of(option))
        if j.periodic and high - low > 4 * math.pi * 10:
            raise DataError(f" {path}: q{i + 1} ({j.name}) spans {high - low:.4g}: the values look like "
                            "degrees; give radians", quantity_of(option))
        fastest = float(np.abs(qd[:, i]).max())
        if j.velocity and fastest > 20 * j.velocity:
            raise DataError(f" {path}: qd{i + 1} ({j.name}) reaches {fastest:.4g}, {fastest / j.velocity:.0f}x "
                            f"its limit {j.velocity:.4g} rad/s; the values look like degrees/s: give rad/s",
                            quantity_of(option))


def savitzky_golay(x: np.ndarray, width: int, deriv: int, dt: float) -> np.ndarray:
    """x (N, ...) smoothed (deriv 0) or differentiated (deriv 1) by a quadratic fit over `width`
    samples centred on each one (the first and last width/2 rows from the end windows)."""
    half = width // 2
    offsets = np.arange(-half, half + 1, dtype=float)
    vander = np.vander(offsets, 3, increasing=True)  # 1, k, k^2
    pinv = np.linalg.pinv(vander)  # (3, width): polynomial coefficients from samples
    x = np.asarray(x, dtype=float)
    flat = x.reshape(len(x), -1)
    out = np.empty_like(flat)
    weights = pinv[deriv] / dt**deriv  # value (a0) or slope (a1) at the centre
    for c in range(flat.shape[1]):
        out[half: len(x) - half, c] = np.convolve(flat[:, c], weights[::-1], mode="valid")
    for rows, centre in ((range(0, half), half), (range(len(x) - half, len(x)), len(x) - half - 1)):
        coef = pinv @ flat[centre - half: centre + half + 1]  # (3, cols)
        for r in rows:
            k = r - centre
            out[r] = (coef[1] + 2 * coef[2] * k) / dt if deriv else coef[0] + coef[1] * k + coef[2] * k * k
    return out.reshape(x.shape)

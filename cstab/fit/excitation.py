"""The motion to record for a fit, and a log of it simulated through a robot's model (`cstab excite`).

An excitation trajectory is a finite Fourier series per joint (Swevers, Ganseman, Tükel, De
Schutter & Van Brussel, 1997): smooth, periodic over its base period, and scaled to stay
within 70% of each joint's range (2 rad about 0 for a periodic joint), velocity limit and
acceleration bound, so it can be played on the real robot. `simulated_log` turns it into a
motion log (schemas/motion-log.md) of a robot whose parameters are known, with torque noise
and friction: what a fit should recover.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..files.columns import csv_text, names
from ..model.friction import Friction
from ..model.robots import Robot
from .motion import columns

SHARE = 0.7  # of each range, velocity limit and acceleration bound the motion may use
MAX_ROWS = 2_000_000


def excitation(robot: Robot, seconds: float, rate: float, seed: int, harmonics: int = 5):
    """(t [s], q [rad or m], qd, qdd): a sum of `harmonics` sinusoids per joint with random
    amplitudes and phases (seeded), within SHARE of each range, velocity limit and acceleration
    bound."""
    if not (seconds > 0 and rate > 0) or seconds * rate > MAX_ROWS:
        raise InputError(f" {seconds:g} at --rate {rate:g}: give positive values with at most "
                         f"{MAX_ROWS:,} rows", "seconds")
    if harmonics < 1:
        raise InputError(f" {harmonics}: must be at least 1", "harmonics")
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, seconds, 1.0 / rate)
    n = robot.dof
    q, qd, qdd = (np.zeros((len(t), n)) for _ in range(3))
    base = 2 * np.pi / min(seconds, 10.0)
    for i, j in enumerate(robot.joints):
        mid, half = (0.0, 2.0) if j.periodic else (0.5 * (j.lower + j.upper), 0.5 * (j.upper - j.lower))
        k = np.arange(1, harmonics + 1)
        a, phase = rng.normal(size=harmonics) / k, rng.uniform(0, 2 * np.pi, harmonics)
        arg = np.outer(t, k * base) + phase
        shape = np.sin(arg) @ a
        amp = SHARE * half / np.abs(shape).max()
        speed = np.abs(np.cos(arg) @ (a * k * base)).max() * amp
        accel = np.abs(np.sin(arg) @ (a * (k * base) ** 2)).max() * amp
        scale = min(1.0, SHARE * j.velocity / speed if j.velocity else 1.0,
                    SHARE * j.acceleration / accel if j.acceleration else 1.0)
        q[:, i] = mid + scale * amp * shape
        qd[:, i] = scale * amp * (np.cos(arg) @ (a * k * base))
        qdd[:, i] = -scale * amp * (np.sin(arg) @ (a * (k * base) ** 2))
    return t, q, qd, qdd


def with_friction(robot: Robot, viscous: float, coulomb: float) -> Robot:
    """`robot` with viscous [N·m·s/rad] and Coulomb [N·m] friction added on every joint."""
    if not (viscous >= 0 and coulomb >= 0):
        raise InputError(f" {viscous:g},{coulomb:g}: viscous and Coulomb friction must be >= 0", "friction")
    base = robot.friction or Friction.zero(robot.dof)
    friction = dataclasses.replace(base, viscous=base.viscous + viscous, coulomb=base.coulomb + coulomb)
    return dataclasses.replace(robot, friction=friction)


def simulated_torques(truth: Robot, q, qd, qdd, noise: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(measured, clean) torques [N·m or N] of `truth` (its friction included) along the motion:
    measured = clean + Gaussian noise of `noise` times each joint's RMS torque."""
    from ..model.dynamics import Dynamics

    if not noise >= 0:
        raise InputError(f" {noise:g}: must be zero or positive (a share of each joint's RMS torque)", "noise")
    clean = Dynamics(truth).torque(q, qd, qdd)
    rng = np.random.default_rng(seed + 1)
    return clean + noise * np.sqrt(np.mean(clean**2, axis=0)) * rng.normal(size=clean.shape), clean


def trajectory_text(robot: Robot, t, q, qd, qdd, seed: int) -> str:
    """The trajectory as CSV (schemas/csv.md): t, q, qd, qdd under a header."""
    n = robot.dof
    return (f"# excitation trajectory of {robot.name} (seed {seed}): {t[-1] + (t[1] - t[0]):g} s at "
            f"{1 / (t[1] - t[0]):g} Hz; t [s], q [rad or m], qd [/s], qdd [/s²]\n"
            + csv_text(["t", *names("q", n), *names("qd", n), *names("qdd", n)], np.hstack([t[:, None], q, qd, qdd])))


def log_text(truth: Robot, t, q, qd, qdd, tau, noise: float, seed: int) -> str:
    """A motion log (schemas/motion-log.md): t, q, qd, qdd, tau under a header."""
    n = truth.dof
    return (f"# simulated log of {truth.name} (seed {seed}): {t[-1] + (t[1] - t[0]):g} s at {1 / (t[1] - t[0]):g} Hz, "
            f"torque noise {noise:g} x RMS; t [s], q [rad or m], qd [/s], qdd [/s²], tau [N·m or N]\n"
            + csv_text(columns(n, accelerations=True), np.hstack([t[:, None], q, qd, qdd, tau])))


def simulated_log(truth: Robot, path: Path, seconds: float = 20.0, rate: float = 500.0, seed: int = 0,
                  noise: float = 0.01, accelerations: bool = True) -> np.ndarray:
    """Write a log of `truth` (a robot whose parameters and friction are known) with Gaussian
    torque noise of `noise` times each joint's RMS torque; returns the noise-free torques (N, n).
    Without `accelerations` the qdd columns are left out (fit then differentiates qd)."""
    t, q, qd, qdd = excitation(truth, seconds, rate, seed)
    tau, clean = simulated_torques(truth, q, qd, qdd, noise, seed)
    n = truth.dof
    header = columns(n, accelerations)
    data = np.hstack([t[:, None], q, qd] + ([qdd] if accelerations else []) + [tau])
    Path(path).write_text(f"# simulated log of {truth.name}: {seconds:g} s at {rate:g} Hz, torque noise {noise:g} x "
                          "RMS\n" + csv_text(header, data))
    return clean

"""Render the results of `cstab simulate` (text, CSV, JSON, plot); closed_loop.py runs the controllers."""

from __future__ import annotations

import csv
import io

import numpy as np

from ...errors import MissingDependency
from .closed_loop import Trajectory


def public(results: dict) -> dict:
    """Results without the time series (the JSON output)."""
    return {k: {key: val for key, val in v.items() if not key.startswith("_")} for k, v in results.items()}


def text(results: dict, robot, setup: dict) -> str:
    lines = [f"{robot.name}: {setup['duration']:.2f} s trajectory ({setup['trajectory']}), control every "
             f"{1000 * setup['dt']:g} ms, omega {setup['omega']:g} rad/s"
             + (f", payload {setup['payload']:g} kg" if setup["payload"] else "")
             + (f", friction {setup['viscous']:g} viscous / {setup['coulomb']:g} Coulomb" if setup["viscous"] or setup["coulomb"] else "")]
    if setup.get("payload_known"):
        lines.append(f"<controller>+load: the same controller, its inverse system knowing the payload ("
                     f"{setup['payload_known']})")
    width = max(len(j) for j in robot.joint_names)
    left = max([12] + [len(name) + 2 for name in results])
    header = (f"{'controller':<{left}}{'joint':<{width + 2}}{'rms error':>14}{'max error':>14}{'peak torque':>16}"
              "  effort")
    lines += [header, "-" * len(header)]
    for name, res in results.items():
        for i, joint in enumerate(robot.joints):
            unit, force = ("m", "N") if joint.type == "prismatic" else ("rad", "N·m")
            flag = status(res, i)
            lines.append(f"{name if i == 0 else '':<{left}}{joint.name:<{width + 2}}{res['rms'][i]:>10.3g} {unit:<3}"
                         f"{res['max'][i]:>10.3g} {unit:<3}{res['peak_torque'][i]:>12.3g} {force:<3}  {flag}")
        if res["diverged"]:
            lines.append(f"{'':<{left}}(diverged)")
    return "\n".join(lines)


def status(res: dict, i: int) -> str:
    """ok, EXCEEDED (the effort limit) or diverged: one word per controller and joint (nan is never ok)."""
    return ("diverged" if not np.isfinite(res["peak_torque"][i]) else
            "EXCEEDED" if res["effort_exceeded"][i] else "ok")


def csv_text(results: dict, robot) -> str:
    """One row per controller and joint under a header row; units in their own columns."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["controller", "joint", "rms_error", "max_error", "error_unit", "peak_torque", "torque_unit",
                "effort_limit", "status"])
    for name, res in results.items():
        for i, joint in enumerate(robot.joints):
            unit, force = ("m", "N") if joint.type == "prismatic" else ("rad", "N·m")
            w.writerow([name, joint.name, res["rms"][i], res["max"][i], unit, res["peak_torque"][i], force,
                        "" if joint.effort is None else joint.effort, status(res, i)])
    return out.getvalue()


STYLES = ("-", "--", ":", "-.")  # a controller's line style: one under another stays visible
WIDTHS = (2.4, 1.6, 1.2, 1.0)


def plot(results: dict, robot, trajectory: Trajectory, path: str) -> None:
    """Tracking error (actual - desired position) against time, one panel per joint, one line per
    controller, each in its own style and width so that equal traces (inverse under exact) show."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise MissingDependency(" needs matplotlib: pip install 'cstab[plot]' (or pip install matplotlib)",
                                "plot") from None
    n = robot.dof
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.8 * n + 1.2), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        unit = "m" if robot.joints[i].type == "prismatic" else "rad"
        for k, (name, res) in enumerate(results.items()):
            ax.plot(trajectory.t, res["_actual"][:, i] - trajectory.q[:, i], STYLES[k % len(STYLES)],
                    lw=WIDTHS[k % len(WIDTHS)], label=name, zorder=10 - k)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(f"{robot.joint_names[i]}\nerror [{unit}]", fontsize=8)
        ax.grid(alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{robot.name}: tracking error (actual - desired) per joint")
    fig.legend(handles, labels, fontsize=8, ncol=len(labels), loc="lower center", frameon=False)
    fig.tight_layout(rect=(0, 0.04, 1, 1))  # room below the panels for the legend: it covers no trace
    fig.savefig(path)
    plt.close(fig)

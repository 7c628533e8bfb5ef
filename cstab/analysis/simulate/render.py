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


def cartesian(results: dict) -> dict:
    """The Cartesian controllers' results (cartesian.py: position and orientation errors, no joint ones)."""
    return {k: v for k, v in results.items() if "position_max" in v}


def text(results: dict, robot, setup: dict) -> str:
    tool = cartesian(results)
    joint = {k: v for k, v in results.items() if k not in tool}
    lines = joint_text(joint, robot, setup) if joint else []
    if tool:
        lines += ([""] if lines else []) + cartesian_text(tool, robot, setup)
    return "\n".join(lines)


def cartesian_text(results: dict, robot, setup: dict) -> list[str]:
    """The tool frame's position [m] and orientation [rad] errors (rms, max) and the peak torques per joint."""
    lines = [(f"{robot.name}: Cartesian impedance on a {setup['cartesian_path']}, control every "
              f"{1000 * setup['dt']:g} ms, omega {setup['omega']:g} rad/s")]
    width = max(len(j) for j in robot.joint_names)
    left = max([17] + [len(name) + 2 for name in results])
    header = (f"{'controller':<{left}}{'position rms':>12}{'max':>13}{'orientation rms':>17}{'max':>12}    "
              f"{'joint':<{width + 2}}{'peak torque':>14}  effort")
    lines += [header, "-" * len(header)]
    for name, res in results.items():
        for i, joint in enumerate(robot.joints):
            force = "N" if joint.type == "prismatic" else "N·m"
            errors = (f"{res['position_rms']:>10.3g} m {res['position_max']:>9.3g} m {res['orientation_rms']:>12.3g} rad"
                      f"{res['orientation_max']:>9.3g} rad" if i == 0 else " " * 54)
            lines.append(f"{name if i == 0 else '':<{left}}{errors}  {joint.name:<{width + 2}}"
                         f"{res['peak_torque'][i]:>10.3g} {force:<3}  {status(res, i)}")
        if res["diverged"]:
            lines.append(f"{'':<{left}}(diverged)")
    return lines


def joint_text(results: dict, robot, setup: dict) -> list[str]:
    """The joint-space controllers' rms and max error and peak torque per joint."""
    lines = [f"{robot.name}: {setup['duration']:.2f} s trajectory ({setup['trajectory']}), control every "
             f"{1000 * setup['dt']:g} ms, omega {setup['omega']:g} rad/s"
             + (f", payload {setup['payload']:g} kg" if setup["payload"] else "")
             + (f", friction {setup['viscous']:g} viscous / {setup['coulomb']:g} Coulomb" if setup["viscous"] or setup["coulomb"] else "")]
    if setup.get("plant"):
        lines.append(f"<controller>@plant: the same controller with {setup['plant']}'s forward dynamics playing the arm "
                     "instead of Pinocchio's aba")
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
        gap = (setup.get("plant_deviation") or {}).get(name)
        if gap is not None:
            lines.append(f"{'':<{left}}max |q - q on aba| over the run: "
                         + ", ".join(f"{j.name} {g:.3g}" for j, g in zip(robot.joints, gap)) + " (measured)")
    return lines


def status(res: dict, i: int) -> str:
    """ok, EXCEEDED (the effort limit) or diverged: one word per controller and joint (nan is never ok)."""
    return ("diverged" if not np.isfinite(res["peak_torque"][i]) else
            "EXCEEDED" if res["effort_exceeded"][i] else "ok")


def csv_text(results: dict, robot) -> str:
    """One row per controller and joint under a header row; units in their own columns. A Cartesian
    controller's: its position and orientation errors (joint "position", "orientation"), then one
    row per joint with its peak torque alone."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["controller", "joint", "rms_error", "max_error", "error_unit", "peak_torque", "torque_unit",
                "effort_limit", "status"])
    for name, res in results.items():
        if name in cartesian(results):  # the tool's errors in two rows, then each joint's peak torque
            w.writerows([[name, "position", res["position_rms"], res["position_max"], "m", "", "", "", ""],
                         [name, "orientation", res["orientation_rms"], res["orientation_max"], "rad", "", "", "", ""]])
            w.writerows([[name, joint.name, "", "", "", res["peak_torque"][i], "N" if joint.type == "prismatic" else "N·m",
                          "" if joint.effort is None else joint.effort, status(res, i)]
                         for i, joint in enumerate(robot.joints)])
            continue
        for i, joint in enumerate(robot.joints):
            unit, force = ("m", "N") if joint.type == "prismatic" else ("rad", "N·m")
            w.writerow([name, joint.name, res["rms"][i], res["max"][i], unit, res["peak_torque"][i], force,
                        "" if joint.effort is None else joint.effort, status(res, i)])
    return out.getvalue()


STYLES = ("-", "--", ":", "-.")  # a controller's line style: one under another stays visible
WIDTHS = (2.4, 1.6, 1.2, 1.0)


def plot(results: dict, robot, trajectory: Trajectory, path: str, circle=None) -> None:
    """Tracking error (actual - desired position) against time, one panel per joint, one line per
    controller, each in its own style and width so that equal traces (inverse under exact) show;
    the Cartesian controllers' (on `circle`, cartesian.CartesianPath) in two panels more: the tool's
    position error |p - p_d| [m] and orientation error [rad]."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise MissingDependency(" needs matplotlib: pip install 'cstab[plot]' (or pip install matplotlib)",
                                "plot") from None
    tool = cartesian(results)
    joint = {k: v for k, v in results.items() if k not in tool}
    n = robot.dof if joint else 0
    panels = n + (2 if tool else 0)
    fig, axes = plt.subplots(panels, 1, figsize=(8, 1.8 * panels + 1.2), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:n, 0]):
        unit = "m" if robot.joints[i].type == "prismatic" else "rad"
        for k, (name, res) in enumerate(joint.items()):
            ax.plot(trajectory.t, res["_actual"][:, i] - trajectory.q[:, i], STYLES[k % len(STYLES)],
                    lw=WIDTHS[k % len(WIDTHS)], label=name, zorder=10 - k)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel(f"{robot.joint_names[i]}\nerror [{unit}]", fontsize=8)
        ax.grid(alpha=0.3)
    for ax, key, label in zip(axes[n:, 0], ("_position_error", "_orientation_error"),
                              ("tool position\nerror [m]", "tool orientation\nerror [rad]")):
        for k, (name, res) in enumerate(tool.items(), start=len(joint)):
            value = res[key] if res[key].ndim == 1 else np.linalg.norm(res[key], axis=1)
            ax.plot(circle.t, value, STYLES[k % len(STYLES)], color=f"C{k % 10}", lw=WIDTHS[k % len(WIDTHS)], label=name,
                    zorder=10 - k)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    handles, labels = [], []
    for ax in (axes[0, 0], axes[n, 0] if tool and joint else None):
        if ax is not None:
            more = ax.get_legend_handles_labels()
            handles, labels = handles + more[0], labels + more[1]
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{robot.name}: tracking error (actual - desired)" + (" per joint" if joint else "")
                 + (", and the tool's on its circle" if tool and joint else " of the tool on its circle" if tool else ""))
    fig.legend(handles, labels, fontsize=8, ncol=len(labels), loc="lower center", frameon=False)
    fig.tight_layout(rect=(0, 0.04, 1, 1))  # room below the panels for the legend: it covers no trace
    fig.savefig(path)
    plt.close(fig)

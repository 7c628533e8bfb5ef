"""The README's Use section, run as written (`make readme`; CI runs it): outputs <= 256 MB, memory <= 4 GB."""

from __future__ import annotations

import os
import re
import resource
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"
MAX_OUTPUT = 256 * 2**20  # [bytes]
MAX_MEMORY = 4 * 2**30  # [bytes]

pytestmark = pytest.mark.skipif(not os.environ.get("CSTAB_README"), reason="run by `make readme` (CSTAB_README=1)")


def section_lines(start: str, end: str = "\n### ") -> list[str]:
    """The indented command lines of the README's section from `start` to `end`, comments removed."""
    section = README.read_text().split(start, 1)[1].split(end, 1)[0]
    lines = [line[4:] for line in section.splitlines() if line.startswith("    ") and line.strip()]
    return [re.sub(r"\s+#\s.*$", "", line).rstrip() for line in lines]


def use_lines() -> list[str]:
    """The Use section's lines, then the fit section's (its log made by `cstab excite --simulate`), then
    the payload's (build and eval with a load, and a payload fit)."""
    return (section_lines("## Use") + section_lines("### Fitting to measured motion", "\n* **The log**")
            + section_lines("### A payload known at run time") + section_lines("**A payload only**"))


def test_every_use_line_runs_as_written(tmp_path):
    lines = use_lines()
    assert sum(line.startswith("cstab ") for line in lines) >= 12
    bin_dir = Path(sys.executable).parent
    env = os.environ | {"PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}"}
    for line in lines:
        assert shlex.split(line)[0] in ("cstab", "printf"), line
        done = subprocess.run(line, shell=True, executable="/bin/bash", cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, f"{line}\n{done.stderr[-2000:]}"
        for out in tmp_path.iterdir():
            assert out.stat().st_size <= MAX_OUTPUT, (line, out.name, out.stat().st_size)
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024  # the largest child [bytes]
    assert peak <= MAX_MEMORY, peak
    assert (tmp_path / "ur5.png").stat().st_size > 0 and (tmp_path / "ur5_stdout.h").read_text().startswith("/*")
    check_numbers(tmp_path, env)


def check_numbers(work: Path, env: dict) -> None:
    """The README's figures of what its lines made: UR5's default grid (M, size) and its
    certified and measured errors on the base joint."""
    import json

    text = README.read_text()
    m, size = re.search(r"largest M that fits 64 MiB: M = (\d+), (\d+) MB", text).groups()
    data = json.loads(subprocess.run(["cstab", "inspect", "ur5_grid.h5", "--format", "json"], cwd=work, env=env,
                                     capture_output=True, text=True, check=True).stdout)
    assert {a["nodes"] - (0 if a["periodic"] else 1) for a in data["grid"]} == {int(m)}
    assert round((work / "ur5_grid.h5").stat().st_size / 1e6) == int(size)
    claim = re.search(r"On UR5 at M = 8: certified\s+([\d.]+) / ([\d.]+) / ([\d.]+) N·m on the base joint "
                      r"\(nearest / linear / cubic\) against ([\d.]+) /\s+([\d.]+) / ([\d.]+) N·m measured", text)
    modes = ("nearest", "linear", "cubic")
    said = [float(x) for x in claim.groups()]
    got = [data["certified_error"][mode][0] for mode in modes] + [data["measured_error"][mode][0] for mode in modes]
    assert all(abs(a - b) <= 0.051 * max(abs(b), 1e-9) for a, b in zip(said, got)), (said, got)
    check_first_example(work, env)
    check_fixed32_numbers(work, env, text)
    check_payload_numbers(work, env, text)


def check_fixed32_numbers(work: Path, env: dict, text: str) -> None:
    """The fixed32 section's figures on UR5's base joint at 1%: the fixed32 bound (printed rounded
    up), the double program's, and what the quantization and float's rounding add to it."""
    import json

    subprocess.run(["cstab", "build", "ur5", "--max-error", "1%", "--real", "fixed32", "-o", "ur5_fixed.h5"], cwd=work,
                   env=env, capture_output=True, text=True, check=True)
    data = json.loads(subprocess.run(["cstab", "inspect", "ur5_fixed.h5", "--format", "json"], cwd=work, env=env,
                                     capture_output=True, text=True, check=True).stdout)["certified_error"]
    said = re.search(r"certified within\s+([\d.]+) N·m on the base joint, of which the quantization adds "
                     r"([\d.e-]+) N·m to the double\s+program's ([\d.]+) \(pruning and replaced values; float's "
                     r"rounding would add ([\d.e-]+) N·m\)", text)
    total, quantization, double, float_share = (float(x) for x in said.groups())
    fixed, exact, single = data["fixed32"][0], data["double"][0], data["float"][0]
    assert fixed <= total <= fixed * 1.01, (total, fixed)
    assert abs(double - exact) <= 0.005 * exact and abs(quantization - (fixed - exact)) <= 0.051 * (fixed - exact)
    assert abs(float_share - (single - exact)) <= 0.051 * (single - exact), (float_share, single - exact)


def check_first_example(work: Path, env: dict) -> None:
    """The first numbers a user reads (`cstab eval ur5.h5 --q 0,-1,1,0,1,0`, the 1% build) are rnea's
    gravity torques within the certified bound `inspect` prints for the mode eval uses."""
    import json

    import numpy as np
    import pinocchio as pin

    from cstab.model.robots import load_robot

    done = subprocess.run(["cstab", "eval", "ur5.h5", "--q", "0,-1,1,0,1,0", "--format", "json"], cwd=work, env=env,
                          capture_output=True, text=True, check=True)
    said = json.loads(done.stdout)
    data = json.loads(subprocess.run(["cstab", "inspect", "ur5.h5", "--format", "json"], cwd=work, env=env,
                                     capture_output=True, text=True, check=True).stdout)
    r = load_robot("ur5")
    q = np.array([0, -1, 1, 0, 1, 0], dtype=float)
    truth = pin.computeGeneralizedGravity(r.model, r.model.createData(), q)
    got = np.array(said["torque"], dtype=float).reshape(-1)
    bound = np.array(data["certified_error"][said["interp"]])  # the evaluation's mode (a computed form's real type)
    assert np.all(np.abs(got - truth) <= bound), (got, truth, bound)


def check_payload_numbers(work: Path, env: dict, text: str) -> None:
    """The payload section's figures: UR5's torque_loaded and torque operations (double, with the
    sin and cos) and the plain and loaded float bounds on the base joint; the fitted mass."""
    import json

    data = json.loads(subprocess.run(["cstab", "inspect", "ur5_tool.h5", "--format", "json"], cwd=work, env=env,
                                     capture_output=True, text=True, check=True).stdout)
    loaded, plain = re.search(r"ns; (\d+)\s+against (\d+) operations with the sin and cos", text).groups()
    assert sum(data["payload"]["operations"]["torque"].values()) == int(loaded)
    assert sum(data["compute"]["operations_with_sincos"]["double"].values()) == int(plain)
    bound, own = re.search(r"is\s+([\d.]+) N·m on UR5's base joint against the plain torque's ([\d.]+)", text).groups()
    assert abs(data["payload"]["certified_error"]["torque"]["float"][0] - float(bound)) <= 0.01 * float(bound)
    assert abs(data["certified_error"]["float"][0] - float(own)) <= 0.01 * float(own)
    fit = json.loads(subprocess.run(["cstab", "inspect", "ur5_loaded.h5", "--format", "json"], cwd=work, env=env,
                                    capture_output=True, text=True, check=True).stdout)
    said = float(re.search(r"mass ([\d.]+) ± [\d.]+ kg, com within", text).group(1))
    assert abs(fit["payload"]["mass"] - said) <= 5e-4 and abs(said - 2.0) <= 0.04


def test_the_gains_lines_run_and_their_figures_are_measured_as_stated(tmp_path):
    """The gains section: its lines as written (rod3's row error as stated), then UR5's and Panda's
    default tables (nodes as stated, the measured row error within 5%), the control period simulate
    chooses for each, and the simulations the comparison was measured on, each RMS error and peak
    torque within 10%."""
    import json

    import numpy as np

    text = README.read_text()
    bin_dir = Path(sys.executable).parent
    env = os.environ | {"PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}", "OMP_NUM_THREADS": "1"}

    def run(line: str) -> str:
        done = subprocess.run(line, shell=True, executable="/bin/bash", cwd=tmp_path, env=env, capture_output=True,
                              text=True, timeout=3600)
        assert done.returncode == 0, f"{line}\n{done.stderr[-2000:]}"
        return done.stdout

    lines = section_lines("### Feedback gains indexed on the configuration")
    outputs = [run(line) for line in lines]
    stated = re.search(r"16 nodes; each row within ([\d.]+)% \(measured\)", text).group(1)
    assert f"each row within {stated}% of its largest entry" in outputs[0]
    tables = {"ur5": r"UR5's default table is[^(]*\(([\d,]+) nodes,.*?each row within ([\d.]+)% at the build's",
              "panda": r"Panda's default misses the target:[^(]*\(([\d,]+) nodes,.*?each row within ([\d.]+)% at the"}
    periods = re.search(r"\(UR5:\s+([\d.]+) ms, radius [\d.]+; Panda: ([\d.]+) ms, [\d.]+\)", text).groups()
    for robot, period in zip(tables, periods):
        run(f"cstab gains {robot} -o {robot}_gains.h5")
        nodes, error = re.search(tables[robot], text, re.DOTALL).groups()
        data = json.loads(run(f"cstab inspect {robot}_gains.h5 --format json"))
        assert data["nodes"] == int(nodes.replace(",", "")), (robot, data["nodes"], nodes)
        assert abs(100 * max(data["measured"]["row_error"]) - float(error)) <= 0.05 * float(error), (robot, data)
        command = re.search(rf"`(cstab simulate {robot} --gains {robot}_gains\.h5[^`]*)`", text).group(1)
        results = json.loads(run(" ".join(command.split()) + " --format json"))
        assert results["setup"]["dt"] == float(period) * 1e-3, (robot, results["setup"]["dt"], period)
        suffix = ", Panda" if robot == "panda" else ""
        for name, label in (("inverse", "inverse (figure 10)"), ("lqr", "lqr (constant K)"),
                            ("scheduled", "scheduled (K(q))")):
            rms, peak = re.search(rf"\| {re.escape(label + suffix)} \| ([^|]+) \| ([^|]+) \|", text).groups()
            for key, row in (("rms", rms), ("peak_torque", peak)):
                figures = [float(x) for x in row.split(",")]
                assert np.allclose(results[name][key], figures, rtol=0.1), (robot, name, key, results[name][key])


def test_the_cartesian_lines_run_and_their_figures_are_measured_as_stated(tmp_path):
    """The Cartesian impedance section: its lines as written (the simulations, the Panda's header
    and the C example compiled around it), each simulation's max position and orientation error
    within 5% of the figures stated; and the firmware section's frame figures (UR5's tip frame at
    1%: instructions per call within 2%, each part's own flash as stated) where the cross tools are."""
    import json

    text = README.read_text()
    bin_dir = Path(sys.executable).parent
    env = os.environ | {"PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}"}
    (tmp_path / "examples").symlink_to(README.parent / "examples")
    lines = section_lines("### Cartesian impedance on a header")
    assert [shlex.split(line)[0] for line in lines] == ["cstab", "cstab", "cstab", "cc"]
    for line in lines:
        json_run = line.startswith("cstab simulate")
        done = subprocess.run(line + (" --format json" if json_run else ""), shell=True, executable="/bin/bash",
                              cwd=tmp_path, env=env, capture_output=True, text=True, timeout=1800, check=False)
        assert done.returncode == 0, f"{line}\n{done.stderr[-2000:]}"
        if not json_run:
            continue
        results = json.loads(done.stdout)
        label = {"ur5": "UR5", "panda": "Panda"}[shlex.split(line)[2]]
        said = re.search(rf"{label}: cartesian ([\d.]+) mm / ([\d.]+) µrad, cartesian-exact ([\d.]+) mm / ([\d.]+) "
                         r"µrad", text).groups()
        got = [results[c][key] * scale for c in ("cartesian", "cartesian-exact")
               for key, scale in (("position_max", 1e3), ("orientation_max", 1e6))]
        assert all(abs(float(a) - b) <= 0.05 * b for a, b in zip(said, got)), (label, said, got)
    assert (tmp_path / "ur5_cartesian.png").stat().st_size > 0 and (tmp_path / "impedance").exists()
    from cstab.analysis.firmware import measure, missing_tools, with_frames

    if missing_tools():
        pytest.skip(f"{', '.join(missing_tools())} missing: the firmware section's frame figures are not checked")
    from cstab.forms.choose import choose
    from cstab.model.robots import load_robot
    from cstab.reduce.target import Target

    r = load_robot("ur5")
    for real, target in (("float", "cortex-m4f"), ("fixed32", "cortex-m3")):
        form, frames = with_frames(choose(r, Target.parse("1%"), None, "auto", real)[0], r, real)
        m = measure(form, real=real, parts=frames, target=target)  # as make firmware: a header of their own
        label = {"cortex-m4f": "Cortex-M4F float", "cortex-m3": "Cortex-M3 fixed32"}[target]
        line = re.search(rf"{label}: (pose .*?jacobian_dot_qd [\d,]+ instructions, [\d,]+ bytes flash)",
                         " ".join(text.split())).group(1)
        for part in frames:
            count, flash = re.search(rf"\b{part} ([\d,]+) instructions, ([\d,]+) bytes flash", line).groups()
            assert abs(int(count.replace(",", "")) - m["parts_measured"][part]["instructions"]) <= \
                0.02 * m["parts_measured"][part]["instructions"], (part, count, m["parts_measured"][part])
            assert int(flash.replace(",", "")) == m["part_flash"][part], (part, flash, m["part_flash"][part])

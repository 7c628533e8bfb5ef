"""Headers on an emulated Cortex-M4F (QEMU mps2-an386): the host's torques, instructions, flash."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import robot
from test_compute import computed

from cstab.analysis.firmware import measure, missing_tools
from cstab.forms.plan.compile import compile_plan
from cstab.reduce.target import Target


@pytest.fixture(scope="module", autouse=True)
def tools():
    if missing_tools():
        message = f"{', '.join(missing_tools())} missing (make test installs gcc-arm-none-eabi and qemu-system-arm)"
        if os.environ.get("CSTAB_REQUIRE_CROSS"):
            pytest.fail(message)
        pytest.skip(message)


@pytest.mark.parametrize("real", ["float", "double"])
def test_computed_ur5_header_runs_on_the_target(real):
    """UR5 at 1%: the target's torques match `cstab eval` within 1e-3 N·m, in at most 2,500
    instructions per call (float) and 16 KiB of flash."""
    m = measure(computed("ur5", "1%"), real=real, via_cli=True)
    assert m["max_difference"] <= 1e-3
    assert m["flash"] <= 16 * 1024
    if real == "float":
        assert 100 < m["instructions"] <= 2500


def test_plan_header_runs_on_the_target():
    m = measure(compile_plan(robot("rod3"), Target.parse("1%")), count=16)
    assert m["max_difference"] <= 1e-3 and m["instructions"] > 0 and 0 < m["flash"] <= 16 * 1024


def test_double_header_fits_16_kib_of_flash_under_os(tmp_path):
    """A 5-joint chain's double header (soft double: every operation a call) under -Os: the
    compact table evaluation keeps its torque within 16 KiB, smaller than the straight-line code;
    with every part (--parts default) the compact header is smaller than the straight-line one too."""
    from test_compute import computed

    from cstab.cgen import generate

    sizes = {}
    for parts in (("torque",), None):
        (tmp_path / "arm.h").write_text(generate(computed("chain", "1%"), name="arm", real="double",
                                                 **({"parts": parts} if parts else {})))
        for compact in ("0", "1"):
            (tmp_path / "m.c").write_text(f"#define CSTAB_ARM_COMPACT {compact}\n#define CSTAB_ARM_IMPLEMENTATION\n"
                                          '#include "arm.h"\n')
            subprocess.run(["arm-none-eabi-gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-mcpu=cortex-m4",
                            "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-Os", f"-I{tmp_path}", "-c",
                            str(tmp_path / "m.c"), "-o", str(tmp_path / "m.o")], check=True, timeout=300)
            size = subprocess.run(["arm-none-eabi-size", str(tmp_path / "m.o")], capture_output=True, text=True,
                                  check=True).stdout.splitlines()[1].split()
            sizes[parts, compact] = int(size[0]) + int(size[1])
    assert sizes[("torque",), "1"] <= 16 * 1024 and sizes[("torque",), "1"] < sizes[("torque",), "0"]
    assert sizes[None, "1"] < sizes[None, "0"], sizes


def test_every_part_runs_on_the_target_as_on_the_host_with_its_instructions_counted():
    from cstab.forms.parts import primitive

    PARTS = primitive()  # the derived parts (M⁻¹, forward dynamics): tests/test_forward_dynamics.py

    m = measure(compile_plan(robot("rod3"), Target.parse("1%")), count=8, parts=PARTS)
    assert set(m["parts_measured"]) == set(PARTS)
    for p in m["parts_measured"].values():
        assert p["instructions"] > 0 and p["max_difference"] <= 1e-3
    assert m["parts_measured"]["gravity"]["instructions"] < m["parts_measured"]["torque"]["instructions"]


def test_a_target_that_takes_too_long_is_stopped_with_its_whole_process_group(tmp_path):
    """make, its cc1 and qemu die with the timeout (none left running), as one FirmwareError."""
    from cstab.analysis.firmware import FirmwareError, run
    from cstab.cgen import generate
    from cstab.model.sampling import sample_states

    form = compile_plan(robot("rod3"), Target.parse("1%"))
    q, qd, qdd = sample_states(form, 4, 0)
    with pytest.raises(FirmwareError, match="took over"):
        run(generate(form, name="arm"), q, qd, qdd, "float", tmp_path / "fw", timeout=0.05)
    if not Path("/proc/self/cmdline").exists():
        pytest.skip("no /proc to list the processes left running (Linux only)")
    deadline = time.monotonic() + 5.0  # SIGKILL is delivered at once; give the kernel a moment to reap
    while processes_mentioning(str(tmp_path)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert processes_mentioning(str(tmp_path)) == []
    probe = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)", str(tmp_path / "probe")])
    try:  # the check sees a process that is left running (once the child has exec'd its command line)
        deadline = time.monotonic() + 5.0
        while processes_mentioning(str(tmp_path)) != [probe.pid] and time.monotonic() < deadline:
            time.sleep(0.05)
        assert processes_mentioning(str(tmp_path)) == [probe.pid]
    finally:
        probe.kill()
        probe.wait()


def processes_mentioning(text: str) -> list[int]:
    """Ids of the live processes (not zombies) whose command line mentions `text`, from /proc."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes()  # empty for a zombie
        except OSError:  # gone meanwhile
            continue
        if text.encode() in cmdline:
            found.append(int(entry.name))
    return found


def test_a_report_keeps_its_tables_when_the_target_section_fails_or_is_skipped():
    from conftest import run_cli

    from cstab.analysis.report import measure as engine

    failed = engine.cortex_m4f({"plan": compile_plan(robot("rod3"), Target.parse("1%"))}, "float", timeout=0.05)
    assert failed["measured"] is False and failed["reason"].startswith("skipped: ") and "took over" in failed["reason"]
    out = run_cli("report", "rod1", "--resolution", "4", "--samples", "50", "--target", "none", ok=True).output
    assert "Cortex-M4F: skipped (--target none)" in out and "recommendation:" in out and "configuration" in out


@pytest.mark.parametrize("name", ["ur5", "chain"])
def test_fixed32_on_the_cortex_m3_is_bit_exact_links_no_soft_float_and_beats_float(name):
    """--real fixed32 at 1% on QEMU's mps2-an385 (Cortex-M3, no FPU): every part bit for bit the
    host's fixed32 evaluation (form.part(..., "fixed32"), what `cstab eval --mode fixed32` prints:
    test_fixed.py), no __aeabi_f*/__aeabi_d* routine in the
    image, and at most 0.25x the instructions of the float header (soft float) of the same form.
    UR5 at its real size; the seeded 5-joint chain (test_compute.chain_urdf) for the other kinds of
    joint (revolute on unaligned axes, continuous, prismatic), in half the emulated work of panda's."""
    from test_compute import computed

    from cstab.forms.parts import primitive

    PARTS = primitive()  # the derived parts (M⁻¹, forward dynamics): tests/test_forward_dynamics.py

    form = computed(name, "1%")
    fixed = measure(form, count=16, real="fixed32", target="cortex-m3", parts=PARTS, via_cli=False)
    soft = measure(form, count=16, real="float", target="cortex-m3")
    assert all(p["max_difference"] == 0.0 for p in fixed["parts_measured"].values()), fixed["parts_measured"]
    assert fixed["float_helpers"] == [] and any(h.startswith("__aeabi_f") for h in soft["float_helpers"])
    assert fixed["instructions"] <= 0.25 * soft["instructions"], (fixed["instructions"], soft["instructions"])


def test_the_readme_command_writes_the_header_and_states_h_the_example_builds_around(tmp_path):
    """`python -m cstab.analysis.firmware rod3 --max-error 1% --write DIR` (a subprocess, as the
    README runs it; fixed32 integer states for the Cortex-M3) writes DIR/arm.h and DIR/states.h, and
    examples/firmware's Makefile builds them into fw.elf; a second --write without --force is
    refused in one line, the files untouched."""
    import sys

    from cstab.resources import data_dir

    fw = tmp_path / "fw"
    command = [sys.executable, "-m", "cstab.analysis.firmware", "rod3", "--max-error", "1%", "--real", "fixed32",
               "--method", "compute", "--states", "8", "--write", str(fw)]
    done = subprocess.run(command, check=False, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    states = (fw / "states.h").read_text()
    assert "#define N_STATES 8" in states and "INT32_C(" in states and "#define CSTAB_ARM_ROBOT \"rod3\"" in (fw / "arm.h").read_text()
    example = data_dir("firmware_example")
    subprocess.run(["make", "-s", "-f", str(example / "Makefile"), f"HEADERS={fw}", "TARGET=cortex-m3"], check=True,
                   capture_output=True, timeout=300)
    assert (fw / "fw.elf").stat().st_size > 0
    again = subprocess.run(command, check=False, capture_output=True, text=True, timeout=300)
    assert again.returncode == 1 and "--force" in again.stderr and len(again.stderr.splitlines()) == 1
    assert (fw / "states.h").read_text() == states


@pytest.mark.parametrize("real, target", [("float", "cortex-m4f"), ("fixed32", "cortex-m3")])
def test_the_frames_kinematics_run_on_the_target_bit_for_bit(real, target):
    """UR5 at 1% with its tip frame: frame 0's pose, Jacobian and J̇ q̇ on the Cortex-M4F (float) and
    the Cortex-M3 (fixed32) equal the host's evaluation in the same real type bit for bit, each in
    100 to 3,000 instructions per call and its own functions in 1 to 8 KiB of flash; in float the
    pose and Jacobian in one call (pose_jacobian) too, in fewer instructions than the two calls."""
    from cstab.analysis.firmware import with_frames
    from cstab.forms.parts import FRAME_PARTS

    form, frames = with_frames(computed("ur5", "1%"), robot("ur5"), real)
    assert frames == tuple(FRAME_PARTS) + (("pose_jacobian",) if real == "float" else ())
    m = measure(form, count=8, real=real, parts=("torque", *frames), target=target)
    for part in frames:
        assert m["parts_measured"][part]["max_difference"] == 0.0, part
        assert 100 < m["parts_measured"][part]["instructions"] <= 3000, part
        assert 1024 <= m["part_flash"][part] <= 8 * 1024, part
    if real == "float":
        two = m["parts_measured"]["pose"]["instructions"] + m["parts_measured"]["jacobian"]["instructions"]
        assert m["parts_measured"]["pose_jacobian"]["instructions"] < 0.75 * two

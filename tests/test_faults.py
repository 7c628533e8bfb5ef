"""Interrupted and killed builds leave earlier files intact and (after Ctrl-C) no temporary files."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cstab import load


def start_build(out: Path, *extra: str) -> subprocess.Popen:
    # UR5 at M=12: ~250k nodes, several seconds of work: long enough to interrupt mid-build
    cmd = [sys.executable, "-m", "cstab", "build", "ur5", "--resolution", "12", "-o", str(out), "--force", "-v", *extra]
    # a background job of a non-interactive shell (as CI may be) inherits SIGINT ignored: restore
    # the default, as a terminal gives it, so that Python installs its Ctrl-C handler
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=out.parent,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def wait_until_computing(proc: subprocess.Popen, timeout: float = 120.0) -> None:
    """Until the build says (with -v) that it is computing the grid: past start-up, in the loop."""
    deadline = time.monotonic() + timeout
    seen = []
    while time.monotonic() < deadline:
        ready, _, _ = select.select([proc.stderr], [], [], max(0.0, deadline - time.monotonic()))
        line = proc.stderr.readline() if ready else ""
        seen.append(line)
        if "computing the grid" in line:
            assert proc.poll() is None, proc.communicate()
            return
        if not line and proc.poll() is not None:
            break
    pytest.fail(f"the build never said it was computing the grid: {''.join(seen)!r}")


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 130)])
def test_interrupt_keeps_the_old_file_and_cleans_up(tmp_path, sig, code):
    out = tmp_path / "t.h5"
    first = subprocess.run([sys.executable, "-m", "cstab", "build", "rod3", "-o", str(out), "-q"], timeout=120)
    assert first.returncode == 0
    before = out.read_bytes()
    proc = start_build(out)
    wait_until_computing(proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "interrupted" in err and "Traceback" not in err
    assert out.read_bytes() == before and load(out).robot == "rod3"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.h5"]


def test_kill_keeps_the_old_file(tmp_path):
    out = tmp_path / "t.h5"
    assert subprocess.run([sys.executable, "-m", "cstab", "build", "rod1", "-o", str(out), "-q"], timeout=120).returncode == 0
    before = out.read_bytes()
    proc = start_build(out)
    wait_until_computing(proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=60)
    assert out.read_bytes() == before  # a killed process cannot clean up, but never touches the target

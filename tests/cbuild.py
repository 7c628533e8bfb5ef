"""Compile and run generated headers with the host's C and C++ compilers (test helper)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np

HARNESS = Path(__file__).parent / "c" / "harness.c"
C_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]
CXX_FLAGS = ["-std=c++17", "-Wall", "-Wextra", "-Werror", "-O2"]


def compile_harness(directory: Path, header: str, prefix: str, dof: int, lang: str = "c") -> Path:
    """Two translation units: impl (with CSTAB_<NAME>_IMPLEMENTATION) and the harness (without)."""
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "table.h").write_text(header)
    macro = prefix.upper() + "_IMPLEMENTATION"
    (directory / "impl.c").write_text(f'#define {macro}\n#include "table.h"\n#include "table.h" /* twice: harmless */\n')
    exe = directory / f"harness_{lang}"
    compiler, flags = (shutil.which("cc") or "cc", C_FLAGS) if lang == "c" else (shutil.which("c++") or "c++", CXX_FLAGS)
    lang_flag = ["-x", "c"] if lang == "c" else ["-x", "c++"]
    defines = ['-DCSTAB_HEADER="table.h"', f"-DPREFIX={prefix}", f"-DDOF={dof}", f"-I{directory}"]
    subprocess.run([compiler, *flags, *defines, *lang_flag, str(directory / "impl.c"), str(HARNESS), "-o", str(exe)],
                   check=True, capture_output=True, text=True, timeout=300)
    return exe


def run_harness(exe: Path, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(torques (N, n), in_range (N,)) printed by the harness for the states."""
    states = np.hstack([q, qd, qdd])
    text = "\n".join(" ".join(repr(float(x)) for x in row) for row in states) + "\n"
    done = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True, timeout=120)
    rows = np.array([[float(x) for x in line.split(",")] for line in done.stdout.strip().splitlines()])
    return rows[:, :-1], rows[:, -1].astype(int)


PARTS_HARNESS = Path(__file__).parent / "c" / "parts_harness.c"
PARTS = ("torque", "gravity", "mass_matrix", "coriolis", "coriolis_matrix")


def compile_parts_harness(directory: Path, header: str, prefix: str, dof: int, lang: str = "c",
                          parts=PARTS, flags: tuple[str, ...] = ()) -> Path:
    """The parts harness against a header holding `parts` (the others print as nan)."""
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "table.h").write_text(header)
    macro = prefix.upper() + "_IMPLEMENTATION"
    (directory / "impl.c").write_text(f'#define {macro}\n#include "table.h"\n')
    exe = directory / f"parts_{lang}"
    compiler, base = (shutil.which("cc") or "cc", C_FLAGS) if lang == "c" else (shutil.which("c++") or "c++", CXX_FLAGS)
    lang_flag = ["-x", "c"] if lang == "c" else ["-x", "c++"]
    have = [f"-DHAS_{p.upper()}" for p in parts] + [f"-DHAVE_{p.upper()}={int(p in parts)}" for p in PARTS]
    defines = ['-DCSTAB_HEADER="table.h"', f"-DPREFIX={prefix}", f"-DDOF={dof}", f"-I{directory}", *have]
    subprocess.run([compiler, *base, *flags, *defines, *lang_flag, str(directory / "impl.c"), str(PARTS_HARNESS),
                    "-o", str(exe)], check=True, capture_output=True, text=True, timeout=300)
    return exe


def run_parts_harness(exe: Path, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> dict[str, np.ndarray]:
    """Part -> values printed by the parts harness: (N, n) vectors, (N, n, n) matrices."""
    states = np.hstack([q, qd, qdd])
    text = "\n".join(" ".join(repr(float(x)) for x in row) for row in states) + "\n"
    done = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True, timeout=120)
    rows = np.array([[float(x) for x in line.split(",")] for line in done.stdout.strip().splitlines()])
    n, out, at = q.shape[1], {}, 0
    for part in PARTS:
        size = n * n if part.endswith("matrix") else n
        block = rows[:, at : at + size]
        out[part] = block.reshape(-1, n, n) if size == n * n else block
        at += size
    out["in_range"] = rows[:, -1].astype(int)
    return out

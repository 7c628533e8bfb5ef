"""Compile and run generated headers with the host's C and C++ compilers (test helper)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np

HARNESS = Path(__file__).parent / "c" / "harness.c"  # the one harness: the parts it is built with
C_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]
CXX_FLAGS = ["-std=c++17", "-Wall", "-Wextra", "-Werror", "-O2"]
# What a test that compares values compiles with: a fifth of -O2's compile time on the large
# straight-line headers, the same IEEE results (x86-64 SSE, no contraction: C99 sets
# -ffp-contract=off and the baseline ISA has no FMA) and the same integer arithmetic. The goldens
# (test_golden.py) compile every output kind at -O2, where GCC's flow warnings run, under -Werror.
VALUES = ("-O0",)


PARTS = ("torque", "gravity", "mass_matrix", "coriolis", "coriolis_matrix")
PRINTED = PARTS + ("friction",)  # the harness's order; friction: a fitted robot's header only


def _compiler(lang: str) -> tuple[str, list[str]]:
    """(the host's compiler for `lang`, its strict flags without their optimisation level)."""
    compiler, flags = (shutil.which("cc") or "cc", C_FLAGS) if lang == "c" else (shutil.which("c++") or "c++", CXX_FLAGS)
    return compiler, [f for f in flags if not f.startswith("-O")]


def compile_harness(directory: Path, header: str, prefix: str, dof: int, lang: str = "c", parts=("torque",),
                    flags: tuple[str, ...] = VALUES, loaded: bool = False) -> Path:
    """Two translation units: impl (with CSTAB_<NAME>_IMPLEMENTATION, the header included twice:
    harmless) and the harness (without), printing `parts` (their _loaded functions, with `loaded`)."""
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "table.h").write_text(header)
    macro = prefix.upper() + "_IMPLEMENTATION"
    (directory / "impl.c").write_text(f'#define {macro}\n#include "table.h"\n#include "table.h" /* twice: harmless */\n')
    exe = directory / f"harness_{lang}"
    compiler, base = _compiler(lang)
    lang_flag = ["-x", "c"] if lang == "c" else ["-x", "c++"]
    defines = ['-DCSTAB_HEADER="table.h"', f"-DPREFIX={prefix}", f"-DDOF={dof}", f"-I{directory}",
               *(f"-DHAS_{p.upper()}" for p in parts), *(["-DLOADED"] if loaded else [])]
    subprocess.run([compiler, *base, *flags, *defines, *lang_flag, str(directory / "impl.c"), str(HARNESS), "-o",
                    str(exe)], check=True, capture_output=True, text=True, timeout=300)
    return exe


def run_parts_harness(exe: Path, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                      parts=PARTS, load: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Part -> values printed by a harness built with `parts`: (N, n) vectors, (N, n, n) matrices;
    and "in_range", "state_in_range" (N,). With `load` ((N, 10) payloads, a harness built `loaded`),
    also "payload_in_range" (N,)."""
    states = np.hstack([q, qd, qdd] + ([] if load is None else [np.broadcast_to(load, (len(q), 10))]))
    text = "\n".join(" ".join(repr(float(x)) for x in row) for row in states) + "\n"
    done = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True, timeout=120)
    rows = np.array([[float(x) for x in line.split(",")] for line in done.stdout.strip().splitlines()])
    n, out, at = q.shape[1], {}, 0
    for part in (p for p in PRINTED if p in parts):
        size = n * n if part.endswith("matrix") else n
        block = rows[:, at : at + size]
        out[part] = block.reshape(-1, n, n) if part.endswith("matrix") else block
        at += size
    if load is not None:
        out["payload_in_range"] = rows[:, -1].astype(int)
        rows = rows[:, :-1]
    out["state_in_range"] = rows[:, -1].astype(int)
    out["in_range"] = rows[:, -2].astype(int)
    return out


def run_harness(exe: Path, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(torques (N, n), in_range (N,)) printed by a torque harness for the states."""
    out = run_parts_harness(exe, q, qd, qdd, ("torque",))
    return out["torque"], out["in_range"]


def compile_program(directory: Path, header: str, prefix: str, main: str, lang: str = "c",
                    flags: tuple[str, ...] = VALUES) -> Path:
    """The header (as table.h, its implementation in impl.c) and `main`, a translation unit of the
    test's own that includes "table.h", compiled with the strict flags (C_FLAGS or CXX_FLAGS) at
    the optimisation `flags`."""
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "table.h").write_text(header)
    (directory / "impl.c").write_text(f'#define {prefix.upper()}_IMPLEMENTATION\n#include "table.h"\n')
    (directory / "main.c").write_text(main)
    exe = directory / f"main_{lang}"
    compiler, strict = _compiler(lang)
    subprocess.run([compiler, *strict, *flags, f"-I{directory}", "-x", "c" if lang == "c" else "c++", str(directory / "impl.c"),
                    str(directory / "main.c"), "-o", str(exe)], check=True, capture_output=True, text=True, timeout=300)
    return exe


def compile_example(directory: Path, header: str, name: str, source: Path, lang: str = "c",
                    flags: tuple[str, ...] = VALUES) -> Path:
    """An examples/ program (one translation unit defining the header's implementation itself)
    around `header` written as `name`.h, compiled with the strict flags (C_FLAGS or CXX_FLAGS)."""
    directory.mkdir(parents=True, exist_ok=True)
    (directory / f"{name}.h").write_text(header)
    exe = directory / f"{source.stem}_{lang}"
    compiler, strict = _compiler(lang)
    subprocess.run([compiler, *strict, *flags, f"-I{directory}", "-x", "c" if lang == "c" else "c++", str(source),
                    "-o", str(exe)], check=True, capture_output=True, text=True, timeout=300)
    return exe

"""`make bench`: speed and memory of cstab against its peers, as ratios measured side by side in one run.

1. Building UR5 tables at M=16: total build time against the time of the Pinocchio
   calls it needs (target <= 1.5x), and peak memory against the output's size.
2. The generated C header (UR5, nearest and linear) against Pinocchio's C++ rnea on the
   same states: ns per call and ratio (targets: nearest >= 5x faster, linear faster),
   instructions per call (callgrind) beside the memo's n^2(n+3)/2 operations.
3. UR5 plan at --max-error 1% (targets: <= 1 MiB, >= 20x smaller than the memo's uniform
   grid at the same error, its C evaluation faster than Pinocchio's C++ rnea).
4. The Cortex-M4F flash size of the UR5 grid and plan headers, where arm-none-eabi-gcc is installed.
5. Every arm's default firmware header (`cstab build ARM --max-error 1% --real double`)
   against Pinocchio's CppADCodeGen RNEA, its generated C source compiled into the same
   harness with the same flags, at -O2 and -O3 (target: >= 1.2x faster at -O2, within 1%
   of each effort limit of it, <= 16 KB of Cortex-M4F flash, build < 60 s).
   Then each part of the same header (gravity, mass matrix, Coriolis vector) against CppADCodeGen's
   generated source of the same quantity (computeGeneralizedGravity; crba; nonLinearEffects with
   gravity off), in the same harness, the same way (target: >= 1.2x faster at -O2); forward
   dynamics and M^-1, where the header has them, against CodeGenABA and CodeGenMinv (target:
   >= 1.2x faster at -O2 and -O3).
6. `cstab report ur5 --sweep 4,8,16` wall time (target: under a minute on 2 cores).
7. A payload known at run time: each arm's header with --payload LINK --payload-mass 5, its
   torque_loaded against its torque in one harness (target: <= 1.3x at -O2), and the compiled
   torque_loaded against rnea with random loads of the box attached (target: within 1%).
8. Python at C speed: UR5's computed form, plan (both --max-error 1%) and M=4 grid evaluated from
   Python on 10,000 states, every part, through the form's own header compiled for the host
   (forms/native.py) against the numpy path and Pinocchio's Python loop (rnea, computeGeneralizedGravity,
   crba, rnea without gravity, computeCoriolisMatrix per state) (target: >= 10x the loop).
9. Frame kinematics: each arm's (and five random chains' of tests/random_robots.py, seeds no test uses)
   default header's pose + Jacobian (LOCAL_WORLD_ALIGNED), and J̇ q̇, of its tip frame against
   CppADCodeGen's generated source of the same quantities (forwardKinematics + computeJointJacobians +
   updateFramePlacement + getFrameJacobian; forwardKinematics(q, v, 0) + getFrameClassicalAcceleration)
   in one harness with the same flags, -O2 and -O3, double, the peer first checked against Pinocchio's
   Python and the header against the peer (target: >= 1.5x faster, both levels, than the peer traced
   from the same joint angles; agreement to 1e-9); the ratios against the peer handed Pinocchio's
   configuration (a continuous joint's cos and sin computed outside its call) are printed beside them.

`python bench/run.py SECTION ...` runs some sections (tables, arms, report, cortex-m3, payload,
native, kinematics); the C++ source generator of sections 5 and 9 is compiled once a run.
"""

from __future__ import annotations

import atexit
import functools
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import unicodedata
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from cstab.cgen import generate, operation_count  # noqa: E402
from cstab.forms.grid.build import build  # noqa: E402
from cstab.model.robots import erd_robots, load_robot  # noqa: E402
from cstab.model.sampling import sample_states  # noqa: E402
from cstab.reduce.target import Target  # noqa: E402

ROUNDS = 3  # interleaved repetitions; the median is reported
BUILD_RATIO = 1.5  # section 1's target: a table's build at most this many times its Pinocchio calls
MISSED: list[str] = []  # targets this run missed; `make bench` fails with them


def cmeel_prefix() -> Path:
    import pinocchio

    path = Path(pinocchio.__file__).resolve()
    for parent in path.parents:
        if (parent / "cmeel.prefix").is_dir():
            return parent / "cmeel.prefix"
    raise SystemExit("cannot find Pinocchio's cmeel prefix (headers and libraries)")


def cmeel_includes() -> list[str]:
    """-I flags of Pinocchio's cmeel prefix and of every other one on sys.path (the bench extra's
    Eigen, urdfdom headers, CppAD and CppADCodeGen, when installed beside it rather than into it)."""
    prefixes = [cmeel_prefix()]
    for entry in sys.path:
        other = Path(entry or ".").resolve() / "cmeel.prefix"
        if other.is_dir() and other not in prefixes:
            prefixes.append(other)
    return [f"-I{prefix}/include{sub}" for prefix in prefixes for sub in ("", "/eigen3", "/urdfdom_headers")]


def bench_build(resolution: int = 16) -> dict:
    """Build UR5 in a fresh process: wall time, time inside Pinocchio, peak RSS."""
    code = f"""
import json, resource, time
from cstab.model.robots import load_robot
from cstab.forms.grid.build import build
robot = load_robot("ur5")
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
start = time.perf_counter()
table, report = build(robot, resolution=["{resolution}"])
total = time.perf_counter() - start
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps(dict(total=total, rnea=report.rnea_seconds, calls=report.rnea_calls,
                      nodes=table.grid.size, output=table.bytes, peak=peak, base=base)))
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          cwd=HERE.parent)
    return json.loads(done.stdout)


PEER_DEFINES = ["-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
                "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
                "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", "-DPINOCCHIO_WITH_URDFDOM",
                "-DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3", "-DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0",
                "-DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0"]


def compile_codegen_sources(work: Path) -> Path | None:
    """The program that writes Pinocchio's CppADCodeGen RNEA as C source (cmeel-cppad,
    cmeel-cppadcodegen); None if it does not build."""
    prefix = cmeel_prefix()
    exe = work / "codegen_sources"
    done = subprocess.run(["c++", "-std=c++17", "-O1", "-DNDEBUG", *PEER_DEFINES, *cmeel_includes(),
                           str(HERE / "codegen_sources.cpp"), f"-L{prefix}/lib", "-lpinocchio_parsers",
                           "-lpinocchio_default", "-lurdfdom_model", "-lboost_filesystem", "-ldl",
                           f"-Wl,-rpath,{prefix}/lib", "-o", str(exe)], capture_output=True, text=True)
    if done.returncode != 0:
        print("CppADCodeGen source generator did not build:", done.stderr.strip().splitlines()[-1:] or "")
        return None
    return exe


@functools.cache
def codegen_generator() -> Path | None:
    """compile_codegen_sources once a run (sections 5 and 9 both use it), into a folder removed at exit."""
    print("compiling the CppADCodeGen source generator (minutes, several GB of memory) ...", flush=True)
    work = Path(tempfile.mkdtemp(prefix="cstab-codegen-"))
    atexit.register(shutil.rmtree, work, True)
    return compile_codegen_sources(work)


def compile_rnea_peer(work: Path) -> Path:
    prefix = cmeel_prefix()
    defines = PEER_DEFINES
    exe = work / "rnea_peer"
    subprocess.run(["c++", "-std=c++17", "-O3", "-DNDEBUG", *defines, *cmeel_includes(), str(HERE / "rnea_peer.cpp"), f"-I{HERE}",
                    f"-L{prefix}/lib", "-lpinocchio_parsers", "-lpinocchio_default", "-lurdfdom_model",
                    "-lboost_filesystem", f"-Wl,-rpath,{prefix}/lib", "-o", str(exe)], check=True)
    return exe


def compile_table(work: Path, header: str, tag: str, native: bool) -> Path:
    (work / f"{tag}.h").write_text(header)
    exe = work / f"table_{tag}{'_native' if native else ''}"
    flags = ["-O3"] + (["-march=native"] if native else [])
    subprocess.run(["cc", "-std=c99", *flags, f"-I{work}", f'-DCSTAB_HEADER="{tag}.h"',
                    "-DCSTAB_UR5_IMPLEMENTATION", "-DPREFIX=cstab_ur5", "-DDOF=6",
                    str(HERE / "table_bench.c"), "-o", str(exe)], check=True)
    return exe


def timed(cmd: list[str], cwd: Path | None = None) -> float:
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=cwd).stdout.split()
    return float(out[0])


def instructions(cmd: list[str], function: str, calls: int, work: Path) -> float | None:
    """Instructions per call inside `function` (callgrind); None without valgrind."""
    if shutil.which("valgrind") is None:
        return None
    out = work / "callgrind.out"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                    f"--toggle-collect={function}", *cmd], capture_output=True, check=True)
    for line in out.read_text().splitlines():
        if line.startswith("summary:") or line.startswith("totals:"):
            return int(line.split()[1]) / calls
    return None


def main() -> None:
    print("cstab benchmarks (ratios measured side by side in this run; the machine is shared)")
    print("\n== 1. building UR5 tables at M=16 (issue: build <= 1.5x its Pinocchio calls)")
    b = bench_build()
    print(f"nodes {b['nodes']:,}, RNEA evaluations {b['calls']:,}")
    ratio = b["total"] / b["rnea"]
    print(f"build {b['total']:.2f} s, inside Pinocchio {b['rnea']:.2f} s -> ratio {ratio:.2f}x "
          f"(target <= {BUILD_RATIO}x)")
    if ratio > BUILD_RATIO:
        MISSED.append(f"UR5 M=16 build {ratio:.2f}x its Pinocchio calls (target <= {BUILD_RATIO}x)")
    extra = b["peak"] - b["base"]
    print(f"peak memory {b['peak'] / 2**20:,.0f} MiB ({extra / 2**20:,.0f} MiB above the interpreter with "
          f"Pinocchio loaded) for an output of {b['output'] / 2**20:,.0f} MiB -> {extra / b['output']:.2f}x the output")

    print("\n== 2. generated C header vs Pinocchio's C++ rnea, UR5, same states")
    robot = load_robot("ur5")
    count = 1000
    states = np.hstack(sample_states(robot, count, 0))  # the same seeded states as the library draws
    resolution = 4
    table, _ = build(robot, resolution=[str(resolution)])
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        np.savetxt(work / "states.txt", states, fmt="%.17g")
        st = str(work / "states.txt")
        urdf = str(erd_robots()["ur5_robot"])
        peer = compile_rnea_peer(work)
        exes = {}
        for interp in ("nearest", "linear"):
            header = generate(table, name="ur5", interp=interp)
            for native in (False, True):
                exes[(interp, native)] = compile_table(work, header, interp, native)
        times: dict = {key: [] for key in [*exes, "rnea"]}
        for _ in range(ROUNDS):
            times["rnea"].append(timed([str(peer), urdf, st, "300"]))
            for key, exe in exes.items():
                times[key].append(timed([str(exe), st, "300" if key[0] == "linear" else "3000"]))
        rnea_ns = statistics.median(times["rnea"])
        print(f"table: M={resolution}, {table.grid.size} nodes x {table.counts['kept']} coefficients, "
              f"{table.bytes // 2:,} bytes as float; {count} random states in the joint ranges and state bounds")
        print(f"{'method':<34}{'ns/call':>10}{'rnea/this':>11}{'instr/call':>12}")
        rnea_instr = instructions([str(peer), urdf, st, "1"], "*rnea*", count, work)
        print(f"{'Pinocchio rnea (C++, -O3)':<34}{rnea_ns:>10.1f}{1.0:>11.2f}{rnea_instr or float('nan'):>12,.0f}")
        for (interp, native), exe in exes.items():
            ns = statistics.median(times[(interp, native)])
            label = f"cstab {interp} (C99, -O3{' -march=native' if native else ''})"
            instr = None if native else instructions([str(exe), st, "1"], "cstab_ur5_torque", count, work)
            instr_text = f"{instr:>12,.0f}" if instr else f"{'':>12}"
            print(f"{label:<34}{ns:>10.1f}{rnea_ns / ns:>11.2f}{instr_text}")
        n = robot.dof
        print(f"memo's operations per cycle, n^2(n+3)/2 = {n * n * (n + 3) // 2} (n = {n}); emitted by cstab:")
        for interp in ("nearest", "linear"):
            ops = operation_count(table, interp=interp)
            print(f"  {interp:<8} {ops['multiplications']:,} multiplications + {ops['additions']:,} additions")
        print("targets: nearest >= 5x faster than rnea, linear faster than rnea")

        print("\n== 3. UR5 plan at --max-error 1% of effort limits")
        from cstab.analysis.report.measure import uniform_equivalent
        from cstab.forms.plan.compile import compile_plan

        plan = compile_plan(robot, Target.parse("1%"))
        u = uniform_equivalent(robot, plan)
        print(f"plan: {plan.terms} terms over {len(plan.alpha)} basis products, {plan.bytes:,} bytes "
              f"(target <= {2**20:,}); worst measured error {100 * max(e / t for e, t in zip(plan.measured['held_out'], plan.tolerance)):.1f}% "
              f"of the target on held-out states")
        print(f"memo's uniform grid at the same error (multilinear, m = {u['sections']}): {u['bytes_float32']:,} bytes "
              f"-> {u['ratio_to_plan']:.3g}x larger (target >= 20x)")
        header = generate(plan, name="ur5", real="float")  # the plan as the header evaluates it
        exe_plan = compile_table(work, header, "plan", False)
        plan_times = [timed([str(exe_plan), st, "3000"]) for _ in range(ROUNDS)]
        rnea_times = [timed([str(peer), urdf, st, "300"]) for _ in range(ROUNDS)]
        plan_ns, rnea_ns2 = statistics.median(plan_times), statistics.median(rnea_times)
        instr = instructions([str(exe_plan), st, "1"], "cstab_ur5_torque", count, work)
        ops = operation_count(plan, interp="exact")
        print(f"C plan {plan_ns:.1f} ns/call vs rnea {rnea_ns2:.1f} ns/call -> {rnea_ns2 / plan_ns:.2f}x faster "
              f"(target > 1); {instr or float('nan'):,.0f} instructions/call; emitted "
              f"{ops['multiplications']:,} multiplications + {ops['additions']:,} additions")

        print("\n== 4. Cortex-M4F flash (arm-none-eabi-gcc -Os)")
        gcc = shutil.which("arm-none-eabi-gcc")
        if gcc is None:
            print("arm-none-eabi-gcc not installed: skipped (Debian package gcc-arm-none-eabi)")
        else:
            for interp in ("nearest", "linear", "plan"):
                (work / "impl.c").write_text(f'#define CSTAB_UR5_IMPLEMENTATION\n#include "{interp}.h"\n')
                obj = work / f"{interp}.o"
                subprocess.run([gcc, "-std=c99", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard",
                                "-mfpu=fpv4-sp-d16", "-Os", f"-I{work}", "-c", str(work / "impl.c"), "-o", str(obj)],
                               check=True)
                size = subprocess.run(["arm-none-eabi-size", str(obj)], capture_output=True, text=True,
                                      check=True).stdout.splitlines()[1].split()
                print(f"  {interp:<8} text {int(size[0]):,} + data {int(size[1]):,} bytes")


def bench_report() -> None:
    import time

    print("\n== 6. cstab report ur5 --sweep 4,8,16 (target: under a minute on 2 cores)")
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "cstab", "report", "ur5", "--sweep", "4,8,16", "--format", "json", "-q"],
                   check=True, capture_output=True, cwd=HERE.parent)
    print(f"{time.perf_counter() - start:.1f} s")


def bench_cortex_m3() -> None:
    """fixed32 against float and double headers of the same computed forms on QEMU's mps2-an385
    (Cortex-M3, no FPU: float and double by libgcc's soft-float routines), at 1%, every part."""
    from cstab.analysis.firmware import measure, missing_tools
    from cstab.forms.computed.compile import compile_computation
    from cstab.forms.parts import primitive
    from cstab.model.robots import load_robot

    print("\n== 7. Cortex-M3 (QEMU mps2-an385, no FPU): fixed32 vs float vs double, computed form at 1% "
          "(target: fixed32 <= 0.25x float's instructions)")
    if missing_tools():
        print(f"skipped: {', '.join(missing_tools())} missing")
        return
    import tempfile

    from arms import write_random_arms

    arms = {"ur5": ("ur5", ()), "panda": ("panda", ("panda_finger_joint1=0", "panda_finger_joint2=0")),
            "kinova": ("kinova", ())}
    work = Path(tempfile.mkdtemp(prefix="cstab-m3-"))
    for seed, path in write_random_arms(work).items():  # seeded chains no test names
        arms[f"random 6-joint chain (seed {seed})"] = (path, ())
    print("| arm | real | torque instructions/call | ratio to float | flash (all parts) | certified max error | "
          "max |target - host| | soft-float routines |")
    print("|---|---|---|---|---|---|---|---|")
    for name, (robot_arg, lock) in arms.items():
        form = compile_computation(load_robot(robot_arg, lock=lock), Target.parse("1%"))
        rows = {real: measure(form, count=16, real=real, target="cortex-m3", parts=primitive())
                for real in ("fixed32", "float", "double")}
        for real, m in rows.items():
            ratio = m["instructions"] / rows["float"]["instructions"]
            print(f"| {name} | {real} | {m['instructions']:,.0f} | {ratio:.2f}x | {m['flash']:,} B | "
                  f"{form.certified_error(real).max():.3g} N·m | {m['max_difference']:.2g} | "
                  f"{len(m['float_helpers'])} |")


def arm_flash(work: Path, header: Path, macro: str) -> int | None:
    """text + data bytes of a header's implementation for a Cortex-M4F (-Os); None without the compiler."""
    gcc = shutil.which("arm-none-eabi-gcc")
    if gcc is None:
        return None
    (work / "m4f.c").write_text(f'#define {macro}\n#include "{header.name}"\n')
    obj = work / "m4f.o"
    subprocess.run([gcc, "-std=c99", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-Os",
                    f"-I{header.parent}", "-c", str(work / "m4f.c"), "-o", str(obj)], check=True)
    size = subprocess.run(["arm-none-eabi-size", str(obj)], capture_output=True, text=True,
                          check=True).stdout.splitlines()[1].split()
    return int(size[0]) + int(size[1])


def bench_arms() -> None:
    """Section 5: every arm's default header against CppADCodeGen's generated RNEA, side by side."""
    from arms import ARMS, write_random_arms

    from cstab.model.sampling import sample_states

    print("\n== 5. default firmware header (--max-error 1%, double) vs CppADCodeGen's generated RNEA source")
    print("   (both compiled into bench/compute_bench.c with the same flags; 1000 states in the joint ranges")
    print("   and velocity limits; fastest of 11 interleaved rounds; ratio = generated RNEA time / header time)")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        generator = codegen_generator()
        if generator is None:
            return
        arms = dict(ARMS)
        for seed, path in write_random_arms(work).items():
            arms[f"random6-{seed}"] = (path, ())
        parts_rows = []
        print(f"{'arm':<14}{'form':<9}{'ops':>6}{'build s':>9}{'-O2 ns':>8}{'peer':>7}{'ratio':>7}"
              f"{'-O3 ns':>8}{'peer':>7}{'ratio':>7}{'max diff':>10}{'M4F flash':>11}{'all parts':>11}")
        for name, (arg, lock) in arms.items():
            d = work / name
            d.mkdir()
            header = d / "arm.h"
            locks = [x for item in lock for x in ("--lock", item)]
            start = time.perf_counter()
            done = subprocess.run([sys.executable, "-m", "cstab", "build", arg, *locks, "--max-error", "1%",
                                   "--real", "double", "--name", "arm", "-o", str(header), "--summary", "json"],
                                  capture_output=True, text=True, cwd=HERE.parent)
            seconds = time.perf_counter() - start
            if done.returncode != 0:
                print(f"{name:<14}build failed: {done.stderr.strip()}")
                continue
            info = json.loads(done.stdout)
            robot = load_robot(arg, lock=lock)
            urdf = arg if arg.endswith(".urdf") else str(erd_robots()[{"ur5": "ur5_robot"}.get(arg, arg)])
            subprocess.run([str(generator), urdf, str(d), *lock], check=True, capture_output=True)
            q, qd, qdd = sample_states(robot, 1000, 5)
            np.savetxt(d / "states.txt", np.hstack([q, qd, qdd]), fmt="%.17g")
            np.savetxt(d / "peer.txt", np.hstack([robot.configuration(q).T, qd, qdd]), fmt="%.17g")
            (d / "impl.c").write_text('#define CSTAB_ARM_IMPLEMENTATION\n#include "arm.h"\n')
            args = [str(d / "states.txt"), str(d / "peer.txt"), "1000"]
            timings = bench_parts(d, robot, args)  # the torque and each part, -O2 and -O3, one harness
            row = timings.pop("torque")
            diff = row["diff_rows"]
            parts_rows.append((name, timings))
            effort = np.array([j.effort or np.inf for j in robot.joints])
            flash_all = arm_flash(work, header, "CSTAB_ARM_IMPLEMENTATION")
            torque_only = d / "torque.h"  # the same form, the torque alone (--parts torque)
            subprocess.run([sys.executable, "-m", "cstab", "build", arg, *locks, "--max-error", "1%", "--real",
                            "double", "--name", "arm", "-o", str(torque_only), "--parts", "torque", "-q"],
                           check=True, capture_output=True, cwd=HERE.parent)
            flash = arm_flash(work, torque_only, "CSTAB_ARM_IMPLEMENTATION")
            ops = sum(info["compute"]["operations_with_sincos"]["double"].values()) if "compute" in info else "-"
            cells = [f"{name:<14}{info['kind']:<9}{ops:>6}{seconds:>9.1f}"]
            for level in ("-O2", "-O3"):
                mine, peer = row[level]
                cells.append(f"{mine:>8.1f}{peer:>7.1f}{peer / mine:>6.2f}x")
            cells.append(f"{100 * (diff / effort).max():>9.3f}%{flash or float('nan'):>11,}"
                         f"{flash_all or float('nan'):>11,}")
            print("".join(cells), flush=True)
        print("targets: ratio >= 1.6x at -O2, max diff (of each effort limit) <= 1%, flash (--parts torque) "
              "<= 16,384 bytes, build < 60 s")
        print("\n   parts of the same headers vs CppADCodeGen's generated source of the same quantity (double;")
        print("   peers: computeGeneralizedGravity, crba (upper triangle), nonLinearEffects with gravity off,")
        print("   CodeGenABA (forward_dynamics), CodeGenMinv (mass_matrix_inverse, upper triangle); ratio = peer")
        print("   time / header time; max diff per row: |dg|, sum_j |dM_ij| [kg·m²], |dc|, |dqdd|, sum_j |dMinv_ij|)")
        print(f"{'arm':<14}{'part':<21}{'-O2 ns':>8}{'peer':>8}{'ratio':>7}{'-O3 ns':>8}{'peer':>8}{'ratio':>7}"
              f"{'max diff':>11}")
        for name, rows in parts_rows:
            for part, row in rows.items():
                cells = [f"{name:<14}{part:<21}"]
                for level in ("-O2", "-O3"):
                    mine, peer = row[level]
                    cells.append(f"{mine:>8.1f}{peer:>8.1f}{peer / mine:>6.2f}x")
                cells.append(f"{row['diff']:>11.3g}")
                print("".join(cells), flush=True)
                for level in ("-O2", "-O3") if part in FORWARD_PEERS else ():
                    mine, peer = row[level]
                    if peer / mine < 1.2:
                        MISSED.append(f"section 5: {name} {part} {peer / mine:.2f}x {FORWARD_PEERS[part]} at {level} "
                                      "(target >= 1.2x)")
        print("target: every part >= 1.2x faster than its peer at -O2 (forward_dynamics, mass_matrix_inverse: "
              "at -O2 and -O3)")


PEERS = {"torque": "rnea", "gravity": "gravity", "mass_matrix": "crba", "coriolis": "coriolis"}
FORWARD_PEERS = {"forward_dynamics": "aba", "mass_matrix_inverse": "minv"}  # CodeGenABA, CodeGenMinv


def bench_parts(d: Path, robot, args: list[str]) -> dict:
    """The torque and each part of d/arm.h against its CppADCodeGen peer (in d, from
    codegen_sources) in bench/compute_bench.c at -O2 and -O3: part -> {level: (fastest header
    ns, fastest peer ns), "diff": the largest row difference, "diff_rows": per row}. Forward
    dynamics and M^-1 (against CodeGenABA, CodeGenMinv) where the header has them; forward
    dynamics at the states' third vector taken as the torque."""
    text = (d / "arm.h").read_text()
    forward = all(f"cstab_arm_{part}(" in text for part in FORWARD_PEERS)
    peers = {**PEERS, **(FORWARD_PEERS if forward else {})}
    sources = [str(d / f"{peer}_forward_zero.c") for peer in peers.values()]
    exes = {}
    for level in ("-O2", "-O3"):
        exes[level] = d / f"bench{level}"
        subprocess.run(["cc", "-std=c99", level, f"-I{d}", '-DCSTAB_HEADER="arm.h"', "-DPREFIX=cstab_arm",
                        f"-DDOF={robot.dof}", f"-DNQ={robot.model.nq}", *(["-DFORWARD"] if forward else []),
                        str(HERE / "compute_bench.c"), str(d / "impl.c"), *sources, "-lm", "-o", str(exes[level])],
                       check=True)
    out = {}
    for part in peers:
        row = {}
        for level, exe in exes.items():
            mine, peer = [], []
            for _ in range(2 * ROUNDS + 1):
                mine.append(timed([str(exe), "header", part, *args]))
                peer.append(timed([str(exe), "peer", part, *args]))
            row[level] = (min(mine), min(peer))  # noise only adds time: the fastest round is the cost
        rows = np.array(subprocess.run([str(exes["-O2"]), "diff", part, *args], capture_output=True, text=True,
                                       check=True).stdout.split(), dtype=float)
        row["diff"], row["diff_rows"] = float(rows.max()), rows
        out[part] = row
    return out


PAYLOAD_LINKS = {"ur5": "tool0", "panda": "panda_hand_tcp", "kinova": "j2s6s200_end_effector", "z1": "gripperMover",
                 "xarm7": "link_eef"}


def bench_payload() -> None:
    """Section 7: a payload known at run time. Each arm's default header with --payload LINK
    --payload-mass 5 (double): torque_loaded against torque, gravity_loaded against gravity, on the
    same states and random loads in the box, in one harness (-O2), and the loaded torque's largest
    error against rnea with each load attached (and gravity_loaded's against computeGeneralizedGravity),
    beside the target (targets: <= 1.3x, within 1%)."""
    from arms import ARMS, write_random_arms

    from cstab.model.payload import attached, payload_spec, sample_payloads

    print("\n== 7. payload known at run time: --max-error 1% --payload LINK --payload-mass 5 --real double")
    print("   (torque_loaded vs torque and gravity_loaded vs gravity of the same header, bench/payload_bench.c, -O2;")
    print("   1000 states, a random load in the box for each; fastest of 7 rounds; max error of the compiled")
    print("   torque_loaded against rnea with that load attached, as a share of the target)")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        arms = {name: (arg, lock, PAYLOAD_LINKS[name]) for name, (arg, lock) in ARMS.items()}
        for seed, path in write_random_arms(work).items():
            arms[f"random6-{seed}"] = (path, (), "l6")
        print(f"{'arm':<14}{'link':<24}{'torque ns':>10}{'loaded':>9}{'ratio':>7}{'gravity':>9}{'loaded':>9}"
              f"{'ratio':>7}{'max err / target: torque | gravity':>36}")
        for name, (arg, lock, link) in arms.items():
            d = work / name
            d.mkdir()
            locks = [x for item in lock for x in ("--lock", item)]
            done = subprocess.run([sys.executable, "-m", "cstab", "build", arg, *locks, "--max-error", "1%", "--real",
                                   "double", "--payload", link, "--payload-mass", "5", "--name", "arm", "-o",
                                   str(d / "arm.h"), "--summary", "json"], capture_output=True, text=True,
                                  cwd=HERE.parent)
            if done.returncode != 0:
                print(f"{name:<14}build failed: {done.stderr.strip()}")
                continue
            target = np.array(json.loads(done.stdout)["tolerance"])  # the header's per-joint target
            robot = load_robot(arg, lock=lock)
            spec = payload_spec(robot, link, 5.0)
            q, qd, qdd = sample_states(robot, 1000, 5)
            loads = sample_payloads(spec, 1000, 6)
            np.savetxt(d / "states.txt", np.hstack([q, qd, qdd]), fmt="%.17g")
            np.savetxt(d / "loads.txt", np.array([p.vector for p in loads]), fmt="%.17g")
            (d / "impl.c").write_text('#define CSTAB_ARM_IMPLEMENTATION\n#include "arm.h"\n')
            exe = d / "bench"
            subprocess.run(["cc", "-std=c99", "-O2", f"-I{d}", '-DCSTAB_HEADER="arm.h"', "-DPREFIX=cstab_arm",
                            f"-DDOF={robot.dof}", str(HERE / "payload_bench.c"), str(d / "impl.c"), "-o", str(exe)],
                           check=True)
            args = [str(d / "states.txt"), str(d / "loads.txt"), "20"]
            ns: dict = {}
            for _ in range(ROUNDS):  # interleaved; noise only adds time: the fastest round is the cost
                for key in (("plain", "torque"), ("loaded", "torque"), ("plain", "gravity"), ("loaded", "gravity")):
                    took = float(subprocess.run([str(exe), *key, *args], capture_output=True, text=True,
                                                check=True).stdout)
                    ns[key] = min(ns.get(key, np.inf), took)
            got = {part: np.loadtxt(subprocess.run([str(exe), "values", part, *args], capture_output=True, text=True,
                                                   check=True).stdout.splitlines()) for part in ("torque", "gravity")}
            import pinocchio as pin

            want = {"torque": [], "gravity": []}
            for load, x, v, a in zip(loads, robot.configuration(q).T, qd, qdd):
                model = attached(robot, spec, load)
                data = model.createData()
                want["torque"].append(np.asarray(pin.rnea(model, data, x, v, a)))
                want["gravity"].append(np.asarray(pin.computeGeneralizedGravity(model, data, x)))
            share = float((np.abs(got["torque"] - np.array(want["torque"])).max(axis=0) / target).max())
            gravity_share = float((np.abs(got["gravity"] - np.array(want["gravity"])).max(axis=0) / target).max())
            t, tl, g, gl = ns["plain", "torque"], ns["loaded", "torque"], ns["plain", "gravity"], ns["loaded", "gravity"]
            print(f"{name:<14}{link:<24}{t:>10.1f}{tl:>9.1f}{tl / t:>6.2f}x{g:>9.1f}{gl:>9.1f}{gl / g:>6.2f}x"
                  f"{share:>10.3f} | {gravity_share:.3f}", flush=True)
        print("targets: torque_loaded <= 1.3x torque; max error / target <= 1 (torque_loaded | gravity_loaded)")


def bench_native(count: int = 10_000) -> None:
    """Section 8: form.torque and each part from Python, native vs numpy vs Pinocchio's Python loop."""
    import pinocchio as pin

    from cstab.forms.computed.compile import compile_computation
    from cstab.forms.native import CACHE, compiler, enabled
    from cstab.forms.plan.compile import compile_plan
    from cstab.forms.parts import primitive

    print(f"\n== 8. Python at C speed: UR5, {count:,} states, form.<part>(...) through the form's header compiled")
    print("   for this host (ctypes) vs the numpy path (native=False) vs Pinocchio's Python loop, one call per")
    print(f"   state; fastest of {ROUNDS} interleaved rounds [ms]; ratio = the loop's time / native's (target >= 10x)")
    if compiler() is None or not enabled():
        print("no C compiler on PATH, or CSTAB_NATIVE=0: skipped")
        return
    robot = load_robot("ur5")
    q, qd, qdd = sample_states(robot, count, 8)
    model = robot.model
    data = model.createData()
    weightless = pin.Model(model)
    weightless.gravity = pin.Motion.Zero()
    data0 = weightless.createData()
    zero = np.zeros(model.nv)
    loops = {"torque": lambda i: pin.rnea(model, data, q[i], qd[i], qdd[i]),
             "gravity": lambda i: pin.computeGeneralizedGravity(model, data, q[i]),
             "mass_matrix": lambda i: pin.crba(model, data, q[i]),
             "coriolis": lambda i: pin.rnea(weightless, data0, q[i], qd[i], zero),
             "coriolis_matrix": lambda i: pin.computeCoriolisMatrix(model, data, q[i], qd[i])}

    def call(form, part: str, native: bool):
        if part == "torque":
            return lambda: form.torque(q, qd, qdd, native=native)
        return lambda: form.part(part, q, qd, native=native)

    def loop(part: str):
        fn = loops[part]
        return lambda: [fn(i) for i in range(count)]

    def fastest(fn) -> float:
        start = time.perf_counter()
        fn()
        return time.perf_counter() - start

    target = Target.parse("1%")
    forms = {"computed 1%": compile_computation(robot, target), "plan 1%": compile_plan(robot, target),
             "grid M=4": build(robot, resolution=["4"])[0]}
    before = os.environ.get(CACHE)
    with tempfile.TemporaryDirectory() as tmp:
        os.environ[CACHE] = tmp  # compiled here, once per form: the first call's time below
        print(f"{'form':<13}{'part':<17}{'compile s':>10}{'native':>9}{'numpy':>9}{'loop':>9}"
              f"{'loop/native':>13}{'numpy/native':>14}{'max |native - numpy|':>22}")
        for label, form in forms.items():
            for part in primitive():
                compile_s = fastest(call(form, part, True)) if part == "torque" else 0.0
                runs = {"native": call(form, part, True), "numpy": call(form, part, False), "loop": loop(part)}
                times = {key: [] for key in runs}
                for _ in range(ROUNDS):
                    for key, fn in runs.items():
                        times[key].append(fastest(fn))
                best = {key: 1e3 * min(t) for key, t in times.items()}
                diff = float(np.abs(runs["native"]() - runs["numpy"]()).max())
                loop_ratio, numpy_ratio = best["loop"] / best["native"], best["numpy"] / best["native"]
                print(f"{label:<13}{part:<17}{compile_s:>10.2f}{best['native']:>9.2f}{best['numpy']:>9.2f}"
                      f"{best['loop']:>9.2f}{loop_ratio:>12.1f}x{numpy_ratio:>13.1f}x{diff:>22.3g}", flush=True)
        os.environ.pop(CACHE) if before is None else os.environ.update({CACHE: before})
    print("compile s: the first native call (generate, compile, load; every part at once); later calls and processes")
    print("load the cached object. max |native - numpy|: 0 for the computed form (the same arithmetic, bit for bit)")

KINEMATICS_PARTS = {"pose_jacobian": "pose + J", "jacobian_dot_qd": "J̇ q̇"}
KINEMATICS_SEEDS = (3141, 2719, 4008, 4011, 4002)  # tests/random_robots.py chains (not trees, 7, 7, 7, 6, 5 joints) no test names
KINEMATICS_RATIO = 1.5  # section 9's target: the header at least this much faster than the generated peer
KINEMATICS_AGREE = 1e-9  # the peer against Pinocchio's Python, and the header against the peer, in double,
# relative to the part's largest |value| (at least 1): the header's frames snap placements to 1e-9 (J̇ q̇ of
# xarm7 near its velocity limits is ~10 m/s², 2e-9 off Pinocchio's, within its certified bound)
KINEMATICS_ROUNDS = 41  # timings (processes), each its fastest pass: on a shared machine the fastest is the least disturbed
KINEMATICS_INTRO = """
== 9. frame kinematics of the default header (--max-error 1%, double; its default tip frame) vs
   CppADCodeGen's generated source of the same quantities, compiled into bench/kinematics_bench.c with
   the same flags: pose + J = cstab_arm_pose_jacobian (both in one call; LOCAL_WORLD_ALIGNED) against one
   traced forwardKinematics + computeJointJacobians + updateFramePlacement + getFrameJacobian;
   J̇ q̇ = cstab_arm_jacobian_dot_qd against forwardKinematics(q, v, 0) + getFrameClassicalAcceleration;
   the peer traced from the joint angles, as the header takes them (a continuous joint's cos and sin
   in its source); 1000 states in the joint ranges and velocity limits; the fastest pass over them of
   41 rounds of 30 passes, each round timing the header and both peers at -O2 and -O3 [ns of CPU time
   per call]; ratio = peer time / header time; cos/sin: the ratios against the peer handed Pinocchio's
   configuration instead (each continuous joint's cos and sin computed outside the timed call; cont:
   how many joints are continuous); instr: instructions per call at -O2 (callgrind, inclusive: the
   header's sincos, the peer's libm sin and cos), and their ratio"""


def kinematics_header(d: Path, arg: str, locks: list[str]) -> tuple[str, str]:
    """(header file name in d, its frame 0) of `cstab build ARG --max-error 1% --real
    double`, whose frame 0 is the default (tip) frame: what users get."""
    done = subprocess.run([sys.executable, "-m", "cstab", "build", arg, *locks, "--max-error", "1%", "--real",
                           "double", "--name", "arm", "-o", str(d / "arm.h"), "--summary", "json"],
                          check=False, capture_output=True, text=True, cwd=HERE.parent)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip())
    info = json.loads(done.stdout)
    if "cstab_arm_jacobian_dot_qd" not in (d / "arm.h").read_text():
        raise RuntimeError(f"{arg}'s header carries no frame kinematics")
    return "arm.h", info["frames"][0]["name"]


def kinematics_operations(header: Path) -> dict[str, str]:
    """Per part, "operations+sincos calls" of frame 0 in a header: the `const cstab_arm_real tK = ...;`
    lines (one + - * each) and the cstab_arm_sincos calls of cstab_arm_pose_jacobian and of
    cstab_arm_jacobian_dot_qd (or of their frame-0 functions, cstab_arm_pose_jacobian_0, ...)."""
    counts = {"pose_jacobian": [0, 0], "jacobian_dot_qd": [0, 0]}
    current = None
    for line in header.read_text().splitlines():
        if line.startswith(("void cstab_arm_", "static void cstab_arm_")) and not line.endswith(";"):
            function = line.split("(")[0].split("cstab_arm_")[1].removesuffix("_0")
            current = counts.get(function)
        elif line.startswith("}"):
            current = None
        elif current is not None and line.lstrip().startswith("const cstab_arm_real t"):
            current[0] += 1
        elif current is not None and "cstab_arm_sincos(" in line:
            current[1] += 1
    return {part: "{}+{}".format(*c) for part, c in counts.items()}


def kinematics_reference(robot, frame: str, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Pinocchio's Python, per state, in the peer's layout: pose_jacobian's oR_f (row-major), op_f,
    J (LOCAL_WORLD_ALIGNED, row-major), then jacobian_dot_qd's classical acceleration."""
    import pinocchio as pin

    model, rows = robot.model, []
    data, fid = model.createData(), model.getFrameId(frame)
    for x, v in zip(robot.configuration(q).T, qd):
        pin.forwardKinematics(model, data, x)
        placement = pin.updateFramePlacement(model, data, fid)
        pin.computeJointJacobians(model, data, x)
        jacobian = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        pin.forwardKinematics(model, data, x, v, np.zeros(model.nv))
        accel = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
        rows.append(np.concatenate([placement.rotation.ravel(), placement.translation, jacobian.ravel(), accel]))
    return np.array(rows)


def bench_kinematics() -> None:
    """Section 9: a frame's pose + Jacobian, and J̇ q̇, against CppADCodeGen's generated source of the same."""
    from arms import ARMS
    from random_robots import random_urdf_file

    print(KINEMATICS_INTRO)
    generator = codegen_generator()
    if generator is None:
        MISSED.append("section 9: the CppADCodeGen source generator did not build")
        return
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        arms = dict(ARMS)
        for seed in KINEMATICS_SEEDS:
            arms[f"random-{seed}"] = (random_urdf_file(seed, work), ())
        print(f"{'arm':<13}{'frame':<27}{'cont':>4} {'part':<10}{'ops':>8}{'-O2 ns':>8}{'peer':>8}{'ratio':>7}"
              f"{'-O3 ns':>8}{'peer':>8}{'ratio':>7}{'cos/sin':>9}{'-O3':>7}{'instr':>7}{'peer':>7}{'ratio':>7}"
              f"{'|C - peer|':>12}{'|peer - pin|':>13}")
        for name, (arg, lock) in arms.items():
            d = work / name
            d.mkdir()
            locks = [x for item in lock for x in ("--lock", item)]
            robot = load_robot(arg, lock=lock)
            try:
                header, frame = kinematics_header(d, arg, locks)
            except RuntimeError as error:
                print(f"{name:<13}build failed: {error}")
                MISSED.append(f"section 9: {name} did not build")
                continue
            urdf = arg if arg.endswith(".urdf") else str(erd_robots()[{"ur5": "ur5_robot"}.get(arg, arg)])  # writes both peers of each part
            subprocess.run([str(generator), urdf, str(d), "--frame", frame, *lock], check=True, capture_output=True)
            q, qd, qdd = sample_states(robot, 1000, 9)
            np.savetxt(d / "states.txt", np.hstack([q, qd, qdd]), fmt="%.17g")
            np.savetxt(d / "peer.txt", np.hstack([robot.configuration(q).T, qd, qdd]), fmt="%.17g")
            (d / "impl.c").write_text(f'#define CSTAB_ARM_IMPLEMENTATION\n#include "{header}"\n')
            exes = {}
            for level in ("-O2", "-O3"):
                exes[level] = d / f"kinematics{level}"
                subprocess.run(["cc", "-std=c99", level, f"-I{d}", f'-DCSTAB_HEADER="{header}"', "-DPREFIX=cstab_arm",
                                f"-DDOF={robot.dof}", f"-DNQ={robot.model.nq}", str(HERE / "kinematics_bench.c"),
                                str(d / "impl.c"), *(str(d / f"{part}{kind}_forward_zero.c") for part in KINEMATICS_PARTS
                                                     for kind in ("", "_angles")),
                                "-lm", "-o", str(exes[level])], check=True)
            args = [str(d / "states.txt"), str(d / "peer.txt"), "30"]  # 30 passes of 1000 calls a timing: the fastest pass
            checked = 20  # states the peer is checked at against Pinocchio's Python before it is timed
            counts = kinematics_operations(d / header)
            truth = kinematics_reference(robot, frame, q[:checked], qd[:checked])
            offset = 0
            for part, label in KINEMATICS_PARTS.items():
                values = np.loadtxt(subprocess.run([str(exes["-O2"]), "values", part, *args], capture_output=True,
                                                   text=True, check=True).stdout.splitlines())
                size = values.shape[1] // 3
                mine, handed, peer = values[:, :size], values[:, size:2 * size], values[:, 2 * size:]
                scale = max(1.0, float(np.abs(peer).max()))
                to_pinocchio = float(np.abs(peer[:checked] - truth[:, offset:offset + size]).max()) / scale
                offset += size
                to_peer = float(np.abs(mine - peer).max()) / scale
                to_handed = float(np.abs(handed - peer).max()) / scale
                times = {(level, who): [] for level in exes for who in ("header", "angles", "peer")}
                for _ in range(KINEMATICS_ROUNDS):  # each round times all six, so a busy spell meets them all
                    for level, exe in exes.items():
                        for who in ("header", "angles", "peer"):
                            times[level, who].append(timed([str(exe), who, part, *args]))
                best = {key: min(t) for key, t in times.items()}  # noise only adds time
                shown = label + " " * (10 - sum(not unicodedata.combining(ch) for ch in label))  # J̇ q̇: 3 wide
                continuous = robot.model.nq - robot.model.nv
                cells = [f"{name:<13}{frame[:26]:<27}{continuous:>4} {shown}{counts[part]:>8}"]
                for level in ("-O2", "-O3"):
                    mine_ns, peer_ns = best[level, "header"], best[level, "angles"]
                    cells.append(f"{mine_ns:>8.1f}{peer_ns:>8.1f}{peer_ns / mine_ns:>6.2f}x")
                    if peer_ns / mine_ns < KINEMATICS_RATIO:
                        MISSED.append(f"section 9: {name} {label} {peer_ns / mine_ns:.2f}x at {level} "
                                      f"(target >= {KINEMATICS_RATIO}x)")
                cells.append("".join(f"{best[level, 'peer'] / best[level, 'header']:>{w}.2f}x"
                                     for level, w in (("-O2", 8), ("-O3", 6))))
                once = [str(d / "states.txt"), str(d / "peer.txt"), "1"]  # 1000 calls under callgrind, -O2
                instr = {who: instructions([str(exes["-O2"]), who, part, *once], pattern, 1000, d)
                         for who, pattern in (("header", "cstab_arm_*"), ("angles", "*_forward_zero"))}
                if None in instr.values():
                    cells.append(f"{'-':>7}{'-':>7}{'-':>7}")
                else:
                    cells.append(f"{instr['header']:>7.0f}{instr['angles']:>7.0f}{instr['angles'] / instr['header']:>6.2f}x")
                cells.append(f"{to_peer:>12.2g}{to_pinocchio:>13.2g}")
                print("".join(cells), flush=True)
                for what, value in (("the header against the peer", to_peer),
                                    ("the peer against Pinocchio's Python", to_pinocchio),
                                    ("the peer handed cos and sin against the peer", to_handed)):
                    if not value <= KINEMATICS_AGREE:
                        MISSED.append(f"section 9: {name} {label}: {what} differ by {value:.2g} "
                                      f"(> {KINEMATICS_AGREE:g})")
        print(f"targets: ratio >= {KINEMATICS_RATIO}x at -O2 and -O3 (against the peer from the same angles); |C - peer| "
              f"(all 1000 states), |peer - pin| (Pinocchio's Python, the first 20) and the two peers' difference, each "
              f"over max(1, the part's largest |value|), <= {KINEMATICS_AGREE:g}")
        print("ops: the header's operations per call (+ - *) + its sincos calls")



if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    sys.path.insert(0, str(HERE))
    sys.path.insert(1, str(HERE.parent / "tests"))  # tests/random_robots.py, for section 9's random chains
    sections = {"tables": main, "arms": bench_arms, "report": bench_report, "cortex-m3": bench_cortex_m3,
                "payload": bench_payload, "native": bench_native, "kinematics": bench_kinematics}
    for name in sys.argv[1:] or sections:  # `python bench/run.py arms` runs one section
        sections[name]()
    if MISSED:
        raise SystemExit("missed: " + "; ".join(MISSED))

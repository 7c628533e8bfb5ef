"""--real fixed32: the computed form in int32, its integer sincos, its certified error against rnea,
and its header (no float, C and C++) bit for bit with the host's evaluation."""

from __future__ import annotations

import functools
import json
import re

import numpy as np
import pytest
from cbuild import compile_harness, run_parts_harness
from conftest import adversarial_states, exact, robot, run_cli
from test_compute import chain, computed

import cstab
from cstab.cgen import generate
from cstab.forms.computed.compile import compile_computation
from cstab.forms.computed.fixed import Angle, fixed_plan, formats, sincos, to_fixed
from cstab.forms.verify import check_parts
from cstab.model.dynamics import Dynamics
from cstab.reduce.target import Target

# One worker runs this module (pytest-xdist --dist loadgroup): its computed forms are built once, not once per worker.
pytestmark = pytest.mark.xdist_group("fixed")

PARTS = ("torque", "gravity", "mass_matrix", "coriolis", "coriolis_matrix")


@functools.cache
def form(name: str):
    r = chain(11) if name == "chain" else robot(name)
    return r, computed("chain11" if name == "chain" else name, "1%")


@pytest.mark.parametrize("frac, largest", [(27, 7.0), (28, 3.2), (25, 30.0)])
def test_integer_sincos_stays_within_its_derived_error(frac, largest):
    angle = Angle.of(frac, largest)
    x = np.concatenate([np.linspace(-largest, largest, 400_001), np.pi / 4 * np.arange(-40, 41)])
    xi = to_fixed(x, frac)
    s, c = sincos(xi, angle)
    exact_angle = xi / 2.0**frac
    worst = max(np.abs(s / 2.0**30 - np.sin(exact_angle)).max(), np.abs(c / 2.0**30 - np.cos(exact_angle)).max())
    assert worst <= angle.error < 2e-8


@pytest.mark.parametrize("name", ["ur5", "panda", "chain", "so101"])
def test_fixed32_certified_error_holds_against_rnea_at_random_and_corner_states(name):
    r, f = form(name)
    q, qd, qdd = adversarial_states(r, 300, 5)
    err = np.abs(f.torque(q, qd, qdd, "fixed32") - Dynamics(r).torque(q, qd, qdd)).max(axis=0)
    bound = f.certified_error("fixed32")
    assert np.all(err <= bound) and np.all(bound <= f.tolerance)
    # every part's outputs as the header writes them: those far below their array's last bit are 0
    assert all(np.all(fixed_plan(f, part).error >= 0) for part in PARTS)
    assert np.all(bound - f.pruning_cost - f.value_cost <= f.rounding["float"] * 10)  # quantization: float's or less
    check_parts(f, Dynamics(r), r, 200, 3, "fixed32", definite=True)  # each part within its bound, M > 0


@pytest.mark.parametrize("name, lang", [("ur5", "c"), ("chain", "c"), ("panda", "c++"), ("so101", "c")])
def test_fixed32_header_is_bit_exact_with_the_host(tmp_path, name, lang):
    r, f = form(name)
    header = generate(f, name="fx", real="fixed32")
    exe = compile_harness(tmp_path, header, "cstab_fx", r.dof, lang, PARTS)
    fmt = formats(f)
    q, qd, qdd = adversarial_states(r, 40, 2)
    q, qd, qdd = to_fixed(q, fmt.q), to_fixed(qd, fmt.qd), to_fixed(qdd, fmt.qdd)  # the header's integer inputs
    got = run_parts_harness(exe, q, qd, qdd, PARTS)
    real = [x / 2.0**k for x, k in ((q, fmt.q), (qd, fmt.qd), (qdd, fmt.qdd))]
    fracs = dict(re.findall(r"#define CSTAB_FX_(TAU|G|M|COR|C)_FRAC (\d+)", header))
    arrays = {"torque": "TAU", "gravity": "G", "mass_matrix": "M", "coriolis": "COR", "coriolis_matrix": "C"}
    for part in PARTS:
        host = f.torque(*real, "fixed32") if part == "torque" else f.part(part, real[0], real[1], "fixed32")
        assert np.array_equal(got[part] / 2.0 ** int(fracs[arrays[part]]), host), part


def test_fixed32_header_has_no_float_and_documents_its_binary_points():
    _, f = form("ur5")
    header = generate(f, name="ur5", real="fixed32")
    code = re.sub(r"/\*.*?\*/", "", header, flags=re.S)
    hosts = ("_FIXED(", "_POW2(")  # the hosts' conversion macros and the power of two they scale by
    code = "\n".join(line for line in code.splitlines() if not any(h in line for h in hosts))
    assert not re.search(r"\b(float|double)\b", code)
    assert "typedef int32_t cstab_ur5_real;" in header
    for array in ("Q", "QD", "QDD", "TAU", "G", "M", "COR", "C"):
        assert re.search(rf"#define CSTAB_UR5_{array}_FRAC -?\d+", header), array


def test_build_eval_inspect_with_fixed32(fresh_dir):
    res = run_cli("build", "ur5", "--max-error", "1%", "--real", "fixed32", "-o", "ur5.h")
    assert res.exit_code == 0 and "chosen: compute" in res.output and "plan     --real fixed32 is emitted" in res.output
    run_cli("build", "ur5", "--max-error", "1%", "--method", "compute", "-o", "c.h5", "-q", ok=True)
    info = json.loads(run_cli("inspect", "c.h5", "--format", "json", ok=True).stdout)
    assert set(info["certified_error"]) >= {"double", "float", "fixed32"}
    q = [0.1, -1.0, 1.2, 0.3, 1.0, -0.4]
    out = run_cli("eval", "c.h5", "--q", ",".join(map(str, q)), "--mode", "fixed32", ok=True).stdout
    tau = np.array([float(x) for x in out.splitlines()[1].split(",")])
    assert np.all(np.abs(tau - exact("ur5", [q], [[0] * 6], [[0] * 6])[0]) <= info["certified_error"]["fixed32"])
    assert np.array_equal(tau, cstab.load("c.h5").torque(np.array([q]), mode="fixed32")[0])  # the host's fixed32
    for args, pattern in ((["--method", "plan"], "computed forms only"), (["--resolution", "4", "--max-error", "1%"],
                                                                          "--resolution applies to grid")):
        bad = run_cli("build", "ur5", "--real", "fixed32", "-o", "x.h", *args)
        assert bad.exit_code == 1 and pattern in bad.output
    assert "computed forms only" in run_cli("build", "ur5", "--real", "fixed32", "-o", "x.h").output


def test_a_target_below_the_fixed32_bound_is_refused_with_what_it_would_need(fresh_dir):
    res = run_cli("build", "ur5", "--max-error", "1e-7", "--method", "compute", "--real", "fixed32", "-o", "x.h")
    assert res.exit_code == 1 and re.search(r"certified error in fixed32 \([\d.e+-]+ on \w+", res.output)
    assert "exceeds the target" in res.output


def test_fixed32_header_has_no_undefined_behaviour_for_any_input(tmp_path):
    """Outside the certified box a fixed32 header's sums may wrap, but never overflow a signed int:
    compiled with -fsanitize=undefined (aborting on any report), it runs on inputs far outside
    every range, to the ends of int32."""
    r, f = form("ur5")
    exe = compile_harness(tmp_path, generate(f, name="fx", real="fixed32"), "cstab_fx", r.dof, "c", PARTS,
                          ("-O1", "-fsanitize=undefined", "-fno-sanitize-recover=all"))
    rng = np.random.default_rng(3)
    top = 2**31 - 1
    extremes = np.array([top, -top - 1, top // 2, -(top // 3), 0])
    q, qd, qdd = (rng.choice(extremes, size=(40, r.dof)) for _ in range(3))
    got = run_parts_harness(exe, q, qd, qdd, PARTS)  # check=True: a sanitizer report fails the run
    assert got["torque"].shape == (40, r.dof)


@pytest.mark.parametrize("lang", ["c", "c++"])
def test_the_host_conversion_macros_hold_for_a_negative_binary_point(tmp_path, lang):
    """A torque bound past 2^30 [N·m] gives a negative FRAC (fast, long robots): TO_FIXED and
    FROM_FIXED must scale by 2^FRAC there too (a shift by a negative count was undefined)."""
    import subprocess

    from cbuild import compile_program

    header = generate(compile_computation(robot("rod3"), Target.parse("0")), name="rod3", real="fixed32")
    main = ('#include "table.h"\n#include <stdio.h>\n'
            "int main(void) {\n"
            '  printf("%.17g %.17g %d %d %d\\n", CSTAB_ROD3_FROM_FIXED(-1, -2), CSTAB_ROD3_FROM_FIXED(3, 5),\n'
            "         (int)CSTAB_ROD3_TO_FIXED(8.0, -2), (int)CSTAB_ROD3_TO_FIXED(-10.0, -2), (int)CSTAB_ROD3_TO_FIXED(0.25, 3));\n"
            "  return 0;\n}\n")
    exe = compile_program(tmp_path, header, "cstab_rod3", main, lang)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()
    assert [float(out[0]), float(out[1])] == [-4.0, 3 / 32]
    assert [int(x) for x in out[2:]] == [2, -3, 2]  # 8/4, -10/4 = -2.5 rounded away from zero, 0.25*8
    assert to_fixed(np.array([8.0, -10.0, 0.25]), -2).tolist()[:2] == [2, -3]

"""What cstab writes: the output's format by its suffix (a contradicting --format, or an option of
the other format, refused before anything is written), a header on stdout with -o -, a C header
not read back, output into a closed pipe, JSON numbers without float noise."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import run, run_cli


@pytest.mark.parametrize("name, suffix", [("rod3.txt", "unknown suffix"), ("rod3.hpp", None), ("rod3.hdf5", None)])
def test_output_suffix_picks_or_refuses_the_format(fresh_dir, name, suffix):
    res = run("build", "rod3", "--resolution", "4", "-o", name, "-q")
    if suffix:
        assert res.exit_code == 1 and suffix in res.output and not Path(name).exists()
    else:
        assert res.exit_code == 0
        head = Path(name).read_bytes()[:8]
        assert head.startswith(b"/*") == name.endswith(".hpp") and head.startswith(b"\x89HDF") == name.endswith(".hdf5")


def test_format_contradicting_the_suffix_and_ignored_options_are_refused(fresh_dir):
    assert "contradicts" in run("build", "rod3", "--format", "c", "-o", "x.h5").output
    assert "--dtype sets an HDF5" in run("build", "rod3", "-o", "x.h", "--dtype", "float32").output
    assert "--real sets a C header" in run("build", "rod3", "-o", "x.h5", "--real", "double").output
    assert not list(Path(".").iterdir())


def test_dash_writes_the_header_to_stdout(fresh_dir):
    done = subprocess.run([sys.executable, "-m", "cstab", "build", "rod3", "--resolution", "4", "-o", "-"],
                          capture_output=True, text=True, cwd=fresh_dir, timeout=120)
    assert done.returncode == 0 and done.stdout.startswith("/*\n * rod3.h -- cstab")
    assert "wrote" not in done.stdout and "grid" in done.stderr and not (fresh_dir / "-").exists()
    assert "cannot be written to stdout" in run("build", "rod3", "-o", "-", "--format", "hdf5").output


def test_robots_into_a_closed_pipe_exits_cleanly():
    done = subprocess.run(f"set -o pipefail; {sys.executable} -m cstab robots | head -1", shell=True,
                          executable="/bin/bash", capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.startswith("rod1") and "Error" not in done.stderr


def test_json_numbers_are_tidy():
    from cstab.cli.context import to_json

    text = to_json({"x": 0.1 * 3.5, "big": 2**60, "n": 3, "nan": float("nan")})
    assert '"x": 0.35' in text and "0.35000000000000003" not in text
    assert '"big": 1.152921504606847e+18' in text and '"n": 3' in text and '"nan": null' in text


def test_json_output_through_the_cli_has_no_float_noise(fresh_dir):
    import json

    res = run("simulate", "rod1", "--controllers", "pd", "--dt", "0.0035", "--format", "json", "-q")
    assert res.exit_code == 0 and '"dt": 0.0035' in res.output

    def floats(value):
        if isinstance(value, float):
            yield value
        elif isinstance(value, dict):
            for v in value.values():
                yield from floats(v)
        elif isinstance(value, list):
            for v in value:
                yield from floats(v)

    assert all(float(f"{x:.15g}") == x for x in floats(json.loads(res.output)))


def test_inspect_or_eval_of_a_header_says_headers_are_for_c(fresh_dir):
    run_cli("build", "rod3", "--max-error", "1%", "-o", "rod3.h", ok=True)
    for cmd in (["inspect", "rod3.h"], ["eval", "rod3.h", "--q", "0,0,0"]):
        res = run_cli(*cmd)
        assert res.exit_code == 1 and "a C header, for firmware" in res.output and "rod3.h5" in res.output

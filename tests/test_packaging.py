"""A normal (non-editable) install carries the built-in robots and the schemas."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile

import pytest


@pytest.mark.slow
def test_wheel_install_finds_package_data(tmp_path):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(wheels), root],
                   check=True, timeout=300)
    (wheel,) = wheels.glob("cstab-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for expected in ("cstab/robots/rod3.urdf.in", "cstab/robots/rod3.toml", "cstab/schemas/table.schema.json",
                     "cstab/schemas/compute.schema.json", "cstab/templates/compact.c.in",
                     "cstab/firmware_example/main.c", "cstab/firmware_example/Makefile"):
        assert expected in names
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-compile", "--quiet", "--target", str(target), str(wheel)],
                   check=True, timeout=300)
    env = dict(os.environ, PYTHONPATH=str(target))
    code = ("import cstab, cstab.resources as r; from cstab.model.robots import load_robot;"
            "assert 'site' in cstab.__file__; print(r.data_dir('schemas'));"
            "assert (r.data_dir('firmware_example') / 'main.c').is_file();"
            "print(load_robot('rod3').dof)")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert str(target) in done.stdout and done.stdout.strip().endswith("3")

"""The `cstab` command line, after rasterio's `rio`: main.py holds the group and the exit codes,
options.py every option, and one module per command calls the library and prints.

Library errors become click errors only at this boundary (context.library_errors).
"""

from __future__ import annotations

from . import build, evaluate, excite, fit, gains, inspect, report, robots, simulate
from .main import cli, main

for _command in (robots.robots, build.build, excite.excite, fit.fit, inspect.inspect, evaluate.eval_, report.report,
                 simulate.simulate, gains.gains):
    cli.add_command(_command)

__all__ = ["cli", "main"]

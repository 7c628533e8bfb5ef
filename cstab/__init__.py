"""cstab: configuration-space tables for robot inverse dynamics (Horn & Raibert, 1977)."""

from __future__ import annotations

from .version import __version__

from .errors import CstabError, OptionError, OutputError, RobotError, TableError  # noqa: E402


def load(path):
    """Read a table written by `cstab build` (HDF5): `cstab.load(p).torque(q, qd, qdd)`."""
    from .hdf5 import read

    return read(path)


__all__ = ["CstabError", "OptionError", "OutputError", "RobotError", "TableError", "load", "__version__"]

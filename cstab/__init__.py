"""cstab: configuration-space tables for robot inverse dynamics (Horn & Raibert, 1977)."""

from __future__ import annotations

from .errors import CstabError, DataError, InputError, OptionError, OutputError, RobotError, TableError  # noqa: E402
from .model.payload import Payload
from .version import __version__


def load(path):
    """Read a table written by `cstab build` (HDF5): `cstab.load(p).torque(q, qd, qdd)`."""
    from .files.hdf5 import read

    return read(path)


__all__ = ["CstabError", "DataError", "InputError", "OptionError", "OutputError", "Payload", "RobotError", "TableError",
           "__version__", "load"]

"""Atomic output files: write beside the target, rename into place only when complete."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ..errors import OutputError
from ..units import human_size


def check_target(path: Path, force: bool) -> None:
    """Refuse early (before any work) an output that cannot or should not be written."""
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise OutputError(f"{path}: is a directory; give a file name for the output")
    if not parent.is_dir():
        raise OutputError(f"{path}: directory {parent} does not exist")
    if path.exists() and not force:
        raise OutputError(f"{path}: already exists; use --force to overwrite it")
    try:  # os.access says yes to root even on read-only file systems: try for real
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError as exc:
        raise OutputError(f"{path}: cannot write in {parent} ({exc.strerror})") from None


@contextlib.contextmanager
def atomic_path(path: Path, force: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside `path`; on success it replaces `path`, else it is removed."""
    path = Path(path)
    check_target(path, force)
    parent = path.parent if str(path.parent) else Path(".")
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write there ({exc.strerror})") from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise OutputError(f"{path}: writing failed ({exc.strerror or exc}); nothing was written") from None
    except BaseException:  # KeyboardInterrupt and SystemExit included: leave nothing behind
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def check_space(path: Path, nbytes: int) -> None:
    """Refuse early when the output directory has less free space than the output needs."""
    parent = path.parent if str(path.parent) else Path(".")
    free = shutil.disk_usage(parent).free
    if nbytes > free:
        raise OutputError(
            f"{path}: the output needs about {human_size(nbytes)} but {parent} has "
            f"{human_size(free)} free; lower --resolution, raise --tolerance, or write elsewhere with -o"
        )


FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def check_figure(path: Path, force: bool) -> None:
    """Refuse, before any work, a --plot file that could not be written: its place, its suffix
    (the figure's format) and matplotlib itself."""
    check_target(path, force)
    if path.suffix.lower() not in FIGURE_SUFFIXES:
        raise OutputError(f"--plot {path}: give a file ending in {', '.join(FIGURE_SUFFIXES)} (the figure's format)")
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise OutputError("--plot needs matplotlib: pip install matplotlib") from None


def write_text(path: Path, text: str, force: bool = False) -> None:
    """Write `text` to `path` atomically (UTF-8, LF line ends)."""
    with atomic_path(path, force) as tmp:
        tmp.write_bytes(text.encode("utf-8"))


def write_figure(path: Path, force: bool, draw) -> None:
    """Atomically write a figure: draw(file) saves it, the suffix telling matplotlib the format."""
    with atomic_path(Path(path), force) as tmp:
        target = tmp.with_suffix(Path(path).suffix)
        try:
            draw(str(target))
            target.replace(tmp)
        finally:
            with contextlib.suppress(FileNotFoundError):
                target.unlink()

"""A form's own C header compiled for this host and called through ctypes: Python at C speed.

`form.torque(...)`, `form.gravity(...)` and the other parts (and `cstab eval`) evaluate a form
through the header `cstab build` would write for it (cgen.generate: the same C, no second
generator) when the mode is one a header implements: a computed form's real type (double,
float, fixed32), a grid's interpolation and a plan's exact sums in double. To the header this
adds a batch wrapper, one exported function per part function (`cstab_batch_<part>`, a loop
over N states calling `cstab_native_<part>`), compiles both once with the system C compiler
(FLAGS), caches the shared object and loads it with ctypes. The results are the header's, bit
for bit: the wrapper only converts each state to the header's real type ((float) casts, or
the fixed32 header's own CSTAB_NATIVE_TO_FIXED) and back.

The cache: `$CSTAB_CACHE_DIR` (default `$XDG_CACHE_HOME/cstab`, else `~/.cache/cstab`), the
objects under `native/`, each named by the SHA-256 of its source, the compiler and FLAGS, and
written atomically (a temporary file renamed into place). An object that does not load, or
does not answer its own key, is compiled again. Without a compiler on PATH, with
`CSTAB_NATIVE=0`, for a mode or part no header implements, or for a form too large to compile
quickly (MAX_NUMBERS), a form evaluates in numpy as before (the same numbers for a computed
form, bit for bit; within float64's rounding for grids and plans).

The library's own checks (verify.py: the build's check of every bound against rnea; the
report's measurements; simulate; firmware) call the forms with native=False: they evaluate in
numpy alike with and without a compiler.
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
import threading
import weakref
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..cgen import generate
from ..cgen.header import LOADED, loaded_signature
from ..errors import CstabError
from . import parts as registry
from .base import register_native

SWITCH = "CSTAB_NATIVE"  # "0": never compile, evaluate in numpy
CACHE = "CSTAB_CACHE_DIR"  # where the compiled objects are kept (under native/)
COMPILERS = ("cc", "gcc")  # looked up on PATH, in this order
# c99 as the test harness compiles headers (GCC contracts a * b + c into an FMA only outside ISO modes; said
# again for compilers that would): the header's own operations, each rounded
FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared")
NAME = "native"  # the header's prefix: cstab_native_<part>
LAYOUT = 1  # of the wrapper: part of the key
MAX_NUMBERS = 500_000  # a header holding more stored numbers (a big grid) is not compiled: UR5 M=6, 886k, 21 s
COMPILE_TIMEOUT = 900  # [s]

log = logging.getLogger(__name__)
_LOCK = threading.Lock()
_FAILED: dict[str, str] = {}  # source digest -> why it did not compile or load, in this process
_LOADED: dict[str, ctypes.CDLL] = {}  # source digest -> the object, in this process
_COMPILER: dict[str, str | None] = {}  # PATH -> the compiler found on it
_BY_FORM: dict[int, dict] = {}  # id of a live form -> (target, compiler) -> its Library or None


@dataclass(frozen=True)
class NativeHeader:
    """The header that evaluates a form's mode: its real type, interpolation and parts (as
    `cstab build --real --interp --parts`), the part functions it then holds (the parts and their
    `_loaded` variants), and for a fixed32 header each array's binary point: array ("q", "qd",
    "qdd" or a part) -> the ARRAY of the header's CSTAB_<NAME>_<ARRAY>_FRAC."""

    real: str
    interp: str
    parts: tuple[str, ...]
    functions: tuple[str, ...]
    fracs: tuple[tuple[str, str], ...] = ()


def register(cls: type, target) -> None:
    """Evaluate forms of class `cls` (and subclasses) natively: `target(form, mode) -> NativeHeader | None`
    names the header evaluating `mode` (None: none does, numpy evaluates)."""
    register_native(cls, lambda form, mode: library(form, target(form, mode)))


def enabled() -> bool:
    return os.environ.get(SWITCH, "1").strip() != "0"


def compiler() -> str | None:
    """The system C compiler's path, or None where PATH has none (looked up once per PATH: a
    simulation evaluates one state at a time, and searching PATH cost more than the call)."""
    key = os.environ.get("PATH", "")
    if key not in _COMPILER:
        _COMPILER[key] = next((path for path in map(shutil.which, COMPILERS) if path), None)
    return _COMPILER[key]


def cache_dir() -> Path:
    """Where compiled objects are kept: $CSTAB_CACHE_DIR/native, or the per-user XDG cache's cstab/native."""
    root = os.environ.get(CACHE)
    if not root:
        root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "cstab"
    return Path(root) / "native"


class Library:
    """A form's header compiled for the host: `evaluate(part, q, qd, qdd, load)`."""

    def __init__(self, lib: ctypes.CDLL, target: NativeHeader, dof: int):
        self.target, self.dof, self._functions = target, dof, {}
        for function in target.functions:
            fn = getattr(lib, f"cstab_batch_{function}")
            fn.argtypes = [ctypes.c_longlong] + [ctypes.c_void_p] * 5
            fn.restype = None
            self._functions[function] = fn

    def evaluate(self, part: str, q: np.ndarray, qd: np.ndarray | None = None, qdd: np.ndarray | None = None,
                 load: np.ndarray | None = None) -> np.ndarray | None:
        """`part` ((N, n) or (N, n, n)) at the states (N, n) [rad or m, /s, /s²], carrying `load` (10,),
        as the header computes it (a part reading torques tau [N·m or N] takes them as `qdd`); None
        where the header has no such function."""
        fn = self._functions.get(part if load is None else part + LOADED)
        if fn is None:
            return None
        p = registry.part(part)
        arrays = [None if x is None else np.ascontiguousarray(x, dtype=np.float64) for x in (q, qd, qdd, load)]
        out = np.empty((len(q), p.size(self.dof)))
        fn(len(q), *(None if x is None else x.ctypes.data for x in arrays), out.ctypes.data)
        return p.shaped(out, self.dof)


def library(form, target: NativeHeader | None) -> Library | None:
    """The form's header for `target`, compiled (or found in the cache) and loaded; None where it
    is not to be or cannot be (no compiler, CSTAB_NATIVE=0, too large, a failed compilation)."""
    if target is None or not enabled():
        return None
    cc = compiler()
    if cc is None:
        return None
    cache = _BY_FORM.get(id(form))
    if cache is None:  # beside the form, not in it: a form stays picklable and copyable
        cache = _BY_FORM[id(form)] = {}
        weakref.finalize(form, _BY_FORM.pop, id(form), None)
    key = (target, cc)
    if key not in cache:
        cache[key] = _build(form, target, cc)
    return cache[key]


def source(form, target: NativeHeader) -> str:
    """The one translation unit: the form's header with its implementation, then the batch wrapper."""
    header = generate(form, NAME, real=target.real, interp=target.interp, filename=f"{NAME}.h", parts=target.parts)
    return (f"#define CSTAB_{NAME.upper()}_IMPLEMENTATION\n{header}\n" + wrapper(target, form.dof))


def wrapper(target: NativeHeader, dof: int) -> str:
    """`cstab_batch_<function>(count, q, qd, qdd, load, out)` for each of the header's part functions:
    count states, row after row of doubles, through cstab_native_<function> (a part reading tau
    takes it in qdd's place)."""
    p, P = f"cstab_{NAME}", f"CSTAB_{NAME.upper()}"
    fracs = dict(target.fracs)

    def to_real(x: str, array: str) -> str:
        return f"{P}_TO_FIXED({x}, {P}_{fracs[array]}_FRAC)" if fracs else f"({p}_real)({x})"

    def from_real(x: str, array: str) -> str:
        return f"{P}_FROM_FIXED({x}, {P}_{fracs[array]}_FRAC)" if fracs else f"(double)({x})"

    out = ["/* cstab's batch wrapper (forms/native.py): count states through the header's functions */"]
    for function in target.functions:
        part = function.removesuffix(LOADED)
        args = loaded_signature(part)[1] if function != part else registry.part(part).arguments()
        names = [a.split()[-1].strip("*[]") for a in args]
        inputs = [a for a in names[:-1] if a != "load"]
        size = registry.part(part).size(dof)
        body = [f"void cstab_batch_{function}(long long count, const double *q, const double *qd, const double *qdd,",
                "                        const double *load, double *out)", "{", "    long long s;", "    int i;"]
        source = {"tau": "qdd"}  # a part reading torques (forward_dynamics) takes them where the others take qdd
        unused = [a for a in ("q", "qd", "qdd", "load") if a not in names and a not in (source.get(x) for x in names)]
        body += [f"    {p}_real {a}_[{dof}];" for a in inputs] + [f"    {p}_real out_[{size}];"]
        if "load" in names:
            body += [f"    {p}_payload load_;", f"    load_.mass = ({p}_real)load[0];",
                     f"    for (i = 0; i < 3; ++i) load_.com[i] = ({p}_real)load[1 + i];",
                     f"    for (i = 0; i < 6; ++i) load_.inertia[i] = ({p}_real)load[4 + i];"]
        body += [f"    (void){a};" for a in unused]
        body += ["    for (s = 0; s < count; ++s) {", f"        for (i = 0; i < {dof}; ++i) {{"]
        body += [f"            {a}_[i] = {to_real(f'{source.get(a, a)}[s * {dof} + i]', a)};" for a in inputs]
        call = ", ".join("&load_" if a == "load" else f"{a}_" for a in names[:-1]) + ", out_"
        body += ["        }", f"        {p}_{function}({call});",
                 f"        for (i = 0; i < {size}; ++i)",
                 f"            out[s * {size} + i] = {from_real('out_[i]', part)};", "    }", "}"]
        out.append("\n".join(body))
    return "\n\n".join(out) + "\n"


def prepared(form, target: NativeHeader, cc: str) -> tuple[str, str]:
    """(the translation unit, its key: the SHA-256 of it, the compiler and FLAGS). The unit ends with
    an exported function answering the key: a file that is not the object it is named as does not."""
    text = source(form, target)
    real = os.path.realpath(cc)
    stat = os.stat(real)
    identity = f"{LAYOUT}\n{real}\n{stat.st_size}\n{stat.st_mtime_ns}\n{' '.join(FLAGS)}\n"
    digest = hashlib.sha256((identity + text).encode()).hexdigest()
    return text + f"\nunsigned long cstab_batch_key(void) {{ return 0x{digest[:8]}UL; }}\n", digest


def _build(form, target: NativeHeader, cc: str) -> Library | None:
    basis = getattr(form, "payload_basis", None)  # a grid's or plan's point forms are in its header too
    numbers = form.stored_numbers + sum(point.stored_numbers for point in (basis.forms if basis else ()))
    if numbers > MAX_NUMBERS:
        log.debug("native evaluation skipped: %d stored numbers", numbers)
        return None
    try:
        text, digest = prepared(form, target, cc)
    except CstabError as error:  # a header the form cannot have in this mode
        log.debug("native evaluation skipped: %s", error)
        return None
    with _LOCK:
        if digest in _FAILED:
            return None
        try:
            lib = _LOADED.get(digest) or _load(text, digest, cc)
        except (OSError, subprocess.SubprocessError) as error:
            _FAILED[digest] = str(error)
            log.warning("cstab: evaluating in numpy: the form's header did not compile for this host (%s)",
                        str(error).strip().splitlines()[-1] if str(error).strip() else type(error).__name__)
            return None
        _LOADED[digest] = lib
        return Library(lib, target, form.dof)


def _load(text: str, digest: str, cc: str) -> ctypes.CDLL:
    """The cached object of `digest`, compiled again where it is missing, does not load, or is another's."""
    path = cache_dir() / f"{digest}.so"
    if path.exists():
        lib = _open(path, digest)
        if lib is not None:
            return lib
        log.debug("native: %s is not a loadable object of its key: compiling it again", path)
    compile_object(text, path, cc)
    lib = _open(path, digest)
    if lib is None:
        raise OSError(f"{path}: compiled, but does not load as its key")
    return lib


def _open(path: Path, digest: str) -> ctypes.CDLL | None:
    try:
        lib = ctypes.CDLL(str(path))
        key = lib.cstab_batch_key
    except (OSError, AttributeError):
        return None
    key.restype, key.argtypes = ctypes.c_ulong, []
    return lib if key() == int(digest[:8], 16) else None


def compile_object(text: str, path: Path, cc: str) -> None:
    """Compile the translation unit `text` into the shared object `path`: into a temporary file
    beside it, renamed into place (a reader never sees half an object)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="cstab-native-") as tmp:
        c = Path(tmp) / f"{NAME}.c"
        c.write_text(text)
        fd, partial = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem[:16]}-", suffix=".tmp")
        os.close(fd)
        try:
            done = subprocess.run([cc, *FLAGS, str(c), "-o", partial], capture_output=True, text=True,
                                  timeout=COMPILE_TIMEOUT, check=False)
            if done.returncode != 0:
                raise OSError(f"{Path(cc).name} exited with {done.returncode}: {done.stderr.strip()[-2000:]}")
            os.replace(partial, path)
        finally:
            if os.path.exists(partial):
                os.unlink(partial)

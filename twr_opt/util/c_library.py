"""Optional native code: C source compiled once with the shell's C compiler, kept on disk.

A library is keyed by a hash of its source, the compiler and the flags, built in
a temporary directory and moved into the cache atomically (parallel processes
may race), and loaded once per process. The flags keep every operation
rounding as written: no ``-ffast-math``, no ``-march``, floating-point
contraction off (``-ffp-contract=off``, no fused multiply-add);
``-fno-math-errno`` only lets the compiler skip setting ``errno``, and
``-fno-semantic-interposition`` inline the library's own helpers.

Anything that fails (no compiler, a compile error, a read-only cache) raises
``NativeUnavailable``; callers fall back to code that needs no compiler.
Environment: ``TWR_OPT_NATIVE`` = ``auto`` (default) | ``0`` (never compile);
``TWR_OPT_CACHE_DIR`` overrides the cache directory
(default ``$XDG_CACHE_HOME/twr_opt/native`` or ``~/.cache/twr_opt/native``).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path

import numpy as np

__all__ = ["NativeUnavailable", "native_allowed", "cache_dir", "library_path", "load_library",
           "native_function", "address", "FLAGS"]

FLAGS = ("-O3", "-fno-math-errno", "-ffp-contract=off", "-fno-semantic-interposition", "-fPIC", "-shared")
_LOCK = threading.Lock()
_LOADED: dict[str, ctypes.CDLL] = {}


class NativeUnavailable(RuntimeError):
    """Native code cannot be set up; use the fallback."""


def native_allowed() -> bool:
    """False if ``TWR_OPT_NATIVE=0``; an unknown value is a ValueError."""
    value = os.environ.get("TWR_OPT_NATIVE", "auto").strip().lower()
    if value not in ("auto", "0", ""):
        raise ValueError(f"TWR_OPT_NATIVE must be 'auto' or '0', got {value!r}")
    return value != "0"


def cache_dir() -> Path:
    """Where compiled libraries are kept."""
    if os.environ.get("TWR_OPT_CACHE_DIR"):
        return Path(os.environ["TWR_OPT_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "twr_opt" / "native"


def library_path(source: str, extra_flags: tuple[str, ...] = ()) -> Path:
    """The compiled library of C ``source`` (compiled now unless cached), with ``FLAGS`` and
    ``extra_flags`` (an instruction set the processor has, say).

    Raises NativeUnavailable if that is not possible (``TWR_OPT_NATIVE=0`` included).
    """
    if not native_allowed():
        raise NativeUnavailable("disabled by TWR_OPT_NATIVE=0")
    compiler = shutil.which(os.environ.get("CC", "cc"))
    if compiler is None:
        raise NativeUnavailable("no C compiler found")
    flags = (*FLAGS, *extra_flags)
    key = hashlib.sha256("\0".join([source, compiler, *flags]).encode()).hexdigest()[:32]
    directory = cache_dir()
    library = directory / f"{key}.so"
    with _LOCK:
        try:
            if not library.exists():
                directory.mkdir(parents=True, exist_ok=True)
                with tempfile.TemporaryDirectory(dir=directory) as tmp:
                    c_file, so_file = Path(tmp) / f"{key}.c", Path(tmp) / f"{key}.so"
                    c_file.write_text(source)
                    run = subprocess.run([compiler, *flags, str(c_file), "-o", str(so_file), "-lm"],
                                         capture_output=True, text=True, timeout=120)
                    if run.returncode != 0:
                        raise NativeUnavailable(f"compiler failed: {run.stderr.strip()[:300]}")
                    os.replace(so_file, library)  # atomic: parallel processes may race here
        except (OSError, subprocess.SubprocessError) as exc:
            raise NativeUnavailable(f"{type(exc).__name__}: {exc}") from None
    return library


def load_library(source: str) -> ctypes.CDLL:
    """``library_path(source)`` loaded, once per process and source."""
    library = library_path(source)
    with _LOCK:
        found = _LOADED.get(str(library))
        if found is None:
            try:
                found = _LOADED[str(library)] = ctypes.CDLL(str(library))
            except OSError as exc:
                raise NativeUnavailable(f"cannot load {library.name}: {exc}") from None
        return found


_FUNCTIONS: dict[tuple[str, str], object] = {}
_FUNCTIONS_LOCK = threading.Lock()  # not _LOCK: loading the library takes that one


def native_function(source: str, name: str, restype, argtypes: list):
    """The C function ``name`` of ``source`` with its ctypes signature, compiled and loaded
    at the first call; None where native code is unavailable (asked once a process)."""
    key = (source, name)
    if key not in _FUNCTIONS:
        with _FUNCTIONS_LOCK:
            if key not in _FUNCTIONS:
                try:
                    fn = getattr(load_library(source), name)
                    fn.restype, fn.argtypes = restype, argtypes
                except NativeUnavailable:
                    fn = None
                _FUNCTIONS[key] = fn
    return _FUNCTIONS[key]


def address(a: np.ndarray) -> int:
    """The address of contiguous ``a``'s first element, for a C call: through the buffer
    protocol, a third of the time of ``a.ctypes.data`` (which a result's check after every
    solve would read a dozen times); ``ctypes`` where the buffer is read-only or empty."""
    try:
        return ctypes.addressof(ctypes.c_char.from_buffer(a))
    except (TypeError, ValueError, BufferError):
        return a.ctypes.data

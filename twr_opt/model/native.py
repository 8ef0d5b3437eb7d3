"""Optional native evaluation of a scalar ``casadi.Function`` over many samples.

CasADi's virtual machine spends most of a mapped call on per-sample overhead
(about 1.5 us per sample for the inverse dynamics, against ~0.1 us of
arithmetic). Here the function is generated as C (``casadi.CodeGenerator``),
a loop over the samples is appended, and the result is compiled once with
the shell's C compiler into a cache directory, keyed by a hash of the code
and the flags, and called through ``ctypes`` on numpy buffers in place.

Results equal the virtual machine's: the library is built with the flags of
``util.c_library`` (every operation rounds as in CasADi), which also says where it
is kept, how ``TWR_OPT_NATIVE`` switches it off, and raises ``NativeUnavailable``
for anything that fails; callers fall back to the virtual machine. With the GNU C
library, the sine and cosine of one angle come from one ``sincos`` call
(``native_sincos``: the same numbers there); elsewhere the code is CasADi's as it is.
"""

from __future__ import annotations

import ctypes
import platform
import threading
from pathlib import Path

import casadi as ca
import numpy as np

from ..util.c_library import FLAGS, NativeUnavailable, address, cache_dir, library_path, native_allowed
from .native_sincos import pair_sincos

__all__ = ["NativeLoop", "NativeUnavailable", "compile_loop", "cache_dir", "native_allowed", "FLAGS"]

_SYMBOL = "twr_native_f"
_GLIBC = platform.libc_ver()[0] == "glibc"  # whose sincos, sin and cos agree bit for bit (native_sincos)
_LOCK = threading.Lock()
_LOADED: dict[Path, NativeLoop] = {}


class NativeLoop:
    """A compiled sample loop: ``loop(inputs) -> (n_out, n) array``, a row an output.

    ``inputs``: a C-contiguous float array of shape (n_in, n), a row an input.
    """

    def __init__(self, library: Path, n_in: int, n_out: int):
        self.library, self.n_in, self.n_out = library, n_in, n_out
        self._lib = ctypes.CDLL(str(library))
        fn = getattr(self._lib, f"{_SYMBOL}_loop")
        fn.restype = ctypes.c_int
        fn.argtypes = [ctypes.c_longlong, ctypes.c_void_p, ctypes.c_void_p]
        self._fn = fn

    def __call__(self, inputs: np.ndarray) -> np.ndarray:
        # One block in, one out, a row each: two addresses to read, the rows by offset.
        if not (isinstance(inputs, np.ndarray) and inputs.dtype == np.float64 and inputs.ndim == 2
                and inputs.shape[0] == self.n_in and inputs.flags.c_contiguous):
            raise ValueError(f"inputs must be a C-contiguous float array of shape ({self.n_in}, n), "
                             f"got {getattr(inputs, 'shape', type(inputs).__name__)}")
        n = inputs.shape[1]
        outputs = np.empty((self.n_out, n))
        if self._fn(n, address(inputs), address(outputs)) != 0:
            raise RuntimeError(f"native evaluation failed ({self.library.name})")
        return outputs


def _source(function: ca.Function) -> str:
    for i in range(function.n_in()):
        if not function.sparsity_in(i).is_scalar(True):
            raise NativeUnavailable(f"input {function.name_in(i)} is not a dense scalar")
    for i in range(function.n_out()):
        if not function.sparsity_out(i).is_scalar(True):
            raise NativeUnavailable(f"output {function.name_out(i)} is not a dense scalar")
    renamed = ca.Function(_SYMBOL, function.sx_in(), function.call(function.sx_in()))
    cg = ca.CodeGenerator("twr_native.c", {"with_header": False, "casadi_int": "long long int"})
    cg.add(renamed)
    n_in, n_out = renamed.n_in(), renamed.n_out()
    loop = f"""
CASADI_SYMBOL_EXPORT int {_SYMBOL}_loop(long long n, const casadi_real* in, casadi_real* out) {{
  const casadi_real* arg[{max(renamed.sz_arg(), 1)}];
  casadi_real* res[{max(renamed.sz_res(), 1)}];
  casadi_real w[{max(renamed.sz_w(), 1)}];
  casadi_int iw[{max(renamed.sz_iw(), 1)}];
  long long i;
  int k;
  for (i = 0; i < n; ++i) {{
    for (k = 0; k < {n_in}; ++k) arg[k] = in + k * n + i;
    for (k = 0; k < {n_out}; ++k) res[k] = out + k * n + i;
    if ({_SYMBOL}(arg, res, iw, w, 0)) return 1;
  }}
  return 0;
}}
"""
    return (pair_sincos(cg.dump()) if _GLIBC else cg.dump()) + loop


def compile_loop(function: ca.Function) -> NativeLoop:
    """Compile (or load from the cache) the sample loop of ``function``.

    Raises NativeUnavailable if that is not possible.
    """
    library = library_path(_source(function))
    with _LOCK:
        if library not in _LOADED:
            try:
                _LOADED[library] = NativeLoop(library, function.n_in(), function.n_out())
            except OSError as exc:
                raise NativeUnavailable(f"cannot load {library.name}: {exc}") from None
        return _LOADED[library]

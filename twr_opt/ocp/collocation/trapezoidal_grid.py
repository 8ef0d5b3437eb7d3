"""The trapezoidal scheme's states and controls on a result's check grid, as native code.

Between two nodes the control is linear and the states quadratic in time; a result's
check reads them at ``m`` fractions of every interval right after each solve
(``Trapezoidal.on_check_grid``). numpy's broadcast takes a dozen passes and temporaries
of the grid's size; the loop below does the same operations in the same order (the same
roundings: ``util.c_library``'s flags), one pass, writing each row where the caller's
block of model inputs wants it. Without a compiler numpy serves.
"""

from __future__ import annotations

import ctypes

import numpy as np

from ...util.c_library import address, native_function

__all__ = ["grid_into"]

SOURCE = r"""
/* X, f: nx rows of N+1 nodes (the states, their derivatives), U: nu rows (the controls);
   h: N durations; s, hs, rest: m fractions s, s*s/2 and 1-s. Row r of out (its rows
   stride apart): the states, then the controls, at every fraction of every interval. */
void twr_trapezoidal_grid(long long nx, long long nu, long long N, long long m, long long stride,
                          const double* X, const double* f, const double* U, const double* h,
                          const double* s, const double* hs, const double* rest, double* out) {
  long long r, k, j, n1 = N + 1;
  for (r = 0; r < nx; ++r)
    for (k = 0; k < N; ++k) {
      const double x0 = X[r * n1 + k], f0 = f[r * n1 + k], df = f[r * n1 + k + 1] - f0, hk = h[k];
      double* row = out + r * stride + k * m;
      for (j = 0; j < m; ++j) row[j] = x0 + hk * (s[j] * f0 + hs[j] * df);
    }
  for (r = 0; r < nu; ++r)
    for (k = 0; k < N; ++k) {
      const double u0 = U[r * n1 + k], u1 = U[r * n1 + k + 1];
      double* row = out + (nx + r) * stride + k * m;
      for (j = 0; j < m; ++j) row[j] = u0 * rest[j] + u1 * s[j];
    }
}
"""
_ARGUMENTS = [ctypes.c_longlong] * 5 + [ctypes.c_void_p] * 8


def grid_into(out: np.ndarray, X, f, U, h, weights, native: bool = True) -> None:
    """States ``X`` (nx, N+1), their derivatives ``f`` and the controls ``U`` (nu, N+1) at the
    fractions of ``weights`` (``s, s**2 / 2, 1 - s``, m each) of every interval (``h``, N s),
    written into the rows of ``out`` (nx + nu, N * m): as numpy writes ``Trapezoidal.on_check_grid``."""
    X, f, U, h = (np.ascontiguousarray(a, dtype=float) for a in (X, f, U, h))
    s, half_square, rest = weights
    nx, nu, N, m = X.shape[0], U.shape[0], h.size, s.size
    fn = native_function(SOURCE, "twr_trapezoidal_grid", None, _ARGUMENTS) if native else None
    fits = out.flags.c_contiguous and out.dtype == np.float64 and out.shape == (nx + nu, N * m)
    if fn is not None and fits:
        fn(nx, nu, N, m, out.shape[1], address(X), address(f), address(U), address(h), address(s),
           address(half_square), address(rest), address(out))
        return
    f0, f1 = f[:, :-1, None], f[:, 1:, None]
    out[:nx] = (X[:, :-1, None] + h[None, :, None] * (s * f0 + half_square * (f1 - f0))).reshape(nx, -1)
    out[nx:] = (U[:, :-1, None] * rest + U[:, 1:, None] * s).reshape(nu, -1)

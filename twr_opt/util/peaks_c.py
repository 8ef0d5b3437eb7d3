"""``util.peaks.peak`` as native code (``util.c_library``), the same numbers, 3-5x faster.

A result's check takes the peaks of a dozen series of a thousand samples or more
right after every solve; numpy's two dozen array passes over them cost as much as
the rest of the check. The loop below does what ``interval_peaks`` and ``peak`` do,
operation for operation (the same roundings), in one pass, and skips the division
of a vertex that cannot pass the interval's largest value so far (it lies at most
``down / 2`` above its middle sample). A NaN or ``+inf`` sample is left to numpy.
"""

from __future__ import annotations

import ctypes

import numpy as np

from .c_library import native_function

__all__ = ["native_peak", "SOURCE"]

SOURCE = r"""
#include <math.h>
/* The largest value of each of R series of n samples, m an interval, refined between the
   samples as util.peaks does, and the index of the largest sample of the interval it lies
   in (the first such interval). Returns 1, having written nothing, at a NaN or +inf sample. */
int twr_peak(long long R, long long n, long long m, const double* q, double* top, long long* index) {
  long long r, k, i;
  for (r = 0; r < R; ++r)
    for (i = 0; i < n; ++i)
      if (!(q[r * n + i] < INFINITY)) return 1;
  for (r = 0; r < R; ++r) {
    const double* row = q + r * n;
    double best = -INFINITY;
    long long best_at = 0;
    for (k = 0; k < n / m; ++k) {
      const double* x = row + k * m;
      double pk = x[0];
      long long j = 0;
      for (i = 1; i < m; ++i)
        if (x[i] > pk) { pk = x[i]; j = i; }
      for (i = 1; i + 1 < m; ++i) {
        double down = 2.0 * x[i] - x[i - 1] - x[i + 1], rise, gain;
        if (!(down > 0.0) || x[i] + 0.5 * down <= pk) continue;  /* it cannot pass pk */
        rise = x[i + 1] - x[i - 1];
        gain = rise * rise / (8.0 * down);
        if (gain <= 0.5 * down && x[i] + gain > pk) pk = x[i] + gain;
      }
      if (k == 0 || pk > best) { best = pk; best_at = k * m + j; }
    }
    top[r] = best;
    index[r] = best_at;
  }
  return 0;
}
"""
_ARGUMENTS = [ctypes.c_longlong] * 3 + [ctypes.c_void_p] * 3


def _native():
    return native_function(SOURCE, "twr_peak", ctypes.c_int, _ARGUMENTS)


def native_peak(samples: np.ndarray, per_interval: int) -> tuple[np.ndarray, np.ndarray] | None:
    """``peak(samples, per_interval)`` natively, or None where it cannot be (no compiler,
    ``TWR_OPT_NATIVE=0`` when first asked, a NaN or ``+inf`` sample)."""
    fn = _native()
    if fn is None:
        return None
    q = np.ascontiguousarray(samples, dtype=float)
    lead, n = q.shape[:-1], q.shape[-1]
    top, index = np.empty(lead), np.empty(lead, dtype=np.longlong)
    if fn(q.size // n, n, per_interval, q.ctypes.data, top.ctypes.data, index.ctypes.data):
        return None
    return top, index.astype(int, copy=False)

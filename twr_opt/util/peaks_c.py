"""``util.peaks.peak`` as native code (``util.c_library``), the same numbers, 3-5x faster.

A result's check takes the peaks of a dozen series of a thousand samples or more
right after every solve; numpy's two dozen array passes over them cost as much as
the rest of the check. The loop below does what ``interval_peaks`` and ``peak`` do,
operation for operation (the same roundings), in one pass, and skips the division
of a vertex that cannot pass the interval's largest value so far (it lies at most
``down / 2`` above its middle sample). It reads each series where it lies, as
``sign * x`` (exact: ``sign`` is 1 or -1) and ``-inf`` where a mask is not positive,
so that no series is copied first. A NaN or ``+inf`` sample is left to numpy.
"""

from __future__ import annotations

import ctypes

import numpy as np

from .c_library import address, native_function

__all__ = ["native_peak", "native_peak_rows", "SOURCE", "MAX_PER_INTERVAL"]

MAX_PER_INTERVAL = 64  # samples an interval the loop holds at once (more: numpy)
SOURCE = r"""
#include <math.h>
/* The largest value of each of R series of n samples, m an interval (m <= 64), refined
   between the samples as util.peaks does, and the index of the largest sample of the
   interval it lies in (the first such interval). Series r is sign[r] * rows[r][i], -inf
   where masks[r] (if not NULL) is not positive. Returns 1 at a NaN or +inf sample (what
   it wrote is then of no use). */
int twr_peak_rows(long long R, long long n, long long m, const double* const* rows, const double* sign,
                  const double* const* masks, double* top, long long* index) {
  double x[64];
  long long r, k, i;
  if (m > 64) return 1;
  for (r = 0; r < R; ++r) {
    const double* row = rows[r];
    const double* mask = masks[r];
    double best = -INFINITY;
    long long best_at = 0;
    for (k = 0; k < n / m; ++k) {
      double pk;
      long long j = 0;
      for (i = 0; i < m; ++i) {
        x[i] = (mask && !(mask[k * m + i] > 0.0)) ? -INFINITY : sign[r] * row[k * m + i];
        if (!(x[i] < INFINITY)) return 1;
      }
      pk = x[0];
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
_ARGUMENTS = [ctypes.c_longlong] * 3 + [ctypes.c_void_p] * 5


def _native():
    return native_function(SOURCE, "twr_peak_rows", ctypes.c_int, _ARGUMENTS)


def _run(R: int, n: int, per_interval: int, rows, signs, masks) -> tuple[np.ndarray, np.ndarray] | None:
    fn = _native()
    if fn is None or per_interval > MAX_PER_INTERVAL:
        return None
    top, index = np.empty(R), np.empty(R, dtype=np.longlong)
    if fn(R, n, per_interval, address(rows), address(signs), address(masks), address(top), address(index)):
        return None
    return top, index.astype(int, copy=False)


def native_peak(samples: np.ndarray, per_interval: int) -> tuple[np.ndarray, np.ndarray] | None:
    """``peak(samples, per_interval)`` natively, or None where it cannot be (no compiler,
    ``TWR_OPT_NATIVE=0`` when first asked, a NaN or ``+inf`` sample)."""
    q = np.ascontiguousarray(samples, dtype=float)
    lead, n = q.shape[:-1], q.shape[-1]
    R = q.size // n
    rows = address(q) + np.arange(R, dtype=np.uintp) * np.uintp(8 * n)
    found = _run(R, n, per_interval, rows, np.ones(R), np.zeros(R, dtype=np.uintp))
    return None if found is None else (found[0].reshape(lead), found[1].reshape(lead))


def native_peak_rows(rows: list, per_interval: int) -> tuple[np.ndarray, np.ndarray] | None:
    """``util.peaks.peak_rows`` natively, or None where it cannot be (``native_peak``).
    ``rows``: ``(x, sign, mask)`` of contiguous float arrays of one length (``peak_rows`` checks)."""
    series = np.array([address(x) for x, _, _ in rows], dtype=np.uintp)
    masks = np.array([0 if mask is None else address(mask) for _, _, mask in rows], dtype=np.uintp)
    signs = np.array([sign for _, sign, _ in rows], dtype=float)
    return _run(len(rows), rows[0][0].size, per_interval, series, signs, masks)

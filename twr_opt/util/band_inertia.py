"""The number of negative eigenvalues of a symmetric band matrix, by ``L D L^T`` without pivoting.

By Sylvester's law of inertia the signs of ``D``'s pivots are those of the
eigenvalues. Without pivoting the factorisation keeps the band (``O(n w^2)``
operations for half-bandwidth ``w``) but may meet a pivot near zero, where a
leading block is all but singular even though the matrix is not: then the count
is not told (``None``), never guessed. LAPACK has no symmetric-indefinite band
factorisation (its ``pbtrf`` is Cholesky's, for positive definite bands only); the
loop is native code where a compiler is at hand (``util.c_library``), else numpy.
"""

from __future__ import annotations

import ctypes

import numpy as np

from .c_library import native_function

__all__ = ["negative_eigenvalues", "PIVOT_TOL", "SOURCE"]

# A pivot this small against the matrix's largest entry leaves the count untold.
PIVOT_TOL = 1e-12
_MAX_WIDTH = 256  # the native loop's multipliers on its stack (wider: numpy)

SOURCE = r"""
#include <math.h>
/* The negative pivots of L D L^T of the symmetric band ab (lower storage, row-major
   (w + 1) x n: ab[(i - j) * n + j] = A[i][j] for i >= j), factored in place. Returns 1
   at a pivot of at most tiny in size (or NaN), 2 for w > 256. */
int twr_band_negatives(long long n, long long w, double* ab, double tiny, long long* negatives) {
  double l[257];
  long long j, a, b, count = 0;
  if (w > 256) return 2;
  for (j = 0; j < n; ++j) {
    double d = ab[j];
    long long k = (n - 1 - j < w) ? n - 1 - j : w;
    if (!(fabs(d) > tiny)) return 1;
    if (d < 0.0) ++count;
    for (a = 1; a <= k; ++a) l[a] = ab[a * n + j] / d;
    for (b = 1; b <= k; ++b)
      for (a = b; a <= k; ++a) ab[(a - b) * n + j + b] -= l[a] * d * l[b];
  }
  *negatives = count;
  return 0;
}
"""
_ARGUMENTS = [ctypes.c_longlong, ctypes.c_longlong, ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p]


def negative_eigenvalues(band: np.ndarray) -> int | None:
    """The negative eigenvalues of the symmetric matrix of ``band`` (lower band storage, as
    LAPACK's: ``band[i - j, j] = A[i, j]`` for ``i >= j``), or None where a pivot is within
    ``PIVOT_TOL`` of zero (relative to the largest entry) or NaN."""
    work = np.array(band, dtype=float, order="C")  # factored in place: a copy
    width, n = work.shape[0] - 1, work.shape[1]
    if n == 0:
        return 0
    tiny = PIVOT_TOL * float(np.max(np.abs(work)))
    fn = native_function(SOURCE, "twr_band_negatives", ctypes.c_int, _ARGUMENTS)
    if fn is not None and width <= _MAX_WIDTH:
        count = ctypes.c_longlong(0)
        status = fn(n, width, work.ctypes.data, tiny, ctypes.byref(count))
        return int(count.value) if status == 0 else None
    return _numpy_negatives(work, width, tiny)


def _numpy_negatives(work: np.ndarray, width: int, tiny: float) -> int | None:
    """The native loop's operations in numpy (one trailing update a column)."""
    n = work.shape[1]
    a, b = np.tril_indices(width)  # the trailing block's (a, b), a >= b, from 0
    count = 0
    for j in range(n):
        d = work[0, j]
        if not abs(d) > tiny:
            return None
        count += d < 0.0
        k = min(width, n - 1 - j)
        multipliers = work[1:k + 1, j] / d
        inside = a < k
        work[a[inside] - b[inside], j + 1 + b[inside]] -= multipliers[a[inside]] * d * multipliers[b[inside]]
    return count

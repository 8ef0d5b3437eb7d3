"""``SecondOrderCheck``: whether a KKT matrix is that of a strict minimum, its inertia counted exactly.

A root of the KKT conditions with the rows ``A`` held is a strict local minimum
(the second-order sufficient conditions, with strict complementarity checked
apart) when the Hessian of the Lagrangian ``H`` is positive on the null space of
``A``; then the KKT matrix ``K = [[H, A^T], [A, 0]]`` has exactly one negative
eigenvalue per held row. The sign of ``det K`` (``BorderedBand``) sees an odd
number of negative curvatures, not an even one (at a maximum of two variables
the determinant is positive). Here the negative eigenvalues are counted:

- ``K``'s band part ``K_b`` (``BorderedBand``: the rows that do not couple every
  stage) has one negative eigenvalue per held row, and one more per negative
  curvature of ``H_b`` on the null space of ``A_b``. Those are at most the negative
  eigenvalues of ``H_b + rho A_b^T A_b`` (its compression to that space is the
  curvature), and as many once ``rho`` is large: none where its Cholesky
  factorisation (LAPACK's ``pbtrf``, banded) succeeds, the common case; else
  counted by ``util.band_inertia`` at two ``rho``, the smaller count kept. A
  count too high refuses a minimum (then IPOPT solves), never accepts a saddle;
- the border adds the inertia of its Schur complement (Haynsworth's inertia
  additivity), from its eigenvalues: a few rows.

Where ``K`` is no band (SuperLU solves it), the eigenvalues of the dense matrix are
counted up to ``DENSE_MAX`` rows; beyond that nothing is verified.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cholesky_banded

from .band_inertia import negative_eigenvalues
from .bordered_band import BorderedBand

__all__ = ["SecondOrderCheck", "DENSE_MAX"]

DENSE_MAX = 800  # rows of a matrix that is no band whose eigenvalues are counted densely
# rho of the augmented Hessian, as multiples of |H| / |A|^2: a larger one where a smaller
# one leaves negative eigenvalues (which may be the Hessian's off the null space).
_RHO_SCALES = (1e2, 1e5)


class SecondOrderCheck:
    """Whether ``K`` (the nonzeros ``data`` of the structure ``rows, cols`` that ``matrix``
    factors; the first ``n_vars`` rows the variables, the others the held rows) has exactly
    one negative eigenvalue per held row: ``check(data) -> bool``, after ``matrix.solve``
    of the same ``data`` (whose border's Schur complement it reads)."""

    def __init__(self, matrix: BorderedBand, rows, cols, n_vars: int):
        rows, cols = np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)
        self._matrix, self._rows, self._cols, self.n = matrix, rows, cols, matrix.n
        self.held = matrix.n - n_vars
        if not matrix.banded:
            return
        in_band = matrix.position < matrix.band_size
        is_var = np.arange(self.n) < n_vars
        band_vars = np.flatnonzero(in_band & is_var)
        band_vars = band_vars[np.argsort(matrix.position[band_vars])]  # along the band
        self._held_in_band = int(np.count_nonzero(in_band & ~is_var))
        local = np.full(self.n, -1)
        local[band_vars] = np.arange(band_vars.size)
        self._size = band_vars.size
        # H_b's lower triangle, and A_b's entries grouped by row for the pairs of A_b^T A_b.
        li, lj = local[rows], local[cols]
        self._h_at = np.flatnonzero((li >= 0) & (lj >= 0) & (li >= lj))
        a_at = np.flatnonzero(in_band[rows] & ~is_var[rows] & (lj >= 0))
        a_at = a_at[np.argsort(rows[a_at], kind="stable")]
        self._a_at = a_at
        first, a, b = _pairs(rows[a_at], lj[a_at])
        self._pair_a, self._pair_b = a, b
        self._row_of = first  # each A_b entry's row, from 0 (for the rows' squared norms)
        i = np.r_[li[self._h_at], np.maximum(lj[a_at][a], lj[a_at][b])]
        j = np.r_[lj[self._h_at], np.minimum(lj[a_at][a], lj[a_at][b])]
        unique, inverse = np.unique(i * max(self._size, 1) + j, return_inverse=True)
        self._target_h, self._target_pair = inverse[:self._h_at.size], inverse[self._h_at.size:]
        ui, uj = np.divmod(unique, max(self._size, 1))
        self._width = int(np.max(ui - uj, initial=0))
        self._at = (ui - uj, uj)
        self._unique = unique.size

    def check(self, data: np.ndarray) -> bool:
        """Whether ``K`` has the minimum's inertia (False also where it cannot be told)."""
        data = np.asarray(data, dtype=float).ravel()
        schur = self._matrix.last_schur
        if self._matrix.banded and schur is not None:
            in_band = self._band_negatives(data)
            if in_band is None:
                return False
            in_border = int(np.count_nonzero(np.linalg.eigvalsh((schur + schur.T) / 2) < 0))
            return self._held_in_band + in_band + in_border == self.held
        if self.n > DENSE_MAX:
            return False
        dense = np.zeros((self.n, self.n))
        dense[self._rows, self._cols] = data
        eigenvalues = np.linalg.eigvalsh((dense + dense.T) / 2)
        return int(np.count_nonzero(eigenvalues < 0)) == self.held and bool(np.all(eigenvalues != 0))

    def _band_negatives(self, data: np.ndarray) -> int | None:
        """The negative curvatures of ``H_b`` on the null space of ``A_b``, or more: the
        negative eigenvalues of ``H_b + rho A_b^T A_b``, which only fall as ``rho`` grows
        (``A_b^T A_b`` is positive semidefinite) to that count. None where not told."""
        if self._size == 0:
            return 0
        h, a = data[self._h_at], data[self._a_at]
        row_norms = np.bincount(self._row_of, weights=a * a)
        base = (np.max(np.abs(h), initial=0.0) or 1.0) / max(float(np.max(row_norms, initial=0.0)), 1e-300)
        hessian = np.bincount(self._target_h, weights=h, minlength=self._unique)
        augmented = np.bincount(self._target_pair, weights=a[self._pair_a] * a[self._pair_b],
                                minlength=self._unique)
        counts = []
        for k, rho in enumerate(_RHO_SCALES):
            band = np.zeros((self._width + 1, self._size))
            band[self._at] = hessian + rho * base * augmented
            if k == 0:  # positive definite, the common case: Cholesky's factorisation tells
                try:
                    cholesky_banded(band, lower=True, check_finite=False)
                    return 0
                except np.linalg.LinAlgError:
                    pass
            found = negative_eigenvalues(band)
            if found is not None:
                counts.append(found)
        return min(counts) if counts else None


def _pairs(row: np.ndarray, column: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For entries sorted by ``row``: each entry's row numbered from 0, and the pairs
    ``(a, b)`` of entries of one row with ``column[a] >= column[b]`` (each unordered pair
    once, an entry with itself included): the terms of ``A^T A``'s lower triangle."""
    if row.size == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    starts = np.flatnonzero(np.r_[True, row[1:] != row[:-1]])
    counts = np.diff(np.r_[starts, row.size])
    numbered = np.repeat(np.arange(starts.size), counts)
    width = int(counts.max())
    slots = np.full((starts.size, width), -1)
    slots[numbered, np.arange(row.size) - starts[numbered]] = np.arange(row.size)
    a, b = slots[:, :, None], slots[:, None, :]
    a, b = np.broadcast_arrays(a, b)
    valid = (a >= 0) & (b >= 0)
    a, b = a[valid], b[valid]
    keep = (column[a] > column[b]) | (a == b)
    return numbered, a[keep], b[keep]

"""``BorderedBand``: a sparse square matrix of fixed structure, solved as a band with a border.

The KKT matrix of a collocation NLP is a band once its rows and columns are
ordered along the grid (reverse Cuthill-McKee), but for the few that couple
every stage (a total duration, an RMS integral): the border. LAPACK's banded
LU with partial pivoting factors the band in time linear in its size, and the
border is eliminated through its Schur complement. A general sparse LU
(SuperLU) fills the band in through the border instead: at N = 100 on the
paper's path it took 0.9-1.3 ms on the whole KKT matrix (707 rows), the band
0.1-0.2 ms on the reduced one of a warm re-solve (506 rows, bandwidth 4, a
border of 2). Where the structure is no band, SuperLU solves it.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg.lapack import dgbsv
from scipy.sparse.csgraph import reverse_cuthill_mckee

__all__ = ["BorderedBand"]

_MAX_BORDER = 8
# A band wider than this fraction of the matrix is no band: SuperLU does better.
_MAX_BAND_FRACTION = 0.25


class BorderedBand:
    """Solves ``A x = b`` for matrices ``A`` of one sparsity, given as their nonzeros.

    Parameters
    ----------
    rows, cols : array of int
        The structure: the row and the column of each nonzero, in the order of ``data``.
    n : int
        The matrix is ``n`` by ``n``.
    border : ndarray of bool (n,), optional
        The rows to put in the border, as another ``BorderedBand``'s ``in_border`` gives
        them for a structure this one is part of (its rows kept): no search for them
        (half the time at N = 100-400, bands as narrow).

    Attributes
    ----------
    banded : bool
        Whether the band path is taken (else SuperLU).
    lower, upper, border : int
        The band's sub- and super-diagonals and the border's size.
    in_border : ndarray of bool (n,)
        Whether each row is in the border.
    position, band_size : ndarray of int (n,), int
        Where each row goes in the order factored (the band's ``band_size`` first).
    last_schur : ndarray (border, border) or None
        The border's Schur complement in the last ``solve`` (``util.second_order`` counts
        its inertia), None where that solve did not take the band path.
    """

    def __init__(self, rows, cols, n: int, border: np.ndarray | None = None):
        rows, cols = np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)
        self.n = n
        self._rows, self._cols = rows, cols
        self.last_schur: np.ndarray | None = None
        if n == 0:  # nothing to solve for (every variable held)
            self.banded, self.lower, self.upper, self.border = False, 0, 0, 0
            self.in_border = np.zeros(0, dtype=bool)
            self.position, self.band_size = np.zeros(0, dtype=np.int64), 0
            return
        pattern = sp.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(n, n))
        pattern = (pattern + pattern.T).tocoo()
        off = pattern.row != pattern.col
        entries = (pattern.row[off], pattern.col[off])
        if border is not None:
            best = _layout(entries, n, np.flatnonzero(border))
        else:
            # The border: the busiest rows, as many as make the band cheapest to factor (the
            # total duration's row is the busiest on a fine grid, not on a coarse one).
            busiest = np.argsort(-np.bincount(entries[0], minlength=n), kind="stable")[:_MAX_BORDER]
            best, worse = None, 0
            for k in range(busiest.size + 1):
                layout = _layout(entries, n, busiest[:k])
                if best is None or _cost(n, *layout[1:]) < _cost(n, *best[1:]):
                    best, worse = layout, 0
                else:
                    worse += 1
                    if worse == 2:  # one more row in the border that did not help, twice: enough
                        break
        position, m, self.lower, self.upper = best
        self.border = n - m
        self.in_border = position >= m
        self.banded = (self.border <= _MAX_BORDER and m > 0
                       and self.lower + self.upper + 1 <= _MAX_BAND_FRACTION * n)
        i, j = position[rows], position[cols]
        in_band = (i < m) & (j < m)
        self.position, self.band_size = position, m
        # Where each nonzero goes: the band's storage (LAPACK's), the border's columns
        # (B, rows of the band), its rows (C) and its corner (D).
        # (LAPACK's storage has ``lower`` rows more on top, for the fill of its pivoting.)
        self._band = (np.flatnonzero(in_band), self.lower + self.upper + i[in_band] - j[in_band], j[in_band])
        right = (i < m) & (j >= m)
        below = (i >= m) & (j < m)
        corner = (i >= m) & (j >= m)
        self._right = (np.flatnonzero(right), i[right], j[right] - m)
        self._below = (np.flatnonzero(below), i[below] - m, j[below])
        self._corner = (np.flatnonzero(corner), i[corner] - m, j[corner] - m)

    def solve(self, data: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, float]:
        """``(x, sign)``: ``x`` with ``A x = rhs``, ``A`` given by its nonzeros ``data``, and the
        sign of ``det A`` (by Sylvester's law, of a symmetric ``A``: ``(-1)`` to the number of
        its negative eigenvalues). Raises ``numpy.linalg.LinAlgError`` where ``A`` is singular."""
        data = np.asarray(data, dtype=float).ravel()
        rhs = np.asarray(rhs, dtype=float).ravel()
        self.last_schur = None
        if self.n == 0:
            return np.zeros(0), 1.0
        if self.banded:
            try:
                return self._solve_banded(data, rhs)
            except np.linalg.LinAlgError:
                pass  # the band alone singular (the border is needed to pivot): the whole matrix
        matrix = sp.csc_matrix((data, (self._rows, self._cols)), shape=(self.n, self.n))
        try:
            factors = spla.splu(matrix)
        except RuntimeError as error:  # SuperLU: "Factor is exactly singular"
            raise np.linalg.LinAlgError(str(error)) from None
        sign = (np.prod(np.sign(factors.U.diagonal())) * _parity(factors.perm_r) * _parity(factors.perm_c))
        return factors.solve(rhs), float(sign)

    def _solve_banded(self, data: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, float]:
        m, k = self.band_size, self.border
        band = np.zeros((2 * self.lower + self.upper + 1, m))
        at, r, c = self._band
        band[r, c] = data[at]
        permuted = np.empty(self.n)
        permuted[self.position] = rhs
        right = np.zeros((m, k + 1))
        at, r, c = self._right
        right[r, c] = data[at]
        right[:, k] = permuted[:m]
        factors, pivots, solved, info = dgbsv(self.lower, self.upper, band, right, overwrite_ab=1,
                                              overwrite_b=1)
        if info != 0 or not np.all(np.isfinite(solved)):
            raise np.linalg.LinAlgError("the band is singular")
        # det of the band: U's diagonal (row lower + upper of LAPACK's storage), a sign per swap.
        swaps = np.count_nonzero(pivots != np.arange(m))  # (scipy gives them from 0)
        sign = np.prod(np.sign(factors[self.lower + self.upper])) * (-1.0) ** swaps
        x = np.empty(self.n)
        if k:
            below = np.zeros((k, m))
            at, r, c = self._below
            below[r, c] = data[at]
            corner = np.zeros((k, k))
            at, r, c = self._corner
            corner[r, c] = data[at]
            schur = corner - below @ solved[:, :k]
            x[m:] = np.linalg.solve(schur, permuted[m:] - below @ solved[:, k])
            x[:m] = solved[:, k] - solved[:, :k] @ x[m:]
            sign *= np.linalg.slogdet(schur)[0]  # det A = det(band) det(Schur complement)
        else:
            x[:] = solved[:, 0]
            schur = np.zeros((0, 0))
        self.last_schur = schur
        return x[self.position], float(sign)


def _parity(permutation: np.ndarray) -> float:
    """The sign of a permutation: ``(-1)`` to its length less its number of cycles."""
    order, seen, cycles = permutation.tolist(), bytearray(permutation.size), 0
    for start in range(len(order)):
        if not seen[start]:
            cycles += 1
            at = start
            while not seen[at]:
                seen[at] = 1
                at = order[at]
    return -1.0 if (len(order) - cycles) % 2 else 1.0


def _layout(entries: tuple[np.ndarray, np.ndarray], n: int,
            dense: np.ndarray) -> tuple[np.ndarray, int, int, int]:
    """The order with ``dense`` in the border (``(position of each row, band size, lower,
    upper)``): the rest along reverse Cuthill-McKee. ``entries``: the symmetric pattern's
    rows and columns, the diagonal left out."""
    r, c = entries
    out = np.zeros(n, dtype=bool)
    out[dense] = True
    # With the dense ones out, a row coupled only to them (and to itself: a diagonal
    # that may be zero) would leave the band singular (a wait's duration enters the
    # total duration and, linearly, the objective): theirs too.
    out |= np.bincount(r[~out[c]], minlength=n) == 0
    inner = np.flatnonzero(~out)
    index = np.full(n, -1)
    index[inner] = np.arange(inner.size)
    kept = ~out[r] & ~out[c]
    ri, ci = index[r[kept]], index[c[kept]]
    graph = sp.csr_matrix((np.ones(ri.size), (ri, ci)), shape=(inner.size, inner.size))
    order = inner[reverse_cuthill_mckee(graph, symmetric_mode=True)] if inner.size else inner
    position = np.empty(n, dtype=np.int64)
    position[np.r_[order, np.flatnonzero(out)]] = np.arange(n)
    i, j = position[r[kept]], position[c[kept]]
    return position, inner.size, int(np.max(i - j, initial=0)), int(np.max(j - i, initial=0))


def _cost(n: int, m: int, lower: int, upper: int) -> float:
    """Operations to factor the band (with its pivoting's fill) and solve for the border."""
    border = n - m
    if border > _MAX_BORDER:
        return np.inf
    return m * (lower + 1) * (2 * lower + upper + 1) + m * (border + 1) * (2 * lower + upper + 1) + border**3

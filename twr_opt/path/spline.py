"""Parametric cubic splines through points: C2 in the parameter, hence G2.

Each piece is ``P(t) = a + b t + c t^2 + d t^3`` for ``t`` in ``[0, h]``, with
``h`` the chord to the next knot (chord-length parameterisation, so that
``|P'|`` stays near 1 m per unit of parameter). The slopes at the knots solve
the tridiagonal system of second-derivative continuity; the ends are
*natural* (``P'' = 0``, zero curvature) or *clamped* to a given heading with
``|P'| = 1``. ``P'`` and ``P''`` continuous with ``|P'| > 0`` make the heading
and the curvature continuous: the spline is G2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .geometry import Segment

__all__ = ["CubicSegment", "cubic_spline"]


@dataclass(frozen=True)
class CubicSegment(Segment):
    """``P(t) = sum_k coeffs[:, k] t^k`` for ``t`` in ``[0, extent]``.

    ``x``, ``y``: the four coefficients of each coordinate (m per unit of
    parameter to the power ``k``); ``extent``: the parameter range (the chord
    between the knots, m).
    """

    x: tuple[float, float, float, float]
    y: tuple[float, float, float, float]
    extent: float

    def __post_init__(self):
        if not (self.extent > 0 and math.isfinite(self.extent)):
            raise ValueError(f"cubic extent must be positive, got {self.extent!r}")
        if len(self.x) != 4 or len(self.y) != 4 or not np.all(np.isfinite(self.x + self.y)):
            raise ValueError("cubic coefficients must be four finite numbers per coordinate")

    def position(self, s):
        def horner(c):
            return c[0] + s * (c[1] + s * (c[2] + s * c[3]))
        return ca.vertcat(horner(self.x), horner(self.y))

    def points(self, t) -> np.ndarray:
        """Points (n, 2) at local parameters ``t`` (n,)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        powers = t[:, None] ** np.arange(4)[None, :]
        return np.column_stack([powers @ np.asarray(self.x), powers @ np.asarray(self.y)])

    def describe(self) -> dict:
        return {"type": "cubic", "x": list(self.x), "y": list(self.y), "extent": self.extent}


def _solve_tridiagonal(lower, diag, upper, rhs) -> np.ndarray:
    """Thomas algorithm; ``rhs`` (n, k). Diagonally dominant here, no pivoting needed."""
    n = diag.size
    c, d = np.zeros(n), np.zeros_like(rhs)
    c[0], d[0] = upper[0] / diag[0], rhs[0] / diag[0]
    for i in range(1, n):
        m = diag[i] - lower[i] * c[i - 1]
        c[i] = upper[i] / m if i < n - 1 else 0.0
        d[i] = (rhs[i] - lower[i] * d[i - 1]) / m
    for i in range(n - 2, -1, -1):
        d[i] -= c[i] * d[i + 1]
    return d


def cubic_spline(points, heading_start: float | None = None,
                 heading_end: float | None = None) -> list[CubicSegment]:
    """The C2 cubic spline through ``points`` (n, 2) in m, n >= 2, distinct in sequence.

    ``heading_start`` / ``heading_end`` (rad) clamp the end tangents; ``None``
    leaves the end natural (zero curvature there).
    """
    P = np.asarray(points, dtype=float)
    h = np.linalg.norm(np.diff(P, axis=0), axis=1)
    if P.ndim != 2 or P.shape[1] != 2 or P.shape[0] < 2 or np.any(h <= 0):
        raise ValueError("a spline needs two or more distinct points (n, 2)")
    n = P.shape[0]
    lower, diag, upper = np.zeros(n), np.zeros(n), np.zeros(n)
    rhs = np.zeros((n, 2))
    chord = np.diff(P, axis=0) / h[:, None]  # (P[j+1] - P[j]) / h_j
    for j in range(1, n - 1):  # P'' continuous at knot j
        lower[j], diag[j], upper[j] = h[j], 2 * (h[j - 1] + h[j]), h[j - 1]
        rhs[j] = 3 * (h[j] * chord[j - 1] + h[j - 1] * chord[j])
    if heading_start is None:
        diag[0], upper[0], rhs[0] = 2.0, 1.0, 3 * chord[0]
    else:
        diag[0], rhs[0] = 1.0, [math.cos(heading_start), math.sin(heading_start)]
    if heading_end is None:
        lower[-1], diag[-1], rhs[-1] = 1.0, 2.0, 3 * chord[-1]
    else:
        diag[-1], rhs[-1] = 1.0, [math.cos(heading_end), math.sin(heading_end)]
    slopes = _solve_tridiagonal(lower, diag, upper, rhs)
    segments = []
    for j in range(n - 1):
        m0, m1, hj = slopes[j], slopes[j + 1], h[j]
        c2 = (3 * chord[j] - 2 * m0 - m1) / hj
        c3 = (m0 + m1 - 2 * chord[j]) / hj**2
        coeffs = np.column_stack([P[j], m0, c2, c3])
        segments.append(CubicSegment(tuple(map(float, coeffs[0])), tuple(map(float, coeffs[1])),
                                     float(hj)))
    return segments

"""Waypoints smoothed into a G2 path: checks, thinning, the fit.

Why cubic splines rather than clothoids: a G2 clothoid spline (one clothoid
per interval, headings solved so that the curvature matches at the
waypoints) is a nonlinear system that can fail to converge and whose pieces
need Fresnel quadrature; the parametric cubic spline is one tridiagonal
linear solve, always exists for distinct points, is C2 (so G2: heading and
curvature continuous) and is an exact polynomial, cheap for CasADi to
differentiate. Its curvature is not linear in arc length, so the peak
curvature is measured and reported (and trackability checked), not assumed.

A dense planner export is thinned: knots are added greedily, starting from
the two ends, at the point of worst deviation in each interval until every
waypoint lies within ``tolerance`` of the spline; with ``tolerance = 0``
every waypoint is a knot and the path passes through it exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .spline import CubicSegment, cubic_spline

__all__ = ["SplineFit", "fit_waypoints", "check_waypoints", "REVERSAL_DEG", "REPEAT_TOL"]

REVERSAL_DEG = 150.0  # deg: a turn at a waypoint at least this sharp is a reversal
REPEAT_TOL = 1e-6     # m: consecutive waypoints closer than this repeat each other
_MAX_ROUNDS = 60


@dataclass(frozen=True)
class SplineFit:
    """A spline fitted to waypoints.

    ``segments``: the cubic pieces; ``knots``: indices of the waypoints used
    as knots (increasing, first and last included); ``deviation``: the
    distance (m) of every waypoint from the spline, shape (n,);
    ``tolerance`` (m) the bound it met.
    """

    segments: tuple[CubicSegment, ...]
    knots: tuple[int, ...]
    deviation: np.ndarray
    tolerance: float

    @property
    def max_deviation(self) -> float:
        """Largest distance of a waypoint from the path (m)."""
        return float(np.max(self.deviation))


def check_waypoints(points, where: str = "waypoints") -> np.ndarray:
    """Waypoints as an (n, 2) array in m, refused with the index if unusable.

    Refused: fewer than two, not finite, a point repeating the one before
    (closer than ``REPEAT_TOL``), and a reversal (a turn of ``REVERSAL_DEG``
    or more at a point).
    """
    try:
        P = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: must be a list of [x, y] points in m") from None
    if P.ndim != 2 or P.shape[1] != 2:
        raise ValueError(f"{where}: must be a list of [x, y] points in m, got shape {P.shape}")
    if P.shape[0] < 2:
        raise ValueError(f"{where}: need at least two points, got {P.shape[0]}")
    bad = np.flatnonzero(~np.all(np.isfinite(P), axis=1))
    if bad.size:
        raise ValueError(f"{where}[{bad[0]}]: not a finite point: {P[bad[0]].tolist()}")
    step = np.diff(P, axis=0)
    h = np.linalg.norm(step, axis=1)
    rep = np.flatnonzero(h < REPEAT_TOL)
    if rep.size:
        k = int(rep[0]) + 1
        raise ValueError(f"{where}[{k}]: repeats {where}[{k - 1}] ({P[k].tolist()}); remove it")
    u = step / h[:, None]
    turn = np.degrees(np.abs(np.arctan2(u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0],
                                        np.sum(u[:-1] * u[1:], axis=1))))
    rev = np.flatnonzero(turn >= REVERSAL_DEG)
    if rev.size:
        k = int(rev[0]) + 1
        raise ValueError(f"{where}[{k}]: the route turns by {turn[rev[0]]:.1f} deg at {P[k].tolist()}, "
                         f"a reversal (limit {REVERSAL_DEG:g} deg): the robot cannot back up")
    return P


def _deviations(P: np.ndarray, knots: list[int], segments: list[CubicSegment]) -> np.ndarray:
    """Distance of each waypoint from the spline piece between its knots (m)."""
    dev = np.zeros(P.shape[0])
    for j, seg in enumerate(segments):
        lo, hi = knots[j], knots[j + 1]
        if hi - lo < 2:
            continue
        inner = P[lo + 1:hi]
        t = np.linspace(0.0, seg.extent, 64 * (hi - lo) + 1)
        curve = seg.points(t)
        dist = np.linalg.norm(inner[:, None, :] - curve[None, :, :], axis=2)
        k = np.argmin(dist, axis=1)
        # Refine each closest point by Newton on |P(t) - q|^2 (the cubic's own derivatives).
        tk = t[k]
        c = np.array([seg.x, seg.y])  # (2, 4)
        for _ in range(8):
            pos = c @ np.vstack([np.ones_like(tk), tk, tk**2, tk**3])
            d1 = c[:, 1:] @ np.vstack([np.ones_like(tk), 2 * tk, 3 * tk**2])
            d2 = c[:, 2:] @ np.vstack([2 * np.ones_like(tk), 6 * tk])
            r = pos - inner.T
            g, H = np.sum(r * d1, axis=0), np.sum(d1 * d1 + r * d2, axis=0)
            tk = np.clip(tk - g / np.where(H > 0, H, 1.0), 0.0, seg.extent)
        pos = c @ np.vstack([np.ones_like(tk), tk, tk**2, tk**3])
        dev[lo + 1:hi] = np.minimum(np.linalg.norm(pos - inner.T, axis=0), dist.min(axis=1))
    return dev


def fit_waypoints(points, heading_start: float | None = None, heading_end: float | None = None,
                  tolerance: float = 0.0, where: str = "waypoints") -> SplineFit:
    """A G2 cubic spline through (``tolerance = 0``) or near the waypoints.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Waypoints (m), checked by ``check_waypoints``.
    heading_start, heading_end : float, optional
        Tangent headings at the ends (rad); ``None``: natural end (zero curvature).
    tolerance : float
        Largest distance of a waypoint from the path (m); 0 makes every
        waypoint a knot.
    where : str
        Name of the waypoints in messages.
    """
    P = check_waypoints(points, where)
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"{where}: tolerance must be a non-negative number of metres, got {tolerance!r}")
    for name, value in (("heading_start", heading_start), ("heading_end", heading_end)):
        if value is not None and not math.isfinite(value):
            raise ValueError(f"{where}: {name} must be finite, got {value!r}")
    n = P.shape[0]
    knots = list(range(n)) if tolerance == 0 else [0, n - 1]
    for _ in range(_MAX_ROUNDS):
        segments = cubic_spline(P[knots], heading_start, heading_end)
        dev = _deviations(P, knots, segments)
        add = []
        for j in range(len(knots) - 1):
            lo, hi = knots[j], knots[j + 1]
            if hi - lo >= 2:
                k = lo + 1 + int(np.argmax(dev[lo + 1:hi]))
                if dev[k] > tolerance:
                    add.append(k)
        if not add:
            return SplineFit(tuple(segments), tuple(knots), dev, float(tolerance))
        knots = sorted(set(knots) | set(add))
    knots = list(range(n))  # every waypoint a knot: the spline passes through each
    segments = cubic_spline(P, heading_start, heading_end)
    return SplineFit(tuple(segments), tuple(knots), np.zeros(n), float(tolerance))

"""Waypoints smoothed into a G2 path: checks, thinning, the fit.

Why cubic splines rather than clothoids: a G2 clothoid spline (one clothoid
per interval, headings solved so that the curvature matches at the
waypoints) is a nonlinear system that can fail to converge and whose pieces
need Fresnel quadrature; the parametric cubic spline is one tridiagonal
linear solve, always exists for distinct points, is C2 (so G2: heading and
curvature continuous) and is an exact polynomial, cheap for CasADi to
differentiate. Its curvature is not linear in arc length, so the peak
curvature is measured and reported (and trackability checked), not assumed.

The fit keeps within ``tolerance`` of the designer's route, the straight
lines between the waypoints, measured densely both ways
(``fit_deviation.py``): knots are added greedily, starting from the two
ends, at the waypoint of worst deviation in each interval until the spline
is within ``tolerance`` of every waypoint and of every point of the
polyline between them, and the polyline within ``tolerance`` of the
spline. A dense planner export is so thinned to a few knots. Where even a
knot at every waypoint leaves the spline farther off (sparse waypoints
around a sharp turn: the cubic swings out beside it), the fit is refused
with the place and the amount, never bent off the route in silence.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .fit_deviation import SPACING, Polyline, interval_deviations, turn_angles
from .spline import CubicSegment, cubic_spline

__all__ = ["SplineFit", "fit_waypoints", "check_waypoints", "REVERSAL_DEG", "REPEAT_TOL", "DEFAULT_TOLERANCE",
           "MIN_TOLERANCE"]

REVERSAL_DEG = 150.0      # deg: a turn at a waypoint at least this sharp is a reversal
REPEAT_TOL = 1e-6         # m: consecutive waypoints closer than this repeat each other
DEFAULT_TOLERANCE = 0.01  # m: how far the fit may run from the waypoints' polyline
MIN_TOLERANCE = 1e-3      # m: the least (the fit is sampled every tolerance / 5)


@dataclass(frozen=True)
class SplineFit:
    """A spline fitted to waypoints.

    ``segments``: the cubic pieces; ``knots``: indices of the waypoints used
    as knots (increasing, first and last included); ``deviation``: the
    distance (m) of every waypoint from the spline, shape (n,);
    ``path_deviation`` (m): the two-sided distance between the spline and the
    polyline through the waypoints, sampled densely, largest near
    ``path_deviation_at`` (x, y in m); ``tolerance`` (m) the bound both met.
    """

    segments: tuple[CubicSegment, ...]
    knots: tuple[int, ...]
    deviation: np.ndarray
    path_deviation: float
    path_deviation_at: tuple[float, float]
    tolerance: float

    @property
    def max_deviation(self) -> float:
        """Largest distance (m) between the path and the waypoints' polyline (densely measured)."""
        return max(self.path_deviation, float(np.max(self.deviation)))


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
        # The nearest sample by a k-d tree: the table of every distance took 64 m^2 of them for m
        # waypoints (gigabytes for a planner's export of a few thousand, at the first round).
        nearest, k = cKDTree(seg.points(t)).query(inner)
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
        dev[lo + 1:hi] = np.minimum(np.linalg.norm(pos - inner.T, axis=0), nearest)
    return dev


def _refusal(P: np.ndarray, worst, tolerance: float, where: str) -> ValueError:
    """The one-line refusal of a fit that stays ``worst.value`` m off between knots ``worst.lo``
    and ``worst.hi``: where, by how much, the sharpest turn near it and what to do."""
    turns = turn_angles(P)
    near = range(max(1, worst.lo - 2), min(P.shape[0] - 1, worst.hi + 3))
    turn = max(near, key=lambda k: turns[k], default=None)
    cause = "" if turn is None or turns[turn] < 1.0 else \
        f" (the spline swings out beside the {turns[turn]:.0f} deg turn at {where}[{turn}])"
    between = f"{where}[{worst.lo}] and {where}[{worst.hi}]"
    return ValueError(
        f"{where}: between {between} the smoothed path runs {100 * worst.value:.2g} cm from the straight "
        f"lines through the waypoints, near x = {worst.at[0]:.3f}, y = {worst.at[1]:.3f} m, beyond the "
        f"tolerance of {100 * tolerance:.3g} cm{cause}: give more waypoints there (every few cm, as a "
        "planner exports), or the route as segments (line, clothoid, arc) in a route file, or, if the "
        "path may run that far off, a larger tolerance (m: --route-tolerance for a CSV, tolerance = ... "
        "in a route file with the waypoints)")


def fit_waypoints(points, heading_start: float | None = None, heading_end: float | None = None,
                  tolerance: float = DEFAULT_TOLERANCE, where: str = "waypoints") -> SplineFit:
    """A G2 cubic spline within ``tolerance`` of the polyline through the waypoints.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Waypoints (m), checked by ``check_waypoints``.
    heading_start, heading_end : float, optional
        Tangent headings at the ends (rad); ``None``: natural end (zero curvature).
    tolerance : float
        Largest distance (m, at least ``MIN_TOLERANCE``) between the path and the
        straight lines through the waypoints, both ways, sampled densely
        (``fit_deviation.py``).
    where : str
        Name of the waypoints in messages.

    Raises
    ------
    ValueError
        If no choice of waypoints as knots keeps within ``tolerance``: names the
        waypoints between which, how far and where.
    """
    P = check_waypoints(points, where)
    if isinstance(tolerance, bool) or not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance)
                                           and tolerance > 0):
        raise ValueError(f"{where}: tolerance must be a positive number of metres (how far the path may run "
                         f"from the straight lines between the waypoints; a smooth path cannot follow "
                         f"their corners exactly), got {tolerance!r}")
    if tolerance < MIN_TOLERANCE:
        raise ValueError(f"{where}: tolerance {tolerance:g} m is below the {MIN_TOLERANCE:g} m a fit can be "
                         "held to (it is measured every fifth of the tolerance along the route)")
    for name, value in (("heading_start", heading_start), ("heading_end", heading_end)):
        if value is not None and not math.isfinite(value):
            raise ValueError(f"{where}: {name} must be finite, got {value!r}")
    n = P.shape[0]
    polyline = Polyline(P, min(SPACING, tolerance / 5))
    knots = [0, n - 1]
    while True:  # every round adds a knot or ends: at most n rounds
        segments = cubic_spline(P[knots], heading_start, heading_end)
        dev = _deviations(P, knots, segments)
        dense = interval_deviations(polyline, knots, segments)
        add, stuck = [], []
        for j, interval in enumerate(dense):
            lo, hi = knots[j], knots[j + 1]
            if hi - lo >= 2 and np.max(dev[lo + 1:hi]) > tolerance:
                add.append(lo + 1 + int(np.argmax(dev[lo + 1:hi])))
            elif interval.value > tolerance and hi - lo >= 2:  # the waypoint nearest the worst place
                inner = P[lo + 1:hi]
                add.append(lo + 1 + int(np.argmin(np.linalg.norm(inner - interval.at, axis=1))))
            elif interval.value > tolerance:
                stuck.append(interval)
        if add:
            knots = sorted(set(knots) | set(add))
            continue
        if stuck:
            raise _refusal(P, max(stuck, key=lambda d: d.value), tolerance, where)
        worst = max(dense, key=lambda d: d.value)
        return SplineFit(tuple(segments), tuple(knots), dev, worst.value, worst.at, float(tolerance))

"""How far a fitted spline runs from the waypoints' polyline, measured densely.

The designer's route is the polyline through the waypoints (for a planner's
export every few cm it is the planned path to well under a millimetre). The
deviation of a fit is the two-sided distance between the spline and that
polyline: the largest distance of a point of the spline from the polyline,
and of a point of the polyline (its corners included) from the spline, both
sampled every ``spacing`` m. A spline that swings out between two waypoints
(a cubic through sparse waypoints overshoots beside a sharp turn) or cuts a
corner is caught wherever it does so, not only at the waypoints.

Each sampled point is measured exactly against the segments next to its
nearest samples on the other curve (a k-d tree; the spline taken as the
chords between its samples), so the distance is understated by no more than
the chord error (about ``spacing^2 kappa / 8``) and what a smooth maximum
hides between two samples: micrometres (against brute force: 1e-7 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["Polyline", "IntervalDeviation", "interval_deviations", "turn_angles", "SPACING"]

SPACING = 2e-3  # m: the sampling of both curves (at most a fifth of the tolerance)
_NEAREST = 4    # candidate samples per point


def _segment_distance(X: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Distance of each point X[i] from the segment A[i] -> B[i] (all (m, 2))."""
    AB = B - A
    L2 = np.sum(AB * AB, axis=1)
    t = np.clip(np.sum((X - A) * AB, axis=1) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    return np.linalg.norm(X - (A + t[:, None] * AB), axis=1)


def _nearest_chord(X: np.ndarray, S: np.ndarray, tree: cKDTree) -> np.ndarray:
    """Distance of each X from the chain of samples S (sample i joined to i + 1): exact
    against the chords next to the nearest samples."""
    k = min(_NEAREST, S.shape[0])
    _, idx = tree.query(X, k=k)
    idx = idx.reshape(X.shape[0], k)
    best = np.full(X.shape[0], np.inf)
    for c in range(k):
        i = idx[:, c]
        best = np.minimum(best, _segment_distance(X, S[i], S[np.minimum(i + 1, S.shape[0] - 1)]))
        best = np.minimum(best, _segment_distance(X, S[np.maximum(i - 1, 0)], S[i]))
    return best


@dataclass
class Polyline:
    """The straight lines between the waypoints ``P`` (n, 2), sampled every ``spacing`` m."""

    P: np.ndarray
    spacing: float

    def __post_init__(self):
        h = np.linalg.norm(np.diff(self.P, axis=0), axis=1)
        counts = np.maximum(1, np.ceil(h / self.spacing).astype(int))
        edge = np.repeat(np.arange(h.size), counts)
        start = np.repeat(np.cumsum(counts) - counts, counts)
        t = (np.arange(edge.size) - start) / counts[edge]
        samples = self.P[edge] + t[:, None] * (self.P[edge + 1] - self.P[edge])
        self.samples = np.vstack([samples, self.P[-1:]])
        self.edge = np.append(edge, h.size - 1)  # the last waypoint closes the last edge
        self._tree = cKDTree(self.samples)

    def distance(self, X: np.ndarray) -> np.ndarray:
        """Distance (m) of each point X (m, 2) from the polyline."""
        return _nearest_chord(X, self.samples, self._tree)


@dataclass(frozen=True)
class IntervalDeviation:
    """The deviation between knots ``lo`` and ``hi``: ``value`` (m), largest near ``at`` (x, y)."""

    lo: int
    hi: int
    value: float
    at: tuple[float, float]


def _spline_samples(segments, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Points of every piece (about ``spacing`` apart along it) and the piece of each."""
    points, piece = [], []
    for j, seg in enumerate(segments):
        coarse = seg.points(np.linspace(0.0, seg.extent, 65))
        length = float(np.sum(np.linalg.norm(np.diff(coarse, axis=0), axis=1)))
        n = max(2, int(math.ceil(length / spacing)) + 1)
        points.append(seg.points(np.linspace(0.0, seg.extent, n)))
        piece.append(np.full(n, j))
    return np.vstack(points), np.concatenate(piece)


def interval_deviations(polyline: Polyline, knots, segments) -> list[IntervalDeviation]:
    """The two-sided deviation of the spline ``segments`` (one per pair of ``knots``) from
    ``polyline`` in each knot interval."""
    knots = np.asarray(knots)
    S, piece = _spline_samples(segments, polyline.spacing)  # one chain: the pieces share their knots
    out_spline = polyline.distance(S)
    Q = polyline.samples
    out_poly = _nearest_chord(Q, S, cKDTree(S))
    q_interval = np.searchsorted(knots, polyline.edge, side="right") - 1
    result = []
    for j in range(len(segments)):
        mine_s, mine_q = piece == j, q_interval == j
        ds, dq = out_spline[mine_s], out_poly[mine_q]
        i_s, i_q = int(np.argmax(ds)), int(np.argmax(dq))
        if ds[i_s] >= dq[i_q]:
            value, at = float(ds[i_s]), S[mine_s][i_s]
        else:
            value, at = float(dq[i_q]), Q[mine_q][i_q]
        result.append(IntervalDeviation(int(knots[j]), int(knots[j + 1]), value,
                                        (float(at[0]), float(at[1]))))
    return result


def turn_angles(P: np.ndarray) -> np.ndarray:
    """The turn (deg, >= 0) of the polyline at each waypoint (0 at the ends), shape (n,)."""
    u = np.diff(P, axis=0)
    u = u / np.linalg.norm(u, axis=1)[:, None]
    turn = np.degrees(np.abs(np.arctan2(u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0],
                                        np.sum(u[:-1] * u[1:], axis=1))))
    return np.concatenate([[0.0], turn, [0.0]])

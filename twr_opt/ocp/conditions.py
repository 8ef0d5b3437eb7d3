"""What a route asks of a motion besides the robot's limits: grades, speed limits and
friction per segment, and the speeds at its ends.

A plain ``Path`` (the paper's) asks nothing: every segment takes the solve's
``gamma`` and limits, and the motion runs from rest to rest. A ``Route``
(``path.route``) may give per segment a grade ``gamma`` (each segment
planar: the plane changes at the joint, ``x`` still up the slope), a
``speed_limit`` for H (m/s) and a ``friction`` limit, and ``start_speed`` /
``end_speed`` of H (m/s) so that a long route can be cut into legs.

Where a segment sets none, the solve's value applies (``gamma``,
``friction``; no speed limit). A joint belongs to the segment after it
(``Route.segment_at``); where the grade changes at a joint, the limits at
the joint's node also hold with the grade of the segment before it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..path.geometry import Path

__all__ = ["RouteConditions", "ROUTE_ONLY_FRICTION", "differ"]

# Where only some of a route's segments set a friction limit, the NLP gives the others this
# one: no limit in effect (a wheel needs friction 1e3 only at a vanishing load); the checks
# and the results take it for none.
ROUTE_ONLY_FRICTION = 1e3


def _per_segment(values, n: int) -> np.ndarray:
    """A float array with NaN where a segment sets no value."""
    if values is None:
        return np.full(n, np.nan)
    return np.array([np.nan if v is None else float(v) for v in values], dtype=float)


@dataclass(frozen=True)
class RouteConditions:
    """Per-segment values of a path (NaN: the solve's value applies), and its end speeds.

    Attributes
    ----------
    breakpoints : ndarray (n_seg + 1,)
        Segment joints in ``p``.
    grades : ndarray (n_seg,)
        ``gamma`` per segment (rad) or NaN.
    speed_limits : ndarray (n_seg,)
        Speed limit of H per segment (m/s) or NaN.
    frictions : ndarray (n_seg,)
        Friction limit per segment or NaN.
    start_speed, end_speed : float
        Speed of H at the ends (m/s).
    """

    breakpoints: np.ndarray
    grades: np.ndarray
    speed_limits: np.ndarray
    frictions: np.ndarray
    start_speed: float = 0.0
    end_speed: float = 0.0

    @classmethod
    def of(cls, path: Path) -> RouteConditions:
        """The conditions of ``path`` (a ``Route`` or a plain ``Path``)."""
        n = len(path.segments)
        return cls(np.asarray(path.breakpoints, dtype=float),
                   _per_segment(getattr(path, "gammas", None), n),
                   _per_segment(getattr(path, "speed_limits", None), n),
                   _per_segment(getattr(path, "frictions", None), n),
                   float(getattr(path, "start_speed", 0.0)), float(getattr(path, "end_speed", 0.0)))

    @cached_property  # read by every result's check
    def has_grades(self) -> bool:
        """Some segment sets its own grade."""
        return bool(np.any(np.isfinite(self.grades)))

    @cached_property
    def has_speed_limits(self) -> bool:
        return bool(np.any(np.isfinite(self.speed_limits)))

    @cached_property
    def has_frictions(self) -> bool:
        return bool(np.any(np.isfinite(self.frictions)))

    @property
    def moving_ends(self) -> bool:
        """The motion starts or ends moving (no wait at rest there)."""
        return self.start_speed > 0 or self.end_speed > 0

    def segment_at(self, p) -> np.ndarray:
        """Segment index of each ``p`` (a joint belongs to the segment after it)."""
        k = np.searchsorted(self.breakpoints, np.asarray(p, dtype=float), side="right") - 1
        return np.clip(k, 0, self.grades.size - 1)

    def grade(self, p, gamma) -> np.ndarray:
        """``gamma`` (rad) at each ``p`` (numbers): the segment's own, else ``gamma``."""
        own = self.grades[self.segment_at(p)]
        return np.where(np.isnan(own), float(gamma), own)

    def friction_limits(self, segments, friction: float | None) -> np.ndarray:
        """The friction limit on each of ``segments``: the segment's own where it sets one,
        else ``friction`` (the solve's); NaN where there is none (``friction`` None or
        ``ROUTE_ONLY_FRICTION``)."""
        solve = np.nan if friction is None or friction >= ROUTE_ONLY_FRICTION else float(friction)
        own = self.frictions[np.asarray(segments, dtype=int)]
        return np.where(np.isnan(own), solve, own)

    def grade_rows(self, segments, gamma):
        """The grade at points of the given ``segments`` (int array) as a row: the
        segment's own where it has one, else ``gamma`` (a CasADi scalar)."""
        own = self.grades[np.asarray(segments, dtype=int)]
        if np.all(np.isnan(own)):
            return gamma
        mask = ca.DM(np.isnan(own).astype(float)[None, :])
        return mask * gamma + ca.DM(np.nan_to_num(own)[None, :])

    def joint_changes(self) -> list[tuple[int, int]]:
        """``(joint index k, segment before)`` of every joint ``breakpoints[k]`` where the
        grade, the speed limit or the friction limit may change (one of the two segments
        sets its own): the limits at its node must hold on both sides."""
        return [(k, k - 1) for k in range(1, self.grades.size)
                if any(differ(values[k - 1], values[k]) for values in (self.grades, self.speed_limits,
                                                                       self.frictions))]


def differ(a: float, b: float) -> bool:
    """Two segments' values differ (NaN: the solve's; two NaN are the same)."""
    return not (np.isnan(a) and np.isnan(b)) and not a == b


def _number(x) -> bool:
    return isinstance(x, (int, float, np.floating, np.integer))

"""How the outputs name a case's inclination: its gamma, or the route's own grades.

A route may set the grade of every segment (``grades_everywhere``): then no single
gamma applies, and the solves take none. Inside the package such a case is still
keyed by one number (its first segment's grade: ``CaseResult.gamma``, the
comparison's rows), but no output shows that number as gamma. Every label goes
through ``grade_label``, one wording, "the route's grades":

- text (messages, titles, legends, findings): ``on the route's grades (5, -2, 0, 0, 1 deg)``
  where a single gamma reads ``gamma = 0.0872665 rad``;
- file names: ``route-grades`` where a single gamma gives ``gamma_5deg``
  (``dragging_route-grades_min-time.csv``, not ``dragging_gamma_5deg_min-time.csv``);
- a table's gamma cell: ``route``;

and a CSV's or JSON's gamma column holds no number (``gamma_value``: None, written
empty or ``null``). A route that grades some of its segments only keeps the gamma
label: the solve's gamma applies on the others.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["ROUTE_GRADES", "FORMS", "route_grades", "grades_everywhere", "grade_label", "gamma_value"]

#: The wording: what every output says in place of a gamma on a route that grades every segment.
ROUTE_GRADES = "the route's grades"
#: The route's grades in each form of ``grade_label`` (text: followed by the grades in degrees).
FORMS = {"text": f"on {ROUTE_GRADES}", "file": "route-grades", "cell": "route"}
_LISTED = 8  # at most this many grades are listed one by one


def route_grades(path) -> tuple[float, ...] | None:
    """The grade of each segment (rad) when the route sets every one; None when a single
    gamma applies somewhere (a path without grades, or a route that grades some segments)."""
    grades = getattr(path, "gammas", ())
    if not grades or any(g is None for g in grades):
        return None
    return tuple(float(g) for g in grades)


def grades_everywhere(path) -> bool:
    """Whether the route sets the grade of every segment: the solve's gamma then applies
    nowhere, and the problem takes none (``solve(gamma=None)``)."""
    return route_grades(path) is not None


def _degrees(grades: Sequence[float]) -> str:
    deg = [f"{math.degrees(g) + 0.0:.4g}" for g in grades]  # + 0.0: no "-0"
    if len(set(deg)) == 1:
        return f"{deg[0]} deg on every segment"
    if len(deg) > _LISTED:
        low, high = (f"{math.degrees(g) + 0.0:.4g}" for g in (min(grades), max(grades)))
        return f"{low} to {high} deg over {len(deg)} segments"
    return ", ".join(deg) + " deg"


def grade_label(gamma: float, grades: Sequence[float] | None, single: str = "gamma = {rad:.6g} rad",
                form: str = "text") -> str:
    """The label of a case's inclination (module notes).

    ``single`` is formatted with ``rad`` (``gamma``) and ``deg`` (in degrees) where one
    gamma applies (``grades`` None, as from ``route_grades``); otherwise the route's
    grades in ``form`` (``FORMS``): ``"text"`` with the grades in degrees,
    ``"file"`` for file names, ``"cell"`` for a table's gamma column.
    """
    if grades is None:
        return single.format(rad=gamma, deg=math.degrees(gamma))
    if form not in FORMS:
        raise ValueError(f"form must be one of {', '.join(FORMS)}, got {form!r}")
    return f"{FORMS[form]} ({_degrees(grades)})" if form == "text" else FORMS[form]


def gamma_value(gamma: float, grades: Sequence[float] | None, degrees: bool = False) -> float | None:
    """What a CSV's or JSON's gamma column holds: ``gamma`` (rad, or in ``degrees``), or
    None (written empty, or ``null``) on the route's grades."""
    if grades is not None:
        return None
    return math.degrees(gamma) if degrees else float(gamma)

"""What the comparison report's setup says of the path, the robot and the grades.

``report_text.render_markdown`` opens its setup with these: the path (the
paper's sine, or a custom path), the parameters that differ from the paper's
table, and, on a route that sets the grade of every segment, those grades
(no single gamma applies there: ``path.grade_label``).
"""

from __future__ import annotations

from ..model.params import PARAM_NAMES, RobotParams
from ..path.grade_label import grade_label, route_grades

__all__ = ["path_text", "overrides", "grades_lines"]


def path_text(paper) -> str:
    """The path of ``paper`` (a ``PaperResults``): the paper's sine between its lines, or a custom path."""
    spec = paper.path.spec
    if spec.get("type") != "paper":
        return "a custom path"
    return (f"one period of y = {spec['amplitude']:g} sin(2π x / {spec['period']:g}) between tangent lines "
            f"of {spec['lead_in']:g} m and {spec['lead_out']:g} m")


def overrides(params: RobotParams) -> str:
    """`` with l2 = 0.05 m, ...``: the parameters that differ from the paper's table ("" if none)."""
    table = RobotParams.paper()
    changed = [f"{n} = {getattr(params, n):g} {params.unit(n)}".rstrip() for n in PARAM_NAMES
               if not (n == "N0" and params.n0_mode != "set") and getattr(params, n) != getattr(table, n)]
    return f" with {', '.join(changed)}" if changed else ""


def grades_lines(paper) -> list[str]:
    """The setup's bullet on the grades where the route sets every segment's, else none."""
    grades = route_grades(paper.path)
    if grades is None:
        return []
    return [f"- Grades: the route sets the grade of every segment, so no single γ applies: every run is "
            f"{grade_label(paper.cases[0].gamma, grades)}; the tables show γ as *route*, the files are named "
            "`route-grades` and `comparison.csv` leaves `gamma` and `gamma_deg` empty."]

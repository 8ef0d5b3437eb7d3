"""Which motor for the compared motions: every drive's verdict on every run of a comparison.

For ``twr-opt compare --drive FILE``: each valid run (the paper's motion, the
min-torque and the min-time profile, per layout and inclination) is judged by
each drive's exact model (``drive.sizing``: peak and RMS current, terminal
voltage, motor speed; battery energy) on the run's own dense samples and
quadrature weights, so the drives section of the report reads off which drive
carries which motion. The samples' wheel accelerations come from the path
dynamics of the run's layout (the motion's ``p, dp, ddp``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..drive.electrical import duty_figures
from ..drive.params import DriveParams
from ..drive.sizing import SizingVerdict, size_duty
from ..model.layout import Layout
from ..ocp import PathDynamics
from ..path.grade_label import gamma_value, route_grades
from ..path.tracking import PathTracking
from .comparison import Comparison

__all__ = ["DriveRun", "drive_verdicts"]


@dataclass(frozen=True)
class DriveRun:
    """One drive on one run of the comparison (``verdict`` None where the run failed or is invalid);
    ``grades``: the route's own where it grades every segment (``path.grade_label``), else None."""

    drive: DriveParams
    layout: Layout
    gamma: float
    profile: str
    verdict: SizingVerdict | None
    grades: tuple[float, ...] | None = None

    def as_dict(self) -> dict:
        """For ``comparison.json``: the run, and the verdict's ratios, energy and reasons."""
        out = {"drive": self.drive.name, "layout": self.layout.value,
               "gamma": gamma_value(self.gamma, self.grades), "profile": self.profile,
               "pass": self.verdict is not None and self.verdict.passed}
        return out | ({} if self.verdict is None else self.verdict.as_dict())


def drive_verdicts(comparison: Comparison, drives: Sequence[DriveParams]) -> list[DriveRun]:
    """Every drive on every run of ``comparison`` (module notes)."""
    s, params = comparison.settings, comparison.params
    path, d = comparison.paper.path, comparison.paper.settings.track_offset
    dynamics = {layout: PathDynamics(PathTracking(path, params, layout, d), wheel_loads=s.wheel_loads)
                for layout in s.layouts}
    rows, grades = [], route_grades(path)
    for run in comparison.runs:
        if not run.valid:
            rows += [DriveRun(drive, run.layout, run.gamma, run.profile, None, grades) for drive in drives]
            continue
        x = run.samples
        rates = dynamics[run.layout].evaluate(x["p"], x["dp"], x["ddp"], run.gamma, params.vector())
        histories = {k: x[k] for k in ("t", "dalpha1", "dalpha2", "M1", "M2")} | \
            {k: rates[k] for k in ("ddalpha1", "ddalpha2")}
        for drive in drives:
            verdict = size_duty(drive, duty_figures(drive, histories, x["w"]))
            rows.append(DriveRun(drive, run.layout, run.gamma, run.profile, verdict, grades))
    return rows

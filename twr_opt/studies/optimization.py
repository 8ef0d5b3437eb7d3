"""Optimal velocity profiles along a path, per layout and inclination (``twr-opt optimize``).

Two ways to solve (``MESHES``):

- ``"refined"`` (the default): each case by adaptive mesh refinement
  (``refined_mesh.refine_case``: the conic min-time where it applies, the
  NLP otherwise) until every limit of the problem holds between the nodes,
  the per-wheel friction and no-lift-off limits included. A refinement whose
  budget is spent gives its last solve, marked invalid by its verdict.
- ``"fixed"``: one ``VelocityProfileProblem`` per layout on the grid given,
  every inclination re-solved warm from the last success (the problem
  repeats a failed warm start cold, ``OptimalProfile.start``).

The time objectives hold the robot to ``ocp.spec.DEFAULT_LIMITS`` (torque,
wheel speed; not with a drive, whose envelope bounds both), and every
objective but min-torque to ``DEFAULT_TRACTION`` (friction 0.8 per wheel,
every load >= 1 N), unless told otherwise: without the last two the fastest
motion on the paper's path lifts the caster (N3 down to -2.7 N) and needs
friction up to 1.3, and the least battery energy starts with a burst that
slips (friction 2.9 to 3.2): their results are invalid. Min-torque is solved
as the paper poses it.

The paper's own profile on the same path is computed alongside, as the
reference of the comparison and the figures; its duration is the default
``T`` of the fixed-duration objectives.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field, fields

import numpy as np

from ..drive.params import DriveParams
from ..model.layout import Layout
from ..model.loads import parse_load_model
from ..model.params import RobotParams
from ..ocp import LIMITS, OptimalProfile, PathDynamics, Scheme, VelocityProfileProblem
from ..ocp.histories import motion_histories
from ..ocp.problem import MAX_INTERVALS
from ..ocp.spec import (
    DEFAULT_TRACTION,
    DRIVE_LIMITS,
    OBJECTIVE_SPECS,
    OBJECTIVES,
    auto_scheme,
    objective_spec,
    problem_limits,
    solve_values,
    with_default_limits,
)
from ..paper.case import CaseResult, PaperSettings, run_layout
from ..path.geometry import Path
from ..path.grade_label import grade_label, grades_everywhere, route_grades
from ..path.phases import PhaseProfile
from ..path.route import Route
from ..path.tracking import PathTracking
from ..util.checks import check_integer, check_number
from ..util.progress import Progress, quiet
from ..util.quadrature import integrate
from .refined_mesh import refine_case, solve_record

__all__ = ["OptimizeSettings", "CaseOutcome", "solve_layout", "VALUE_LIMITS", "BOX_OBJECTIVES", "MESHES",
           "intervals_for", "path_length", "grades_everywhere", "TRACTION_OBJECTIVES", "check_case",
           "paper_reference"]

#: The objectives that need no drive.
BOX_OBJECTIVES = tuple(name for name, spec in OBJECTIVE_SPECS.items()
                       if not set(spec.required_limits) & set(DRIVE_LIMITS))
MESHES = ("refined", "fixed")
#: The objectives held to ``DEFAULT_TRACTION`` unless told otherwise: all but the paper's
#: min-torque, which is solved as the paper poses it (a duration too short for the robot then
#: shows as an invalid result, not as no result).
TRACTION_OBJECTIVES = tuple(name for name in OBJECTIVES if name != "min-torque")
_FIXED_INTERVALS = 100  # the fixed mesh's default N


def path_length(path: Path) -> float:
    """Arc length of the path (m)."""
    return path.length if isinstance(path, Route) else Route(path.segments).length


def intervals_for(path: Path, resolution: float) -> int:
    """``ceil(resolution * length)`` intervals (``resolution`` per metre of the path's
    arc length), at least one per segment; ValueError beyond ``MAX_INTERVALS``."""
    resolution = check_number("resolution", resolution, positive=True)
    length = path_length(path)
    n = max(math.ceil(resolution * length), len(path.segments), 2)
    if n > MAX_INTERVALS:
        raise ValueError(f"resolution {resolution:g} per metre gives {n} intervals on this {length:.4g} m "
                         f"path, more than the {MAX_INTERVALS} this machine can build (the build alone "
                         f"would take minutes and gigabytes); at most {MAX_INTERVALS / length:.4g} per metre")
    return n


@dataclass(frozen=True)
class OptimizeSettings:
    """What ``solve_layout`` solves, checked on construction (ValueError naming the field).

    Parameters
    ----------
    objective : str
        One of ``ocp.OBJECTIVES`` (``min-energy`` needs a drive).
    paper : PaperSettings
        The paper's path (unless ``route``), the tracked point, the layouts and the inclinations.
    duration : float, optional
        ``T`` of the fixed-duration objectives (s); None: the paper profile's on the same path.
    torque_limit, wheel_speed_limit, friction, lift_off : float, optional
        Limits of the problem (N m, rad/s, friction coefficient per wheel, least
        wheel load in N, >= 0); None where it has none. The time objectives take
        ``DEFAULT_LIMITS`` (no drive) and ``TRACTION_OBJECTIVES`` take
        ``DEFAULT_TRACTION`` for those left out, except the names in ``no_default``.
    weight : float, optional
        ``w`` of time-energy (1/(N^2 m^2), or 1/J with a drive), required there.
    drive : DriveParams, optional
        The motor and gearbox: its envelope (limit ``drive``) bounds the motion,
        the energy objectives are its battery's.
    rms_current : bool
        Also hold the RMS current to the drive's continuous rating (``current_rms``).
    wheel_loads : {"dynamic", "paper"}
    route : Path, optional
        The route of H; None: the paper's path of ``paper``.
    intervals : int, optional
        ``N`` (of the first grid, refined); None: 100 on the fixed mesh, the
        refinement's own first grid otherwise. At most ``MAX_INTERVALS``.
    resolution : float, optional
        Intervals per metre of the path instead of ``intervals``.
    scheme : str, optional
        The NLP's collocation scheme; None: the objective's (``ocp.spec.AUTO_SCHEMES``;
        the cone program for min-time where it applies on the refined mesh).
    mesh : {"refined", "fixed"}
    no_default : tuple of str
        Limits not to default (``"friction"``, ``"lift_off"``).
    """

    objective: str
    paper: PaperSettings = field(default_factory=PaperSettings)
    duration: float | None = None
    torque_limit: float | None = None
    wheel_speed_limit: float | None = None
    weight: float | None = None
    friction: float | None = None
    lift_off: float | None = None
    drive: DriveParams | None = None
    rms_current: bool = False
    wheel_loads: str = "dynamic"
    route: Path | None = None
    intervals: int | None = None
    resolution: float | None = None
    scheme: str | None = None
    mesh: str = "refined"
    no_default: tuple[str, ...] = ()

    def __post_init__(self):
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}, got {self.objective!r}")
        spec = objective_spec(self.objective)
        if self.drive is not None and not isinstance(self.drive, DriveParams):
            raise ValueError("drive must be a DriveParams")
        if spec.battery and self.drive is None:
            raise ValueError(f"{self.objective} is the battery's energy: give a drive (--drive FILE)")
        if self.rms_current and self.drive is None:
            raise ValueError("the RMS-current limit is the drive's continuous rating: give a drive")
        if self.mesh not in MESHES:
            raise ValueError(f"mesh must be one of {', '.join(MESHES)}, got {self.mesh!r}")
        object.__setattr__(self, "wheel_loads", parse_load_model(self.wheel_loads))
        given = {name: getattr(self, name) for name in VALUE_LIMITS}
        if self.drive is None:
            given = with_default_limits(spec, given)
        if self.objective in TRACTION_OBJECTIVES:
            for name, value in DEFAULT_TRACTION.items():
                if given.get(name) is None and name not in self.no_default:
                    given[name] = value
        names = [n for n in VALUE_LIMITS if given.get(n) is not None]
        names += ["drive"] * (self.drive is not None) + ["current_rms"] * self.rms_current
        duration = check_number("duration", self.duration, positive=True, required=False)
        # The paper profile's duration, the default T, is known only once that profile is
        # computed: 1 s stands in for it here (any positive number checks the same).
        stand_in = 1.0 if spec.fixed_duration and duration is None else duration
        values = solve_values(spec, problem_limits(spec, names), stand_in, self.weight, given)
        for name in VALUE_LIMITS:
            object.__setattr__(self, name, values.get(name))
        object.__setattr__(self, "weight", values.get("weight"))
        object.__setattr__(self, "duration", duration)
        if self.scheme is not None:
            object.__setattr__(self, "scheme", Scheme.parse(self.scheme).name)
        if self.intervals is not None and self.resolution is not None:
            raise ValueError("give the intervals or a resolution per metre, not both")
        if self.resolution is not None:
            object.__setattr__(self, "resolution", check_number("resolution", self.resolution, positive=True))
            object.__setattr__(self, "intervals", intervals_for(self.path(), self.resolution))
        elif self.intervals is not None:
            n = check_integer("intervals", self.intervals, minimum=2)
            if n > MAX_INTERVALS:
                raise ValueError(f"intervals {n} is more than the {MAX_INTERVALS} this machine can build "
                                 "(the build alone would take minutes and gigabytes); for a long route "
                                 "give a resolution per metre")
            object.__setattr__(self, "intervals", n)

    def path(self) -> Path:
        """The route, or the paper's path of ``paper``."""
        return self.route if self.route is not None else self.paper.path()

    @property
    def problem_limits(self) -> tuple[str, ...]:
        """The limits the problem is built with (names of ``ocp.LIMITS``)."""
        names = [n for n in VALUE_LIMITS if getattr(self, n) is not None]
        names += ["drive"] * (self.drive is not None) + ["current_rms"] * self.rms_current
        return problem_limits(objective_spec(self.objective), names)

    def limits(self) -> dict[str, float | None]:
        """The limit values and the weight, None where the problem has none."""
        return {name: getattr(self, name) for name in VALUE_LIMITS} | {"weight": self.weight}

    def solve_values(self, paper_duration: float) -> dict:
        """The keywords of ``solve`` but ``gamma``; ``paper_duration`` (s) is the duration
        of the paper's profile, the default ``T``."""
        values = {k: v for k, v in self.limits().items() if v is not None}
        if objective_spec(self.objective).fixed_duration:
            values["duration"] = paper_duration if self.duration is None else self.duration
        if self.drive is not None:
            values["drive"] = self.drive
        return values


#: The limits given by a number (a field each of the settings), in the order of ``ocp.LIMITS``.
VALUE_LIMITS = tuple(name for name in LIMITS if name not in DRIVE_LIMITS
                     and name in {f.name for f in fields(OptimizeSettings)})


@dataclass(frozen=True)
class CaseOutcome:
    """One layout at one inclination: the optimal profile (or its failure) and the
    paper's profile on the same path.

    ``paper`` is the paper's case (its torques on the paper's wheel loads, as
    the paper computes them); ``reference`` the same motion by the model the
    optimisation used (``wheel_loads``): ``duration`` (s), ``effort_N2m2s``,
    ``peaks`` (N m, N), the numbers to compare the optimum with. ``rounds``
    are the solves of the mesh (one record each: intervals, status, worst
    relative excess between the nodes and on which limit), ``wall_time`` (s)
    what the case took, builds included.
    """

    layout: Layout
    gamma: float
    profile: OptimalProfile
    paper: CaseResult
    rounds: tuple = ()
    wall_time: float = 0.0
    reference: dict = field(default_factory=dict)


def paper_reference(dynamics: PathDynamics, paper: CaseResult, params: RobotParams) -> dict:
    """The paper's motion of ``paper`` by ``dynamics`` (its load model): duration (s),
    ``int (M1^2 + M2^2) dt`` (Simpson's rule) and the peaks of M1, M2, lam1, lam2."""
    tr = paper.trajectory
    h = motion_histories(dynamics, tr.t, tr.p, tr.dp, tr.ddp, paper.gamma, params.vector())
    return {"wheel_loads": dynamics.wheel_loads, "duration": float(tr.duration),
            "effort_N2m2s": integrate(h["M1"] ** 2 + h["M2"] ** 2, tr.t),
            "peaks": {k: float(np.max(np.abs(h[k]))) for k in ("M1", "M2", "lam1", "lam2")}}


def check_case(params: RobotParams, settings: OptimizeSettings) -> OptimizeSettings:
    """``settings`` whose paper's profile (the reference) fits the path, ValueError where the
    path or the tracked point do not: on a route shorter than the profile's take-off and
    braking (0.3 m at 0.3 m/s), ramps that take half the run (the reference only, which the
    optimal profiles are compared with and start from)."""
    p = settings.paper
    tracking = PathTracking(settings.path(), params, p.layouts[0], p.track_offset)
    distance = float(tracking.geometry(n=max(p.samples, 2001)).s_A[-1])
    if 0.5 * p.speed * (p.take_off + p.braking) > distance:
        ramp = 0.5 * distance / p.speed
        settings = dataclasses.replace(settings, paper=dataclasses.replace(p, take_off=ramp, braking=ramp))
    p = settings.paper
    PhaseProfile(distance, p.speed, p.take_off, p.braking)
    return settings


def solve_layout(params: RobotParams, layout: Layout, settings: OptimizeSettings,
                 progress: Progress = quiet) -> tuple[list[CaseOutcome], float | None]:
    """Every inclination of ``settings`` on ``layout`` (module notes). Returns the
    cases and the build time (s) of the fixed mesh's problem (None when refined).

    The paper's case is on the paper's wheel loads (``settings.paper``), unless the design's
    caster has a mass (``m3 > 0``), which they leave out: then on the optimisation's.

    On a route that sets the grade of every segment (``grades_everywhere``) the
    problem takes no gamma: ``settings.paper.gammas`` then holds the first
    segment's grade alone, the case's key (``path.grade_label``: no output shows it)."""
    path = settings.path()
    paper = settings.paper
    if params.m3 > 0 and paper.wheel_loads == "paper":  # its loads have a massless caster: the design's
        paper = dataclasses.replace(paper, wheel_loads=settings.wheel_loads)
    papers = run_layout(params, layout, paper, round_trip=False, path=path)
    tracking = PathTracking(path, params, layout, settings.paper.track_offset)
    dynamics = PathDynamics(tracking, wheel_loads=settings.wheel_loads)
    values = settings.solve_values(papers[0].duration)
    grades = route_grades(path)  # the route's own (the case's gamma its first segment's), or None
    outcomes, build_time, problem = [], None, None
    if settings.mesh == "fixed":
        problem = VelocityProfileProblem(dynamics, settings.objective,
                                         scheme=auto_scheme(settings.objective, settings.scheme),
                                         intervals=settings.intervals or _FIXED_INTERVALS,
                                         limits=settings.problem_limits)
        build_time = problem.build_time
        progress(f"{layout.value}: {settings.objective}, {problem.scheme.name}, N = {problem.intervals} "
                 f"built in {build_time:.2f} s")
    for paper in papers:
        clock = time.perf_counter()
        gamma = None if grades is not None else paper.gamma
        where = f"{layout.value}, {grade_label(paper.gamma, grades)}"
        if problem is not None:
            profile = problem.solve(gamma=gamma, warm=True, **values)
            rounds = [solve_record(profile.intervals, profile.success, profile.status,
                                   iterations=profile.iterations, solve_time=profile.solve_time)]
        else:
            label = f"{layout.value}, {grade_label(paper.gamma, grades, 'gamma = {rad:.6g}')}: "
            profile, rounds = refine_case(dynamics, settings.objective, settings.problem_limits,
                                          values | {"gamma": gamma}, settings.scheme,
                                          settings.intervals, progress=progress, label=label)
        wall = time.perf_counter() - clock
        outcomes.append(CaseOutcome(layout, paper.gamma, profile, paper, tuple(rounds), wall,
                                    paper_reference(dynamics, paper, params)))
        verdict = "valid" if profile.valid else ("INVALID" if profile.success else "FAILED")
        progress(f"{where} ({profile.start}, {len(rounds)} solve(s), "
                 f"N = {profile.intervals}, {wall:.2f} s): {profile.status}, {verdict}; {profile.message}")
    return outcomes, build_time

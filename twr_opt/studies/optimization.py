"""Optimal velocity profiles along the paper's path, per layout and inclination (``twr-opt optimize``).

For each layout one ``VelocityProfileProblem`` is built and solved for every
inclination, each solve warm from the last one that succeeded (the problem
repeats a failed warm start cold, ``OptimalProfile.start``). The paper's own
profile on the same path is computed alongside, as the reference of the
comparison and the figures; its duration is the default ``T`` of min-torque.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

from ..model.layout import Layout
from ..model.params import RobotParams
from ..ocp import DEFAULT_SCHEME, LIMITS, OptimalProfile, PathDynamics, Scheme, VelocityProfileProblem
from ..ocp.spec import (
    DRIVE_LIMITS,
    OBJECTIVE_SPECS,
    objective_spec,
    problem_limits,
    solve_values,
    with_default_limits,
)
from ..paper.case import CaseResult, PaperSettings, run_layout
from ..path.tracking import PathTracking
from ..util.checks import check_integer, check_number
from ..util.progress import Progress, quiet

__all__ = ["OptimizeSettings", "CaseOutcome", "solve_layout", "VALUE_LIMITS", "BOX_OBJECTIVES"]

#: The objectives that need no drive: those the optimisation here and the sweeps offer.
BOX_OBJECTIVES = tuple(name for name, spec in OBJECTIVE_SPECS.items()
                       if not set(spec.required_limits) & set(DRIVE_LIMITS))

@dataclass(frozen=True)
class OptimizeSettings:
    """What ``solve_layout`` solves, checked on construction (ValueError naming the field).

    Parameters
    ----------
    objective : str
        One of ``BOX_OBJECTIVES``.
    paper : PaperSettings
        The path, the tracked point, the layouts and the inclinations.
    duration : float, optional
        ``T`` of min-torque (s); None: the paper profile's on the same path.
    torque_limit, wheel_speed_limit, friction : float, optional
        Limits of the problem (N m, rad/s, friction coefficient); None where
        it has none. The time objectives need the first two and take
        ``ocp.DEFAULT_LIMITS`` for those left out.
    weight : float, optional
        ``w`` of time-energy (1/(N^2 m^2)), required there.
    intervals : int
        Collocation intervals ``N`` (>= 2).
    scheme : str
        Collocation scheme (``ocp.SCHEME_NAMES``).
    """

    objective: str
    paper: PaperSettings = field(default_factory=PaperSettings)
    duration: float | None = None
    torque_limit: float | None = None
    wheel_speed_limit: float | None = None
    weight: float | None = None
    friction: float | None = None
    intervals: int = 100
    scheme: str = DEFAULT_SCHEME

    def __post_init__(self):
        if self.objective not in BOX_OBJECTIVES:
            raise ValueError(f"objective must be one of {', '.join(BOX_OBJECTIVES)}, got {self.objective!r}")
        spec = objective_spec(self.objective)
        limits = with_default_limits(spec, {name: getattr(self, name) for name in VALUE_LIMITS})
        duration = check_number("duration", self.duration, positive=True, required=False)
        # The paper profile's duration, the default T, is known only once that profile is
        # computed: 1 s stands in for it here (any positive number checks the same).
        stand_in = 1.0 if spec.fixed_duration and duration is None else duration
        values = solve_values(spec, problem_limits(spec, limits), stand_in, self.weight, limits)
        for name in VALUE_LIMITS:
            object.__setattr__(self, name, values.get(name))
        object.__setattr__(self, "weight", values.get("weight"))
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "intervals", check_integer("intervals", self.intervals, minimum=2))
        object.__setattr__(self, "scheme", Scheme.parse(self.scheme).name)

    @property
    def problem_limits(self) -> tuple[str, ...]:
        """The limits the problem is built with (names of ``VALUE_LIMITS``)."""
        return tuple(name for name in VALUE_LIMITS if getattr(self, name) is not None)

    def limits(self) -> dict[str, float | None]:
        """The limit values and the weight, None where the problem has none."""
        return {name: getattr(self, name) for name in VALUE_LIMITS} | {"weight": self.weight}

    def solve_values(self, paper_duration: float) -> dict[str, float]:
        """The keywords of ``VelocityProfileProblem.solve`` but ``gamma``; ``paper_duration``
        (s) is the duration of the paper's profile, the default ``T``."""
        values = {k: v for k, v in self.limits().items() if v is not None}
        if objective_spec(self.objective).fixed_duration:
            values["duration"] = paper_duration if self.duration is None else self.duration
        return values


#: The limits given by a number that the settings offer (a field each), in the order of
#: ``ocp.LIMITS``; the others come from a drive (``ocp.spec.DRIVE_LIMITS``) or are not offered here.
VALUE_LIMITS = tuple(name for name in LIMITS if name not in DRIVE_LIMITS
                     and name in {f.name for f in fields(OptimizeSettings)})


@dataclass(frozen=True)
class CaseOutcome:
    """One layout at one inclination: the optimal profile (or its failure, and
    ``profile.start``: how its solve started) and the paper's profile on the same path."""

    layout: Layout
    gamma: float
    profile: OptimalProfile
    paper: CaseResult


def solve_layout(params: RobotParams, layout: Layout, settings: OptimizeSettings,
                 progress: Progress = quiet) -> tuple[list[CaseOutcome], float]:
    """Build one problem for ``layout`` and solve every inclination of ``settings``,
    warm from the last success. Returns the cases and the build time (s)."""
    path = settings.paper.path()
    papers = run_layout(params, layout, settings.paper, round_trip=False, path=path)
    tracking = PathTracking(path, params, layout, settings.paper.track_offset)
    problem = VelocityProfileProblem(PathDynamics(tracking), settings.objective, scheme=settings.scheme,
                                     intervals=settings.intervals, limits=settings.problem_limits)
    progress(f"{layout.value}: {settings.objective}, {settings.scheme}, N = {settings.intervals} "
             f"built in {problem.build_time:.2f} s")
    values = settings.solve_values(papers[0].duration)
    outcomes = []
    for paper in papers:
        profile = problem.solve(gamma=paper.gamma, warm=True, **values)
        outcomes.append(CaseOutcome(layout, paper.gamma, profile, paper))
        progress(f"{layout.value}, gamma = {paper.gamma:.6g} rad ({profile.start}): {profile.status}; "
                 f"{profile.message}")
    return outcomes, problem.build_time

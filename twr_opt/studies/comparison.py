"""The layout comparison (``twr-opt compare``): the paper's motion against optimal profiles.

For each layout and inclination ``gamma`` three motions along the paper's
path (or a route) are compared, all in one load model (``wheel_loads``,
default the loads from the dynamics):

- ``paper``: the paper's prescribed motion (take-off, 0.3 m/s, braking; §6),
  by inverse kinematics and dynamics (``paper.case``);
- ``min-torque``: the *paper min-torque* profile, ``min int (M1^2 + M2^2) dt``
  with ``T`` the duration of the paper's profile (its peak torque may be
  higher than the paper's: it minimises the integral, not the peak);
- ``min-time``: the *paper min-time* profile, ``min T`` under the torque and
  wheel-speed limits (``ocp.DEFAULT_LIMITS``: 2 N m, 15 rad/s) and the
  traction limits (``ocp.spec.DEFAULT_TRACTION``: each drive wheel's friction
  within 0.8, every load at least 1 N), held between the nodes
  (``traction.fastest``). Beside it, the min-time without the traction limits
  (``Comparison.unlimited``): what the traction limits cost in time.

Every run has a verdict (``model.validity``) against the same friction and
lift-off margin; a run that fails it is ``valid = False`` with its reasons,
never reported as fine. The min-torque profile is solved without the
traction limits (they are far from binding at the paper's pace) and judged
against them; should it fail, it is solved again with them.
Every figure of merit is computed the same way for all three motions, from
their time histories (``metrics``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from ..model.layout import Layout
from ..model.loads import parse_load_model
from ..model.params import RobotParams
from ..model.validity import Verdict
from ..ocp import DEFAULT_LIMITS, OptimalProfile, PathDynamics, Scheme, VelocityProfileProblem
from ..ocp.conditions import RouteConditions
from ..ocp.spec import DEFAULT_TRACTION
from ..paper.case import CaseResult, PaperResults, PaperSettings, case_verdict, check_feasible, run_layout
from ..path.geometry import Path
from ..path.grade_label import grade_label, grades_everywhere
from ..path.tracking import PathTracking
from ..util.checks import check_integer, check_number
from ..util.progress import Progress, quiet
from .metrics import Figures, figures_of, optimal_samples, paper_samples
from .traction import TRACTION_LIMITS, fastest, judged, refined_again, slips_or_lifts

__all__ = ["PROFILES", "LAYOUT_QUANTITIES", "CompareSettings", "ProfileRun", "Comparison", "run_comparison"]

PROFILES = ("paper", "min-torque", "min-time")
#: Keys of ``Comparison.rows()`` compared between the layouts (``layout_differences``).
LAYOUT_QUANTITIES = ("duration", "peak_torque", "rms_torque", "peak_lambda", "peak_wheel_speed", "effort",
                     "energy", "positive_work", "friction_needed")


@dataclass(frozen=True)
class CompareSettings:
    """What ``run_comparison`` computes.

    Parameters
    ----------
    scheme : str
        Collocation scheme of the min-torque profiles (``ocp.SCHEME_NAMES``).
    intervals : int
        Collocation intervals ``N`` of the min-torque profiles (>= 2).
    samples : int
        Points of the paper case's uniform time grid (>= 3).
    torque_limit : float
        ``|M_i|`` limit of the min-time profile (N m, > 0).
    wheel_speed_limit : float
        ``|dalpha_i|`` limit of the min-time profile (rad/s, > 0).
    gammas : tuple of float
        Inclinations (rad, ``|gamma| < pi/2``), solved in this order (warm).
    layouts : tuple of Layout
    round_trip : bool
        Check the paper's case by forward dynamics (``round_trip``).
    quadrature_points : int
        Gauss-Legendre points per collocation interval (>= 1).
    wheel_loads : {"dynamic", "paper"}
        The load model of every motion (``model.robot.Robot``).
    friction : float
        The friction coefficient each drive wheel may use (> 0): a limit of the
        min-time profile, and what every run is judged against.
    lift_off : float
        The least normal load (N, >= 0) of each wheel and the caster, likewise.
    min_time_intervals : int
        First grid of the min-time cone programs (>= 100: coarser, the smoothing term
        costs more time), refined where a limit fails between the nodes.
    """

    # The min-torque figures come from radau-3, not the default scheme: it solves
    # each problem once, and radau-3's quadrature of the effort matches the dense
    # samples to 1e-4 at N = 40 where the trapezoidal rule's is 2.5e-3 off.
    scheme: str = "radau-3"
    intervals: int = 100
    samples: int = 2001
    torque_limit: float = DEFAULT_LIMITS["torque_limit"]
    wheel_speed_limit: float = DEFAULT_LIMITS["wheel_speed_limit"]
    gammas: tuple[float, ...] = (math.pi / 24, 0.0)
    layouts: tuple[Layout, ...] = (Layout.DRAGGING, Layout.PROPELLING)
    round_trip: bool = True
    quadrature_points: int = 8
    wheel_loads: str = "dynamic"
    friction: float = DEFAULT_TRACTION["friction"]
    lift_off: float = DEFAULT_TRACTION["lift_off"]
    min_time_intervals: int = 200

    def __post_init__(self):
        object.__setattr__(self, "scheme", Scheme.parse(self.scheme).name)
        for name, low in (("intervals", 2), ("samples", 3), ("quadrature_points", 1),
                          ("min_time_intervals", 100)):
            object.__setattr__(self, name, check_integer(name, getattr(self, name), minimum=low))
        for name in ("torque_limit", "wheel_speed_limit", "friction"):
            object.__setattr__(self, name, check_number(name, getattr(self, name), positive=True))
        object.__setattr__(self, "lift_off", check_number("lift_off", self.lift_off, non_negative=True))
        object.__setattr__(self, "wheel_loads", parse_load_model(self.wheel_loads))
        # The paper's settings validate the layouts and inclinations.
        paper = PaperSettings(samples=self.samples, layouts=tuple(self.layouts), gammas=tuple(self.gammas))
        object.__setattr__(self, "layouts", paper.layouts)
        object.__setattr__(self, "gammas", paper.gammas)
        object.__setattr__(self, "round_trip", bool(self.round_trip))

    @classmethod
    def quick(cls, **changes) -> CompareSettings:
        """A coarser, faster comparison: 40 intervals (min-torque), 100 (min-time), 501 samples,
        no round trip."""
        return cls(**({"intervals": 40, "samples": 501, "round_trip": False, "min_time_intervals": 100}
                      | changes))

    def paper_settings(self) -> PaperSettings:
        """The paper's case (defaults of docs/conventions.md) on this grid, layouts, inclinations
        and load model."""
        return PaperSettings(samples=self.samples, layouts=self.layouts, gammas=self.gammas,
                             wheel_loads=self.wheel_loads)

    def describe(self) -> dict:
        """A JSON-ready record."""
        return {"scheme": self.scheme, "intervals": self.intervals, "samples": self.samples,
                "torque_limit_Nm": self.torque_limit, "wheel_speed_limit_rad_s": self.wheel_speed_limit,
                "friction": self.friction, "lift_off_N": self.lift_off, "wheel_loads": self.wheel_loads,
                "min_time_intervals": self.min_time_intervals, "min_time_solver": "conic (clarabel)",
                "gammas": list(self.gammas), "layouts": [x.value for x in self.layouts],
                "round_trip": self.round_trip, "quadrature_points": self.quadrature_points}


@dataclass(frozen=True)
class ProfileRun:
    """One motion of the comparison: a layout, an inclination, a profile.

    ``samples`` and ``figures`` are ``None`` for a failed solve, whose
    ``optimal`` then says why (``status``, ``message``). ``case`` is the
    paper's case (profile ``"paper"``), ``optimal`` the solver's result (the
    others; ``optimal.start`` says how the solve was started). ``verdict``
    judges the run against the comparison's friction and lift-off margin (and,
    for the optimal profiles, their limits between the nodes); ``note`` says
    how it was solved where that matters (e.g. solved again with the traction
    limits).
    """

    layout: Layout
    gamma: float
    profile: str
    samples: dict | None
    figures: Figures | None
    case: CaseResult | None = None
    optimal: OptimalProfile | None = None
    verdict: Verdict = field(default_factory=Verdict)
    note: str = ""

    @property
    def success(self) -> bool:
        return self.figures is not None

    @property
    def valid(self) -> bool:
        """Solved, and every check of ``verdict`` passed: a result to report as such."""
        return self.success and self.verdict.valid

    @property
    def reasons(self) -> list[str]:
        """Why the run is not valid (empty when it is)."""
        if not self.success:
            return [f"solve failed: {self.status}: {self.optimal.message}"]
        return self.verdict.reasons

    @property
    def status(self) -> str:
        return "ok" if self.optimal is None else self.optimal.status

    @property
    def objective(self) -> float | None:
        """The solver's optimal value (N^2 m^2 s for min-torque, s for min-time); None for the paper."""
        if self.optimal is None or not self.optimal.success:
            return None
        return self.optimal.objective


@dataclass(frozen=True)
class Comparison:
    """Every run of a comparison, with what it was computed from.

    ``unlimited`` holds, per ``(layout, gamma)``, the min-time profile without
    the traction limits (its verdict against them says what it would break).
    """

    params: RobotParams
    settings: CompareSettings
    paper: PaperResults
    runs: tuple[ProfileRun, ...]
    build_times: dict = field(default_factory=dict)
    wall_time: float = float("nan")
    unlimited: dict = field(default_factory=dict)

    def run(self, layout: Layout | str, gamma: float, profile: str) -> ProfileRun:
        layout = Layout.parse(layout)
        for r in self.runs:
            if r.layout is layout and r.gamma == gamma and r.profile == profile:
                return r
        raise KeyError(f"no run {layout.value}, gamma = {gamma!r}, {profile}")

    @property
    def moving_ends(self) -> bool:
        """The route's ends move: the optima keep their speeds, the paper's motion rests (no saving)."""
        return RouteConditions.of(self.paper.path).moving_ends

    def saving(self, run: ProfileRun) -> float | None:
        """Min-torque only: ``1 - effort / effort of the paper's motion`` at the same
        duration (layout, gamma); None for the other profiles, a failed run, ``moving_ends``."""
        if run.profile != "min-torque" or not run.success or self.moving_ends:
            return None
        paper = self.run(run.layout, run.gamma, "paper").figures
        return 1.0 - run.figures.effort / paper.effort

    def time_saved(self, run: ProfileRun) -> float | None:
        """Min-time only: ``1 - T / T of the paper's motion``; None otherwise (``saving``)."""
        if run.profile != "min-time" or not run.success or self.moving_ends:
            return None
        return 1.0 - run.figures.duration / self.run(run.layout, run.gamma, "paper").figures.duration

    def traction_cost(self, run: ProfileRun) -> float | None:
        """Min-time only: ``T`` with the traction limits minus ``T`` without them (s)."""
        free = self.unlimited.get((run.layout, run.gamma))
        if run.profile != "min-time" or not run.success or free is None or not free.success:
            return None
        return run.figures.duration - free.figures.duration

    @property
    def failures(self) -> list[ProfileRun]:
        """Runs whose solve failed."""
        return [r for r in self.runs if not r.success]

    @property
    def invalid(self) -> list[ProfileRun]:
        """Runs that failed or whose verdict failed: nothing to trust."""
        return [r for r in self.runs if not r.valid]

    def layout_differences(self) -> list[dict]:
        """Propelling against dragging, per inclination and profile where both are valid:
        ``{"gamma", "profile", q: (propelling - dragging) / dragging for q in LAYOUT_QUANTITIES}``."""
        rows = {(r["layout"], r["gamma"], r["profile"]): r for r in self.rows() if r["valid"]}
        out = []
        for gamma in self.settings.gammas:
            for profile in PROFILES:
                drag = rows.get((Layout.DRAGGING.value, gamma, profile))
                prop = rows.get((Layout.PROPELLING.value, gamma, profile))
                if drag is None or prop is None:
                    continue
                out.append({"gamma": gamma, "profile": profile}
                           | {q: (prop[q] - drag[q]) / drag[q] if drag[q] else math.nan
                              for q in LAYOUT_QUANTITIES})
        return out

    def rows(self) -> list[dict]:
        """One JSON-ready row per run: keys, verdict, figures (and ``peak_torque =
        max(peak_M1, peak_M2)``, ``rms_torque = sqrt((rms_M1^2 + rms_M2^2)/2)``), saving
        (min-torque), time saved and the traction limits' cost (min-time), objective, status."""
        rows = []
        for r in self.runs:
            row = {"layout": r.layout.value, "gamma": r.gamma, "gamma_deg": math.degrees(r.gamma),
                   "profile": r.profile, "success": r.success, "valid": r.valid,
                   "reasons": "; ".join(r.reasons), "status": r.status}
            if r.success:
                f = r.figures
                row |= f.as_dict() | {"peak_torque": f.peak_torque,
                                      "rms_torque": math.sqrt(0.5 * (f.rms_M1**2 + f.rms_M2**2))}
            else:
                row |= {k: None for k in (*Figures.__dataclass_fields__, "peak_torque", "rms_torque")}
            free = self.unlimited.get((r.layout, r.gamma)) if r.profile == "min-time" else None
            row["saving"] = self.saving(r)
            row["time_saved"] = self.time_saved(r)
            row["duration_unlimited"] = free.figures.duration if free is not None and free.success else None
            row["traction_cost"] = self.traction_cost(r)
            row["objective"] = r.objective
            rows.append(row)
        return rows


def run_comparison(params: RobotParams | None = None, settings: CompareSettings | None = None,
                   progress: Progress = quiet, path: Path | None = None) -> Comparison:
    """The paper's case, the paper min-torque and the paper min-time profiles
    for every layout and inclination of ``settings`` (module notes), along
    ``path`` (default the paper's).

    A failed solve is kept as a run without samples (``ProfileRun.success``
    False); it is never reported as a result, nor is a run whose verdict fails.
    """
    clock = time.perf_counter()
    params = params or RobotParams.paper()
    settings = settings or CompareSettings()
    paper_settings = settings.paper_settings()
    path = paper_settings.path() if path is None else path
    check_feasible(params, paper_settings, path)
    s = settings
    runs: list[ProfileRun] = []
    cases: list[CaseResult] = []
    unlimited: dict = {}
    build_times: dict[str, float] = {}
    for layout in s.layouts:
        layout_cases = run_layout(params, layout, paper_settings, round_trip=s.round_trip, path=path,
                                  progress=progress)
        cases += layout_cases
        dynamics = PathDynamics(PathTracking(path, params, layout, paper_settings.track_offset),
                                wheel_loads=s.wheel_loads)
        problems: dict = {}
        clock_build = time.perf_counter()
        problems["min-torque"] = VelocityProfileProblem(dynamics, "min-torque", scheme=s.scheme,
                                                        intervals=s.intervals)
        build_times[f"{layout.value} min-torque"] = time.perf_counter() - clock_build
        progress(f"{layout.value}: min-torque problem built, {s.scheme}, N = {s.intervals} "
                 f"({build_times[f'{layout.value} min-torque']:.2f} s)")
        for case in layout_cases:
            label = f"{layout.value}, {grade_label(case.gamma, case.route_grades)}"
            verdict = case_verdict(case, s.friction, s.lift_off)
            samples = paper_samples(case, dynamics)  # by the optima's model
            runs.append(ProfileRun(layout, case.gamma, "paper", samples, figures_of(samples), case=case,
                                   verdict=verdict))
            runs.append(_min_torque(problems, dynamics, case, s, label, progress))
            runs.append(_min_time(dynamics, case.gamma, s, label, progress, traction=True))
            unlimited[(layout, case.gamma)] = _min_time(dynamics, case.gamma, s, label, progress,
                                                        traction=False, beside=runs[-1])
    paper = PaperResults(params, paper_settings, path, float(cases[0].track_offset), tuple(cases))
    return Comparison(params, settings, paper, tuple(runs), build_times, time.perf_counter() - clock,
                      unlimited)


def _solve_gamma(dynamics: PathDynamics, gamma: float) -> float | None:
    """The ``gamma`` a solve takes: none where the route grades every segment (it would refuse one)."""
    return None if grades_everywhere(dynamics.tracking.path) else gamma


def _min_torque(problems: dict, dynamics: PathDynamics, case: CaseResult, s: CompareSettings, label: str,
                progress: Progress) -> ProfileRun:
    """Solved without the traction limits, judged against them; solved again with them if it
    breaks one; on a refined mesh where it breaks a limit between the nodes (``traction.refined_again``)."""
    values = {"gamma": _solve_gamma(dynamics, case.gamma), "duration": case.duration}
    result = problems["min-torque"].solve(**values, warm=True)
    result, note = refined_again(dynamics, result, values, s.scheme, s.intervals)
    if result.success and slips_or_lifts(judged(result, s.friction, s.lift_off)):
        if "traction" not in problems:
            problems["traction"] = VelocityProfileProblem(dynamics, "min-torque", scheme=s.scheme,
                                                          intervals=s.intervals, limits=TRACTION_LIMITS)
        values |= {"friction": s.friction, "lift_off": s.lift_off}
        result, refined = refined_again(dynamics, problems["traction"].solve(**values), values, s.scheme,
                                        s.intervals)
        note = "solved again with the traction limits (without them it breaks one)" + refined
    run = _run(case.layout, case.gamma, "min-torque", result, s, note)
    _report(progress, f"{label}, min-torque ({result.start})", run)
    return run


def _min_time(dynamics: PathDynamics, gamma: float, s: CompareSettings, label: str, progress: Progress,
              traction: bool, beside: ProfileRun | None = None) -> ProfileRun:
    """With the traction limits, or without them from the final grid of ``beside`` (with them): the
    durations then differ by the limits, not the grids (268 and 100 intervals: -0.08 s, -0.7 %)."""
    limits = {"friction": s.friction, "lift_off": s.lift_off} if traction else {}
    nodes = beside.optimal.p_nodes if beside is not None and beside.success else None
    result, solves = fastest(dynamics, _solve_gamma(dynamics, gamma), s.torque_limit, s.wheel_speed_limit,
                             intervals=s.min_time_intervals, nodes=nodes, **limits)
    name = "min-time" if traction else "min-time (no traction limits)"
    run = _run(dynamics.layout, gamma, name, result, s, f"{solves} solve(s), N = {result.intervals}")
    _report(progress, f"{label}, {name}", run)
    return run


def _report(progress: Progress, where: str, run: ProfileRun) -> None:
    o = run.optimal
    progress(f"{where}: FAILED ({o.status}): {o.message}" if not run.success else f"{where}: {o.message}"
             + ("" if run.valid else f"; INVALID: {'; '.join(run.reasons)}"))


def _run(layout: Layout, gamma: float, objective: str, result: OptimalProfile, s: CompareSettings,
         note: str = "") -> ProfileRun:
    if not result.success:
        return ProfileRun(layout, gamma, objective, None, None, optimal=result, note=note)
    samples = optimal_samples(result, s.quadrature_points)
    verdict = judged(result, s.friction, s.lift_off)
    return ProfileRun(layout, gamma, objective, samples, figures_of(samples), optimal=result,
                      verdict=verdict, note=note)

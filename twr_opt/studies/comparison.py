"""The layout comparison (``twr-opt compare``): the paper's motion against optimal profiles.

For each layout and inclination ``gamma`` three motions along the paper's
path are compared:

- ``paper``: the paper's prescribed motion (take-off, 0.3 m/s, braking; §6),
  by inverse kinematics and dynamics (``paper.case``);
- ``min-torque``: the *paper min-torque* profile, ``min int (M1^2 + M2^2) dt``
  with ``T`` the duration of the paper's profile;
- ``min-time``: the *paper min-time* profile, ``min T`` under the torque and
  wheel-speed limits (by default ``ocp.DEFAULT_LIMITS``: 2 N m, 15 rad/s).

One optimisation problem is built per layout and objective and re-solved warm
across the inclinations. Every figure of merit is computed the same way for
all three motions, from their time histories (``metrics``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from ..model.layout import Layout
from ..model.params import RobotParams
from ..ocp import DEFAULT_LIMITS, OptimalProfile, PathDynamics, Scheme, VelocityProfileProblem
from ..paper.case import CaseResult, PaperResults, PaperSettings, check_feasible, run_layout
from ..path.tracking import PathTracking
from ..util.checks import check_integer, check_number
from ..util.progress import Progress, quiet
from .metrics import Figures, figures_of, optimal_samples, paper_samples

__all__ = ["PROFILES", "LAYOUT_QUANTITIES", "CompareSettings", "ProfileRun", "Comparison", "run_comparison"]

PROFILES = ("paper", "min-torque", "min-time")
#: Keys of ``Comparison.rows()`` compared between the layouts (``layout_differences``).
LAYOUT_QUANTITIES = ("duration", "peak_torque", "rms_torque", "peak_lambda", "peak_wheel_speed", "effort",
                     "energy", "friction_needed")


@dataclass(frozen=True)
class CompareSettings:
    """What ``run_comparison`` computes.

    Parameters
    ----------
    scheme : str
        Collocation scheme of the optimal profiles (``ocp.SCHEME_NAMES``).
    intervals : int
        Collocation intervals ``N`` (>= 2).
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
    """

    # The report's figures come from radau-3, not the default scheme: it solves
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

    def __post_init__(self):
        object.__setattr__(self, "scheme", Scheme.parse(self.scheme).name)
        for name, low in (("intervals", 2), ("samples", 3), ("quadrature_points", 1)):
            object.__setattr__(self, name, check_integer(name, getattr(self, name), minimum=low))
        for name in ("torque_limit", "wheel_speed_limit"):
            object.__setattr__(self, name, check_number(name, getattr(self, name), positive=True))
        # The paper's settings validate the layouts and inclinations.
        paper = PaperSettings(samples=self.samples, layouts=tuple(self.layouts), gammas=tuple(self.gammas))
        object.__setattr__(self, "layouts", paper.layouts)
        object.__setattr__(self, "gammas", paper.gammas)
        object.__setattr__(self, "round_trip", bool(self.round_trip))

    @classmethod
    def quick(cls, **changes) -> CompareSettings:
        """A coarser, faster comparison: 40 intervals, 501 samples, no round trip."""
        return cls(**({"intervals": 40, "samples": 501, "round_trip": False} | changes))

    def paper_settings(self) -> PaperSettings:
        """The paper's case (defaults of docs/conventions.md) on this grid, layouts and inclinations."""
        return PaperSettings(samples=self.samples, layouts=self.layouts, gammas=self.gammas)

    def describe(self) -> dict:
        """A JSON-ready record."""
        return {"scheme": self.scheme, "intervals": self.intervals, "samples": self.samples,
                "torque_limit_Nm": self.torque_limit, "wheel_speed_limit_rad_s": self.wheel_speed_limit,
                "gammas": list(self.gammas), "layouts": [x.value for x in self.layouts],
                "round_trip": self.round_trip, "quadrature_points": self.quadrature_points}


@dataclass(frozen=True)
class ProfileRun:
    """One motion of the comparison: a layout, an inclination, a profile.

    ``samples`` and ``figures`` are ``None`` for a failed solve, whose
    ``optimal`` then says why (``status``, ``message``). ``case`` is the
    paper's case (profile ``"paper"``), ``optimal`` the solver's result (the
    others; ``optimal.start`` says how the solve was started).
    """

    layout: Layout
    gamma: float
    profile: str
    samples: dict | None
    figures: Figures | None
    case: CaseResult | None = None
    optimal: OptimalProfile | None = None

    @property
    def success(self) -> bool:
        return self.figures is not None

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
    """Every run of a comparison, with what it was computed from."""

    params: RobotParams
    settings: CompareSettings
    paper: PaperResults
    runs: tuple[ProfileRun, ...]
    build_times: dict = field(default_factory=dict)
    wall_time: float = float("nan")

    def run(self, layout: Layout | str, gamma: float, profile: str) -> ProfileRun:
        layout = Layout.parse(layout)
        for r in self.runs:
            if r.layout is layout and r.gamma == gamma and r.profile == profile:
                return r
        raise KeyError(f"no run {layout.value}, gamma = {gamma!r}, {profile}")

    def saving(self, run: ProfileRun) -> float | None:
        """``1 - effort / effort of the paper's motion`` (same layout and gamma); None if not defined."""
        if run.profile == "paper" or not run.success:
            return None
        paper = self.run(run.layout, run.gamma, "paper").figures
        return 1.0 - run.figures.effort / paper.effort

    @property
    def failures(self) -> list[ProfileRun]:
        return [r for r in self.runs if not r.success]

    def layout_differences(self) -> list[dict]:
        """Propelling against dragging, per inclination and profile where both succeeded:
        ``{"gamma", "profile", q: (propelling - dragging) / dragging for q in LAYOUT_QUANTITIES}``."""
        rows = {(r["layout"], r["gamma"], r["profile"]): r for r in self.rows() if r["success"]}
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
        """One JSON-ready row per run: keys, figures (and ``peak_torque = max(peak_M1, peak_M2)``,
        ``rms_torque = sqrt((rms_M1^2 + rms_M2^2)/2)``), saving, objective, status."""
        rows = []
        for r in self.runs:
            row = {"layout": r.layout.value, "gamma": r.gamma, "gamma_deg": math.degrees(r.gamma),
                   "profile": r.profile, "success": r.success, "status": r.status}
            if r.success:
                f = r.figures
                row |= f.as_dict() | {"peak_torque": f.peak_torque,
                                      "rms_torque": math.sqrt(0.5 * (f.rms_M1**2 + f.rms_M2**2))}
            else:
                row |= {k: None for k in (*Figures.__dataclass_fields__, "peak_torque", "rms_torque")}
            row["saving"] = self.saving(r)
            row["objective"] = r.objective
            rows.append(row)
        return rows


def run_comparison(params: RobotParams | None = None, settings: CompareSettings | None = None,
                   progress: Progress = quiet) -> Comparison:
    """The paper's case, the paper min-torque and the paper min-time profiles
    for every layout and inclination of ``settings`` (module notes).

    A failed solve is kept as a run without samples (``ProfileRun.success``
    False); it is never reported as a result.
    """
    clock = time.perf_counter()
    params = params or RobotParams.paper()
    settings = settings or CompareSettings()
    paper_settings = settings.paper_settings()
    check_feasible(params, paper_settings)
    path = paper_settings.path()
    runs: list[ProfileRun] = []
    cases: list[CaseResult] = []
    build_times: dict[str, float] = {}
    for layout in settings.layouts:
        layout_cases = run_layout(params, layout, paper_settings, round_trip=settings.round_trip,
                                  path=path, progress=progress)
        cases += layout_cases
        dynamics = PathDynamics(PathTracking(path, params, layout, paper_settings.track_offset))
        problems = {}
        for objective in ("min-torque", "min-time"):
            problems[objective] = VelocityProfileProblem(dynamics, objective, scheme=settings.scheme,
                                                         intervals=settings.intervals)
            build_times[f"{layout.value} {objective}"] = problems[objective].build_time
            progress(f"{layout.value}: {objective} problem built, {settings.scheme}, "
                     f"N = {settings.intervals} ({problems[objective].build_time:.2f} s)")
        for case in layout_cases:
            samples = paper_samples(case)
            runs.append(ProfileRun(layout, case.gamma, "paper", samples, figures_of(samples), case=case))
            label = f"{layout.value}, gamma = {case.gamma:.6g} rad"
            for objective, values in (
                    ("min-torque", {"duration": case.duration}),
                    ("min-time", {"torque_limit": settings.torque_limit,
                                  "wheel_speed_limit": settings.wheel_speed_limit})):
                result = problems[objective].solve(gamma=case.gamma, warm=True, **values)
                runs.append(_run(layout, case.gamma, objective, result, settings.quadrature_points))
                where = f"{label}, {objective} ({result.start})"
                progress(f"{where}: {result.message}" if result.success else
                         f"{where}: FAILED ({result.status}): {result.message}")
    paper = PaperResults(params, paper_settings, path, float(cases[0].track_offset), tuple(cases))
    return Comparison(params, settings, paper, tuple(runs), build_times, time.perf_counter() - clock)


def _run(layout: Layout, gamma: float, objective: str, result: OptimalProfile, points: int) -> ProfileRun:
    if not result.success:
        return ProfileRun(layout, gamma, objective, None, None, optimal=result)
    samples = optimal_samples(result, points)
    return ProfileRun(layout, gamma, objective, samples, figures_of(samples), optimal=result)

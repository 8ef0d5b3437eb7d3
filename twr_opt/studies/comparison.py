"""The layout comparison (``twr-opt compare``): the paper's motion against optimal profiles.

For each layout and inclination ``gamma`` three motions along the paper's
path are compared:

- ``paper``: the paper's prescribed motion (take-off, 0.3 m/s, braking; §6),
  by inverse kinematics and dynamics (``paper_case``);
- ``min-torque``: the *paper min-torque* profile, ``min int (M1^2 + M2^2) dt``
  with ``T`` the duration of the paper's profile;
- ``min-time``: the *paper min-time* profile, ``min T`` under
  ``|M_i| <= 2 N m`` and ``|dalpha_i| <= 15 rad/s``.

One optimisation problem is built per layout and objective and re-solved warm
across the inclinations.

Every figure of merit is computed in one place (``figures_of``) and the same
way for all three, from their time histories: *samples*, a dict of arrays of
the paper's CSV columns plus a quadrature weight ``w`` (s) per sample, such that
``int f dt = sum(w * f)``. For the paper's motion the samples are its uniform
grid with Simpson weights (the rule of ``paper_case.integrate``, so the RMS
torques and the energy equal ``CaseResult.rms`` and ``CaseResult.energy``).
For an optimal profile they are its solution grid and the left limits at
the interval boundaries (weight 0, where the peaks are looked for too) and
``quadrature_points`` Gauss-Legendre points inside each collocation interval,
which carry the weights: the control of the Gauss schemes is piecewise
constant, so the torques jump at the interval boundaries, and a rule that
never samples a boundary integrates each smooth piece to high order. With
both limits at every boundary the peaks are those of each smooth piece,
ends included (the largest torque of a min-torque profile often sits just
before a boundary, between the solution grid's points).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..model.layout import Layout
from ..model.params import RobotParams
from ..ocp import OptimalProfile, PathDynamics, Scheme, VelocityProfileProblem
from ..ocp.histories import HISTORY_COLUMNS
from ..paper.case import CaseResult, PaperResults, PaperSettings, check_feasible, run_layout
from ..path.tracking import PathTracking

__all__ = ["PROFILES", "LAYOUT_QUANTITIES", "SAMPLE_COLUMNS", "CompareSettings", "Figures", "ProfileRun",
           "Comparison", "figures_of", "simpson_weights", "paper_samples", "optimal_samples", "node_times",
           "torque_jumps",
           "run_comparison"]

PROFILES = ("paper", "min-torque", "min-time")
#: Keys of ``Comparison.rows()`` compared between the layouts (``layout_differences``).
LAYOUT_QUANTITIES = ("duration", "peak_torque", "rms_torque", "peak_lambda", "peak_wheel_speed", "effort",
                     "energy", "friction_needed")
#: Columns of the samples of every run: the paper's CSV columns, ``dp``, ``ddp`` and ``w`` (s).
SAMPLE_COLUMNS = HISTORY_COLUMNS + ("dp", "ddp", "w")

Progress = Callable[[str], None]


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
    torque_limit: float = 2.0
    wheel_speed_limit: float = 15.0
    gammas: tuple[float, ...] = (math.pi / 24, 0.0)
    layouts: tuple[Layout, ...] = (Layout.DRAGGING, Layout.PROPELLING)
    round_trip: bool = True
    quadrature_points: int = 8

    def __post_init__(self):
        object.__setattr__(self, "scheme", Scheme.parse(self.scheme).name)
        for name, low in (("intervals", 2), ("samples", 3), ("quadrature_points", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
            object.__setattr__(self, name, int(value))
        for name in ("torque_limit", "wheel_speed_limit"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value <= 0:
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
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
class Figures:
    """Figures of merit of one motion, from its samples (``figures_of``).

    Attributes
    ----------
    duration : float
        ``T`` (s).
    peak_M1, peak_M2 : float
        ``max |M_i|`` (N m).
    rms_M1, rms_M2 : float
        ``sqrt(int M_i^2 dt / T)`` (N m).
    peak_lambda : float
        ``max sqrt(lam1^2 + lam2^2)`` (N): the largest horizontal contact force.
    peak_wheel_speed : float
        ``max |dalpha_i|`` over both drive wheels (rad/s).
    energy : float
        ``int (M1 dalpha1 + M2 dalpha2) dt`` (J), the net work of the drives
        (negative power counted as returned).
    effort : float
        ``int (M1^2 + M2^2) dt`` (N^2 m^2 s): the min-torque objective.
    friction_needed : float
        ``max |lambda| / (N1 + N2)``: the friction coefficient the no-slip
        assumption needs (``inf`` if the wheel loads vanish).
    """

    duration: float
    peak_M1: float
    peak_M2: float
    rms_M1: float
    rms_M2: float
    peak_lambda: float
    peak_wheel_speed: float
    energy: float
    effort: float
    friction_needed: float

    def as_dict(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def figures_of(samples: dict[str, np.ndarray]) -> Figures:
    """The figures of merit of a motion from its samples (``SAMPLE_COLUMNS``, shape (n,)).

    Integrals are ``sum(w * f)``; peaks the largest value over every sample.
    """
    t, w = samples["t"], samples["w"]
    M1, M2 = samples["M1"], samples["M2"]
    duration = float(t[-1] - t[0])
    lam = np.hypot(samples["lam1"], samples["lam2"])
    load = samples["N1"] + samples["N2"]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(load > 0, lam / load, np.inf)
    return Figures(
        duration=duration,
        peak_M1=float(np.max(np.abs(M1))), peak_M2=float(np.max(np.abs(M2))),
        rms_M1=math.sqrt(float(np.sum(w * M1**2)) / duration),
        rms_M2=math.sqrt(float(np.sum(w * M2**2)) / duration),
        peak_lambda=float(np.max(lam)),
        peak_wheel_speed=float(max(np.max(np.abs(samples["dalpha1"])), np.max(np.abs(samples["dalpha2"])))),
        energy=float(np.sum(w * (M1 * samples["dalpha1"] + M2 * samples["dalpha2"]))),
        effort=float(np.sum(w * (M1**2 + M2**2))),
        friction_needed=float(np.max(ratio)))


def simpson_weights(t: np.ndarray) -> np.ndarray:
    """Weights (s) of ``paper_case.integrate`` on the uniform grid ``t`` (n,):
    composite Simpson, the last interval by the trapezoid rule if ``n`` is even."""
    t = np.asarray(t, dtype=float)
    n = t.size
    w = np.zeros(n)
    if n < 3:
        w[:-1] += 0.5 * np.diff(t)
        w[1:] += 0.5 * np.diff(t)
        return w
    m = n if n % 2 else n - 1
    h = (t[m - 1] - t[0]) / (m - 1)
    w[:m] = 2.0
    w[1:m - 1:2] = 4.0
    w[0] = w[m - 1] = 1.0
    w *= h / 3
    if m < n:
        w[-2:] += 0.5 * (t[-1] - t[-2])
    return w


def paper_samples(case: CaseResult) -> dict[str, np.ndarray]:
    """The samples of the paper's motion: its uniform grid, Simpson weights."""
    columns = case.columns()
    tr = case.trajectory
    return {k: np.asarray(columns[k], dtype=float) for k in HISTORY_COLUMNS} | {
        "dp": tr.dp, "ddp": tr.ddp, "w": simpson_weights(tr.t)}


def node_times(profile: OptimalProfile, p_end: float) -> np.ndarray:
    """Times (s) of the collocation interval boundaries of ``profile``, shape (N+1,),
    checked against the solution grid: it holds each node's ``p`` at its time."""
    out = np.asarray(profile.node_times, dtype=float)
    t, p = profile.histories["t"], profile.histories["p"]
    k = np.clip(np.searchsorted(t, out), 0, t.size - 1)
    miss = float(np.max(np.abs(p[k] - profile.p_nodes)))
    if miss > 1e-6 * max(p_end, 1.0):
        raise ValueError(f"the solution grid does not hold the interval boundaries (off by {miss:.3g} in p)")
    return out


def segment_times(profile: OptimalProfile, p_end: float) -> np.ndarray:
    """The node times with the waits at rest before and after the motion as
    segments of their own: ``[0, t_0, ..., t_N, T]`` without empty ones."""
    nodes = node_times(profile, p_end)
    return np.r_[[0.0] if profile.dwell[0] else [], nodes, [profile.duration] if profile.dwell[1] else []]


def _left_limits(t_nodes: np.ndarray, duration: float) -> np.ndarray:
    """Times a hair (1e-9 of the duration) before each interior boundary: samples
    there belong to the interval that ends at the boundary (``sample`` gives a
    boundary itself to the interval that starts there)."""
    return t_nodes[1:-1] - 1e-9 * duration


def optimal_samples(profile: OptimalProfile, p_end: float, points: int = 8) -> dict[str, np.ndarray]:
    """The samples of an optimal profile (module notes), sorted by time."""
    if not profile.success:
        raise ValueError(f"no samples of a failed solve: {profile.message}")
    t_nodes = segment_times(profile, p_end)
    h = np.diff(t_nodes)
    x, wx = np.polynomial.legendre.leggauss(points)
    t_gauss = (t_nodes[:-1, None] + 0.5 * (x[None, :] + 1.0) * h[:, None]).ravel()
    w_gauss = (0.5 * wx[None, :] * h[:, None]).ravel()
    grid = profile.histories["t"]
    left = _left_limits(t_nodes, profile.duration)
    t = np.r_[grid, left, t_gauss]
    w = np.r_[np.zeros(grid.size + left.size), w_gauss]
    order = np.argsort(t, kind="stable")
    values = profile.sample(t[order])
    return {k: np.asarray(values[k], dtype=float) for k in SAMPLE_COLUMNS[:-1]} | {"w": w[order]}


def torque_jumps(profile: OptimalProfile, p_end: float) -> float:
    """Largest jump of ``M1`` or ``M2`` (N m) across an interior interval boundary.

    Piecewise-constant controls (the Gauss schemes) make the torques jump
    there; the size of the jumps is the discretisation error the peaks carry.
    """
    t_nodes = node_times(profile, p_end)
    if t_nodes.size < 3:
        return 0.0
    after = profile.sample(t_nodes[1:-1])
    before = profile.sample(_left_limits(t_nodes, profile.duration))
    return float(max(np.max(np.abs(after[k] - before[k])) for k in ("M1", "M2")))


@dataclass(frozen=True)
class ProfileRun:
    """One motion of the comparison: a layout, an inclination, a profile.

    ``samples`` and ``figures`` are ``None`` for a failed solve, whose
    ``optimal`` then says why (``status``, ``message``). ``case`` is the
    paper's case (profile ``"paper"``), ``optimal`` the solver's result (the
    others). ``attempts`` lists how the solve was started, in order
    (``"warm"``, ``"cold"``).
    """

    layout: Layout
    gamma: float
    profile: str
    samples: dict | None
    figures: Figures | None
    case: CaseResult | None = None
    optimal: OptimalProfile | None = None
    attempts: tuple[str, ...] = ()
    torque_jump: float | None = None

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
                row |= f.as_dict() | {"peak_torque": max(f.peak_M1, f.peak_M2),
                                      "rms_torque": math.sqrt(0.5 * (f.rms_M1**2 + f.rms_M2**2))}
            else:
                row |= {k: None for k in (*Figures.__dataclass_fields__, "peak_torque", "rms_torque")}
            row["saving"] = self.saving(r)
            row["objective"] = r.objective
            rows.append(row)
        return rows


def _quiet(_: str) -> None:
    pass


def _solve(problem: VelocityProfileProblem, label: str, warm: bool, progress: Progress,
           **values) -> tuple[OptimalProfile, tuple[str, ...]]:
    """Solve warm if asked, and cold again should the warm start fail."""
    attempts = ["warm" if warm else "cold"]
    result = problem.solve(warm=warm, **values)
    if not result.success and warm:
        progress(f"{label}: warm start failed ({result.status}), solving cold")
        attempts.append("cold")
        result = problem.solve(warm=False, **values)
    return result, tuple(attempts)


def run_comparison(params: RobotParams | None = None, settings: CompareSettings | None = None,
                   progress: Progress = _quiet) -> Comparison:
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
        by_gamma = {c.gamma: c for c in layout_cases}
        tracking = PathTracking(path, params, layout, paper_settings.track_offset)
        dynamics = PathDynamics(tracking)
        problems = {}
        for objective in ("min-torque", "min-time"):
            problems[objective] = VelocityProfileProblem(dynamics, objective, scheme=settings.scheme,
                                                         intervals=settings.intervals)
            build_times[f"{layout.value} {objective}"] = problems[objective].build_time
            progress(f"{layout.value}: {objective} problem built, {settings.scheme}, "
                     f"N = {settings.intervals} ({problems[objective].build_time:.2f} s)")
        for k, gamma in enumerate(settings.gammas):
            case = by_gamma[gamma]
            samples = paper_samples(case)
            runs.append(ProfileRun(layout, gamma, "paper", samples, figures_of(samples), case=case))
            label = f"{layout.value}, gamma = {gamma:.6g} rad"
            for objective, values in (
                    ("min-torque", {"duration": case.duration}),
                    ("min-time", {"torque_limit": settings.torque_limit,
                                  "wheel_speed_limit": settings.wheel_speed_limit})):
                result, attempts = _solve(problems[objective], f"{label}, {objective}", k > 0, progress,
                                          gamma=gamma, **values)
                if result.success:
                    samples = optimal_samples(result, dynamics.p_end, settings.quadrature_points)
                    runs.append(ProfileRun(layout, gamma, objective, samples, figures_of(samples),
                                           optimal=result, attempts=attempts,
                                           torque_jump=torque_jumps(result, dynamics.p_end)))
                else:
                    runs.append(ProfileRun(layout, gamma, objective, None, None, optimal=result,
                                           attempts=attempts))
                progress(f"{label}: {result.message}" if result.success else
                         f"{label}, {objective}: FAILED ({result.status}): {result.message}")
    paper = PaperResults(params, paper_settings, path, float(cases[0].track_offset), tuple(cases))
    return Comparison(params, settings, paper, tuple(runs), build_times, time.perf_counter() - clock)

"""The paper's case (Noga §6): inverse kinematics and dynamics along the sine path.

For each layout, the inverse kinematics is solved once (it does not depend on
the inclination); for each ``gamma`` one mapped call of the inverse dynamics
over the whole grid gives the torques and multipliers (Figs. 12-15), and a
round trip through the forward dynamics checks them (``round_trip``). The
wheel loads are the paper's, eqs. (18)/(24) (``Robot(..., wheel_loads="paper")``),
as in the equations of motion the paper prints.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..model.layout import Layout
from ..model.params import RobotParams
from ..model.robot import InverseDynamics, Robot
from ..path.geometry import Path, paper_path
from ..path.inverse_kinematics import KINEMATIC_COLUMNS, Trajectory, inverse_kinematics
from ..path.phases import PhaseProfile
from ..path.tracking import PathTracking
from ..util.checks import check_integer, check_number
from ..util.progress import Progress, quiet
from ..util.quadrature import integrate
from .round_trip import RoundTrip, RoundTripResult

__all__ = ["PaperSettings", "CaseResult", "PaperResults", "ClaimCheck", "run_layout", "run_case",
           "run_paper", "check_feasible", "check_propelling_claim", "check_inclination", "CSV_COLUMNS",
           "DYNAMIC_COLUMNS", "PEAK_QUANTITIES", "NON_NEGATIVE_FIELDS"]

DYNAMIC_COLUMNS = ("M1", "M2", "lam1", "lam2", "N1", "N2")
#: The columns of every time history the package writes (SI units): the paper's
#: case, the optimal profiles (``ocp``) and the samples of the comparison.
CSV_COLUMNS = KINEMATIC_COLUMNS + DYNAMIC_COLUMNS
PEAK_QUANTITIES = ("M1", "M2", "lam1", "lam2")


def check_inclination(name: str, value) -> float:
    """``value`` as an inclination of the motion plane (rad, finite, ``|gamma| < pi/2``),
    or a ``ValueError`` naming ``name``."""
    value = check_number(name, value)
    if not abs(value) < math.pi / 2:
        raise ValueError(f"{name} must lie in (-pi/2, pi/2) rad, got {value:g}")
    return value


#: Settings that may be 0 (a path without its tangent lines); the other numbers are positive.
NON_NEGATIVE_FIELDS = ("lead_in", "lead_out")


@dataclass(frozen=True)
class PaperSettings:
    """Settings of the paper's case (§6; defaults from docs/conventions.md).

    Parameters
    ----------
    amplitude, period : float
        ``A0`` and ``L`` of the sine (m).
    lead_in, lead_out : float
        Lengths of the tangent lines before and after the sine (m, >= 0).
    track_offset : float or None
        ``d = |AH|`` (m, > 0); ``None`` takes ``params.l5``.
    speed : float
        Steady speed of A (m/s).
    take_off, braking : float
        Ramp durations (s).
    samples : int
        Points of the uniform time grid (>= 3).
    layouts : tuple of Layout
    gammas : tuple of float
        Inclinations of the motion plane (rad, ``|gamma| < pi/2``).
    round_trip_tol : float
        CVODES tolerance of the round trip (see ``round_trip``).
    """

    amplitude: float = 1.0
    period: float = 2.45
    lead_in: float = 0.5
    lead_out: float = 0.5
    track_offset: float | None = None
    speed: float = 0.3
    take_off: float = 1.0
    braking: float = 1.0
    samples: int = 2001
    layouts: tuple[Layout, ...] = (Layout.DRAGGING, Layout.PROPELLING)
    gammas: tuple[float, ...] = (math.pi / 24, 0.0)
    round_trip_tol: float = 1e-13

    def __post_init__(self):
        for name in ("amplitude", "period", "speed", "take_off", "braking", "round_trip_tol",
                     "track_offset", "lead_in", "lead_out"):
            value = check_number(name, getattr(self, name), positive=name not in NON_NEGATIVE_FIELDS,
                                 non_negative=name in NON_NEGATIVE_FIELDS, required=name != "track_offset")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "samples", check_integer("samples", self.samples, minimum=3))
        layouts = tuple(Layout.parse(x) for x in self.layouts)
        if not layouts or len(set(layouts)) != len(layouts):
            raise ValueError(f"layouts must be distinct and at least one, got {self.layouts!r}")
        object.__setattr__(self, "layouts", layouts)
        gammas = tuple(check_inclination("gamma", g) for g in self.gammas)
        if not gammas or len(set(gammas)) != len(gammas):
            raise ValueError(f"gammas must be distinct and at least one, got {self.gammas!r}")
        object.__setattr__(self, "gammas", gammas)

    def path(self) -> Path:
        """The paper's path with these dimensions."""
        return paper_path(self.amplitude, self.period, self.lead_in, self.lead_out)

    def describe(self) -> dict:
        """A JSON-ready record of the settings."""
        return {"amplitude": self.amplitude, "period": self.period, "lead_in": self.lead_in,
                "lead_out": self.lead_out, "track_offset": self.track_offset, "speed": self.speed,
                "take_off": self.take_off, "braking": self.braking, "samples": int(self.samples),
                "layouts": [x.value for x in self.layouts], "gammas": list(self.gammas),
                "round_trip_tol": self.round_trip_tol}


@dataclass(frozen=True)
class CaseResult:
    """One layout at one inclination: motion, torques and their check.

    ``trajectory`` (SI units, see ``Trajectory``) and ``dynamics``
    (``InverseDynamics``, N m and N) share the time grid ``trajectory.t``;
    ``round_trip`` is ``None`` if it was not run. ``track_offset`` is ``d`` (m).
    """

    layout: Layout
    gamma: float
    trajectory: Trajectory
    dynamics: InverseDynamics
    profile: PhaseProfile
    path: Path
    track_offset: float
    round_trip: RoundTripResult | None = None
    timings: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Duration of the run (s)."""
        return self.trajectory.duration

    @property
    def peaks(self) -> dict[str, float]:
        """``max |x|`` of ``M1, M2`` (N m) and ``lam1, lam2`` (N)."""
        return {k: float(np.max(np.abs(getattr(self.dynamics, k)))) for k in PEAK_QUANTITIES}

    @property
    def rms(self) -> dict[str, float]:
        """Time RMS of the torques ``M1, M2`` (N m): ``sqrt(int M^2 dt / T)``."""
        t = self.trajectory.t
        return {k: math.sqrt(integrate(getattr(self.dynamics, k) ** 2, t) / self.duration)
                for k in ("M1", "M2")}

    @property
    def effort(self) -> float:
        """``int (M1^2 + M2^2) dt`` (N^2 m^2 s), the min-torque objective of this motion."""
        return integrate(self.dynamics.M1**2 + self.dynamics.M2**2, self.trajectory.t)

    @property
    def power(self) -> np.ndarray:
        """Mechanical power of the drives ``M1*dalpha1 + M2*dalpha2`` (W), shape (n,)."""
        return (self.dynamics.M1 * self.trajectory.dalpha1
                + self.dynamics.M2 * self.trajectory.dalpha2)

    @property
    def energy(self) -> float:
        """Mechanical energy of the drives ``int (M1 dalpha1 + M2 dalpha2) dt`` (J): the net
        work, negative power (braking, downhill) counted as returned."""
        return integrate(self.power, self.trajectory.t)

    @property
    def end_error(self) -> float:
        """Distance of H at the end of the run from the end of the path (m)."""
        tr = self.trajectory
        return float(np.hypot(tr.x_H[-1] - self.path.end[0], tr.y_H[-1] - self.path.end[1]))

    @property
    def round_trip_error(self) -> float | None:
        """Largest distance of the simulated H from the path (m), or None."""
        return None if self.round_trip is None else self.round_trip.max_path_distance

    def columns(self) -> dict[str, np.ndarray]:
        """The CSV columns, in the order of ``CSV_COLUMNS``, arrays of shape (n,)."""
        kin = self.trajectory.columns()
        return {k: kin[k] for k in KINEMATIC_COLUMNS} | {k: getattr(self.dynamics, k)
                                                        for k in DYNAMIC_COLUMNS}


@dataclass(frozen=True)
class PaperResults:
    """All cases of one run, with what they were computed from."""

    params: RobotParams
    settings: PaperSettings
    path: Path
    track_offset: float
    cases: tuple[CaseResult, ...]

    def case(self, layout: Layout | str, gamma: float) -> CaseResult:
        layout = Layout.parse(layout)
        for c in self.cases:
            if c.layout is layout and c.gamma == gamma:
                return c
        raise KeyError(f"no case {layout.value} at gamma = {gamma!r}")

    def claim(self) -> ClaimCheck:
        return check_propelling_claim(self.cases)


@dataclass(frozen=True)
class ClaimCheck:
    """The paper's claim "extremum values of the driving torques and the
    Lagrange multipliers are higher for the propelling system" (§6.2), per
    quantity: ``comparisons[q]`` lists ``(gamma, dragging_peak, propelling_peak)``
    for every inclination computed for both layouts.

    Peaks within ``TIE_RTOL`` of each other count as equal, not higher: when
    the extremum falls where both layouts move alike (on a straight line,
    during a ramp, ``dbeta = 0``) they agree to rounding, and which one comes
    out larger would be noise.
    """

    comparisons: dict[str, list[tuple[float, float, float]]]
    TIE_RTOL = 1e-9

    @property
    def checked(self) -> bool:
        return any(self.comparisons.values())

    def verdict(self, dragging: float, propelling: float) -> str:
        """``"higher"``, ``"equal"`` or ``"lower"``: the propelling peak against the dragging one."""
        if abs(propelling - dragging) <= self.TIE_RTOL * max(abs(propelling), abs(dragging)):
            return "equal"
        return "higher" if propelling > dragging else "lower"

    def holds(self, quantity: str) -> bool:
        """True if the propelling peak is higher at every inclination compared."""
        rows = self.comparisons[quantity]
        return bool(rows) and all(self.verdict(drag, prop) == "higher" for _, drag, prop in rows)

    def line(self) -> str:
        """One line saying, per quantity, whether the claim holds."""
        claim = 'paper\'s claim "extremum torques and multipliers are higher for the propelling system"'
        if not self.checked:
            return f"{claim}: not checked (needs both layouts at a common gamma)"
        parts = []
        for q, rows in self.comparisons.items():
            if self.holds(q):
                parts.append(f"{q} holds")
                continue
            failing = {}
            for g, drag, prop in rows:
                v = self.verdict(drag, prop)
                if v != "higher":
                    failing.setdefault(v, []).append(f"{g:.6g}")
            where = ", ".join(f"{'lower' if v == 'lower' else 'equal'} at gamma = {' and '.join(gs)}"
                              for v, gs in failing.items())
            parts.append(f"{q} does not hold ({where})")
        verdict = "holds" if all(self.holds(q) for q in self.comparisons) else "does not hold in full"
        return f"{claim} {verdict} for these settings: " + "; ".join(parts)


def check_propelling_claim(cases: Sequence[CaseResult]) -> ClaimCheck:
    """Compare the peaks of both layouts at each common inclination."""
    by_key = {(c.layout, c.gamma): c for c in cases}
    gammas = [c.gamma for c in cases if c.layout is Layout.DRAGGING
              and (Layout.PROPELLING, c.gamma) in by_key]
    comparisons: dict[str, list[tuple[float, float, float]]] = {q: [] for q in PEAK_QUANTITIES}
    for g in gammas:
        drag, prop = by_key[(Layout.DRAGGING, g)].peaks, by_key[(Layout.PROPELLING, g)].peaks
        for q in PEAK_QUANTITIES:
            comparisons[q].append((g, drag[q], prop[q]))
    return ClaimCheck(comparisons)


def run_layout(params: RobotParams, layout: Layout | str, settings: PaperSettings | None = None,
               gammas: Sequence[float] | None = None, round_trip: bool = True,
               path: Path | None = None, progress: Progress = quiet) -> list[CaseResult]:
    """All inclinations of one layout: one inverse kinematics, then per
    ``gamma`` one mapped inverse-dynamics call (and a round trip).

    Parameters
    ----------
    params : RobotParams
    layout : Layout or str
    settings : PaperSettings, optional
        Defaults to the paper's case.
    gammas : sequence of float, optional
        Overrides ``settings.gammas`` (rad).
    round_trip : bool
        Run the forward-dynamics check (``round_trip.RoundTrip``).
    path : Path, optional
        Defaults to ``settings.path()``.
    progress : callable
        Receives one line of text per step.
    """
    settings = settings or PaperSettings()
    layout = Layout.parse(layout)
    gammas = settings.gammas if gammas is None else tuple(float(g) for g in gammas)
    path = settings.path() if path is None else path
    tracking = PathTracking(path, params, layout, settings.track_offset)
    robot = Robot(params, layout, wheel_loads="paper")  # eqs. (18)/(24), as printed

    clock = time.perf_counter()
    trajectory, profile = inverse_kinematics(tracking, settings.speed, settings.take_off,
                                             settings.braking, n=settings.samples)
    kinematics_time = time.perf_counter() - clock
    progress(f"{layout.value}: inverse kinematics, {settings.samples} samples, "
             f"{trajectory.duration:.4g} s of motion ({kinematics_time:.2f} s)")

    r = params.r
    checker = None
    results = []
    for gamma in gammas:
        clock = time.perf_counter()
        # Formative wheel (eq. 6): dalpha = v_A/r, ddalpha = dv_A/r. One mapped call.
        dynamics = robot.inverse_dynamics(trajectory.beta, trajectory.dbeta, trajectory.ddbeta,
                                          trajectory.v_A / r, trajectory.dv_A / r, gamma)
        timings = {"inverse_kinematics_s": kinematics_time,
                   "inverse_dynamics_s": time.perf_counter() - clock}
        check = None
        if round_trip:
            clock = time.perf_counter()
            if checker is None:
                checker = RoundTrip(tracking, profile, trajectory.t, settings.round_trip_tol)
            check = checker.run(gamma, trajectory.p)
            timings["round_trip_s"] = time.perf_counter() - clock
        case = CaseResult(layout, gamma, trajectory, dynamics, profile, path, tracking.d, check, timings)
        results.append(case)
        rt = "" if check is None else f", round trip {check.max_path_distance:.3g} m"
        progress(f"{layout.value}, gamma = {gamma:.6g} rad: inverse dynamics "
                 f"({timings['inverse_dynamics_s'] * 1e3:.1f} ms){rt}")
    return results


def run_case(params: RobotParams, layout: Layout | str, gamma: float,
             settings: PaperSettings | None = None, round_trip: bool = True) -> CaseResult:
    """One layout at one inclination (rad)."""
    return run_layout(params, layout, settings, gammas=(gamma,), round_trip=round_trip)[0]


def check_feasible(params: RobotParams, settings: PaperSettings) -> PhaseProfile:
    """Raise ValueError unless the case can be solved: a valid path and offset,
    the heading within 90 deg of the path, the phases shorter than the run.

    Cheap (one integration of the geometry over ``p``); ``run_paper`` calls it
    before reporting any progress, so a bad setting is one error and nothing else.
    """
    # The distance A travels depends on beta(p) only, the same for both layouts.
    tracking = PathTracking(settings.path(), params, settings.layouts[0], settings.track_offset)
    distance = float(tracking.geometry(n=max(settings.samples, 2001)).s_A[-1])
    return PhaseProfile(distance, settings.speed, settings.take_off, settings.braking)


def run_paper(params: RobotParams, settings: PaperSettings | None = None, round_trip: bool = True,
              progress: Progress = quiet) -> PaperResults:
    """Every layout and inclination of ``settings`` (default: the paper's four cases)."""
    settings = settings or PaperSettings()
    check_feasible(params, settings)
    path = settings.path()
    for jump in path.curvature_jumps:
        progress(f"warning: {jump}")
    tracking_offset = params.l5 if settings.track_offset is None else settings.track_offset
    cases: list[CaseResult] = []
    for layout in settings.layouts:
        cases += run_layout(params, layout, settings, round_trip=round_trip, path=path,
                            progress=progress)
    return PaperResults(params, settings, path, float(tracking_offset), tuple(cases))

"""The paper's case (Noga §6): inverse kinematics and dynamics along the sine path.

For each layout, the inverse kinematics is solved once (it does not depend on
the inclination); for each ``gamma`` one mapped call of the inverse dynamics
over the whole grid gives the torques and multipliers (Figs. 12-15), and a
round trip through the forward dynamics checks them (``round_trip``).

The wheel loads are by default the paper's, eqs. (18)/(24), as in the
equations of motion the paper prints (``PaperSettings.wheel_loads = "paper"``:
it reproduces the paper); ``"dynamic"`` takes them from the dynamics, with the
caster's contact placed by the bracket angle ``psi`` of the inverse
kinematics (``model.robot.Robot``). Along a ``Route`` a segment's own
``gamma`` applies to its samples, the case's ``gamma`` elsewhere.

Every case carries a verdict (``case_verdict``, ``model.validity``): no
wheel or caster lifts off, the friction each drive wheel needs is within the
floor's (a route segment's own, or ``FRICTION_CEILING``), and the round trip
keeps H within ``ROUND_TRIP_TOL`` of the path. A grid coarser than
``VERDICT_SAMPLES`` is every ``k``-th sample of a finer one the case is computed
and judged on (``paper.verdict``): how coarsely the outputs are sampled does not
change the verdict.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, fields, is_dataclass, replace

import numpy as np

from ..model.layout import Layout
from ..model.params import RobotParams
from ..model.robot import InverseDynamics, Robot
from ..model.validity import Verdict
from ..path.geometry import Path
from ..path.grade_label import grade_label, route_grades
from ..path.inverse_kinematics import KINEMATIC_COLUMNS, Trajectory, inverse_kinematics
from ..path.phases import PhaseProfile
from ..path.tracking import PathTracking
from ..util.progress import Progress, quiet
from ..util.quadrature import integrate
from .round_trip import RoundTrip, RoundTripResult
from .settings import NON_NEGATIVE_FIELDS, PaperSettings, check_inclination
from .verdict import (
    ROUND_TRIP_TOL,
    VERDICT_SAMPLES,
    case_verdict,
    sample_gammas,
    verdict_samples,
    verdict_step,
)

__all__ = ["PaperSettings", "CaseResult", "PaperResults", "ClaimCheck", "run_layout", "run_case",
           "run_paper", "check_feasible", "check_propelling_claim", "check_inclination", "case_verdict",
           "sample_gammas", "CSV_COLUMNS", "COLUMN_UNITS", "DYNAMIC_COLUMNS", "PEAK_QUANTITIES",
           "NON_NEGATIVE_FIELDS", "ROUND_TRIP_TOL", "VERDICT_SAMPLES", "LOAD_MODEL_TEXT"]

DYNAMIC_COLUMNS = ("M1", "M2", "lam1", "lam2", "N1", "N2", "N3", "mu1", "mu2")
#: The columns of every time history the package writes (SI units): the paper's
#: case, the optimal profiles (``ocp``) and the samples of the comparison.
CSV_COLUMNS = KINEMATIC_COLUMNS + DYNAMIC_COLUMNS
#: The unit of each column of ``CSV_COLUMNS`` (and of the samples' ``dp``, ``ddp``, ``w``);
#: ``"-"``: dimensionless. ``p`` is the path parameter (m of arc on lines and arcs).
COLUMN_UNITS = {
    "t": "s", "p": "m", "x_A": "m", "y_A": "m", "x_H": "m", "y_H": "m",
    "beta": "rad", "dbeta": "rad/s", "ddbeta": "rad/s^2", "psi": "rad", "dpsi": "rad/s",
    "alpha1": "rad", "alpha2": "rad", "alpha3": "rad", "dalpha1": "rad/s", "dalpha2": "rad/s",
    "dalpha3": "rad/s", "v_A": "m/s", "dv_A": "m/s^2", "M1": "N m", "M2": "N m", "lam1": "N", "lam2": "N",
    "N1": "N", "N2": "N", "N3": "N", "mu1": "-", "mu2": "-", "dp": "m/s", "ddp": "m/s^2", "w": "s",
}
PEAK_QUANTITIES = ("M1", "M2", "lam1", "lam2")
#: How each load model is named in the outputs.
LOAD_MODEL_TEXT = {"paper": "the paper's wheel loads, eqs. (18)/(24)",
                   "dynamic": "wheel loads from the dynamics (load transfer, the caster at its contact)"}


@dataclass(frozen=True)
class CaseResult:
    """One layout at one inclination: motion, torques and their check.

    ``trajectory`` (SI units, see ``Trajectory``) and ``dynamics``
    (``InverseDynamics``, N m and N) share the time grid ``trajectory.t``;
    ``round_trip`` is ``None`` if it was not run. ``track_offset`` is ``d`` (m).
    ``wheel_loads`` the load model; ``gammas`` the inclination per sample (rad,
    (n,)) where a route sets its own on some segment, else None (``gamma``
    everywhere); ``verdict`` whether the case can be trusted (``case_verdict``).
    ``gamma`` is the case's key; on a route that grades every segment (``route_grades``
    not None) it is the first segment's grade, and the outputs name the route's grades.
    ``judged``: the samples the verdict reads (``paper.verdict.VERDICT_COLUMNS``, (m,)) where
    the case was computed on a finer grid than its own (``VERDICT_SAMPLES``), else None.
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
    wheel_loads: str = "paper"
    gammas: np.ndarray | None = field(default=None, repr=False)
    verdict: Verdict = field(default_factory=Verdict)
    judged: dict | None = field(default=None, repr=False)

    @property
    def valid(self) -> bool:
        """Every check of ``verdict`` passed."""
        return self.verdict.valid

    @property
    def route_grades(self) -> tuple[float, ...] | None:
        """The grade of every segment (rad) where the route sets each, else None (``path.grade_label``)."""
        return route_grades(self.path)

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
    grades: tuple[float, ...] | None = None  # the route's, where it grades every segment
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
                    failing.setdefault(v, []).append(grade_label(g, self.grades, "{rad:.6g}"))
            at = "" if self.grades is not None else "at gamma = "
            where = ", ".join(f"{'lower' if v == 'lower' else 'equal'} {at}{' and '.join(gs)}"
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
    return ClaimCheck(comparisons, cases[0].route_grades if cases else None)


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
        Defaults to the paper's case; ``settings.wheel_loads`` is the load model.
    gammas : sequence of float, optional
        Overrides ``settings.gammas`` (rad).
    round_trip : bool
        Run the forward-dynamics check (``round_trip.RoundTrip``).
    path : Path, optional
        Defaults to ``settings.path()``; a ``Route``'s segment gammas apply to their samples.
    progress : callable
        Receives one line of text per step.
    """
    settings = settings or PaperSettings()
    layout = Layout.parse(layout)
    gammas = settings.gammas if gammas is None else tuple(float(g) for g in gammas)
    path = settings.path() if path is None else path
    tracking = PathTracking(path, params, layout, settings.track_offset)
    robot = Robot(params, layout, wheel_loads=settings.wheel_loads)

    # A coarse grid is every k-th sample of the fine one the case is computed and judged on.
    k = verdict_step(settings.samples)
    clock = time.perf_counter()
    trajectory, profile = inverse_kinematics(tracking, settings.speed, settings.take_off,
                                             settings.braking, n=(settings.samples - 1) * k + 1)
    kinematics_time = time.perf_counter() - clock
    judged_on = "" if k == 1 else f" (judged on {trajectory.t.size})"
    progress(f"{layout.value}: inverse kinematics, {settings.samples} samples{judged_on}, "
             f"{trajectory.duration:.4g} s of motion ({kinematics_time:.2f} s)")

    r = params.r
    grades = route_grades(path)
    checker = None
    results = []
    for gamma in gammas:
        clock = time.perf_counter()
        per_sample = sample_gammas(path, trajectory.p, gamma)
        # Formative wheel (eq. 6): dalpha = v_A/r, ddalpha = dv_A/r; psi places the
        # caster in the dynamic load model (the paper's ignores it). One mapped call.
        dynamics = robot.inverse_dynamics(trajectory.beta, trajectory.dbeta, trajectory.ddbeta,
                                          trajectory.v_A / r, trajectory.dv_A / r,
                                          gamma if per_sample is None else per_sample, psi=trajectory.psi)
        timings = {"inverse_kinematics_s": kinematics_time,
                   "inverse_dynamics_s": time.perf_counter() - clock}
        check = None
        if round_trip:
            clock = time.perf_counter()
            if checker is None:
                checker = RoundTrip(tracking, profile, trajectory.t, settings.round_trip_tol,
                                    wheel_loads=settings.wheel_loads)
            check = checker.run(gamma, trajectory.p)
            timings["round_trip_s"] = time.perf_counter() - clock
        case = CaseResult(layout, gamma, trajectory, dynamics, profile, path, tracking.d, check, timings,
                          settings.wheel_loads, per_sample)
        case = replace(case, verdict=case_verdict(case))
        if k > 1:
            judged = verdict_samples(trajectory, dynamics)
            case = replace(_every(case, k), verdict=case.verdict, judged=judged)
        results.append(case)
        rt = "" if check is None else f", round trip {check.max_path_distance:.3g} m"
        progress(f"{layout.value}, {grade_label(gamma, grades)}: inverse dynamics "
                 f"({timings['inverse_dynamics_s'] * 1e3:.1f} ms){rt}"
                 + ("" if case.valid else "; INVALID: " + "; ".join(case.verdict.reasons)))
    return results


def _every(record, k: int):
    """``record`` (a dataclass) with every array of the fine grid, in it and in the dataclasses
    it holds, thinned to every ``k``-th sample."""
    size = record.trajectory.t.size

    def thin(value):
        if isinstance(value, np.ndarray) and value.ndim == 1 and value.size == size:
            return value[::k]
        if is_dataclass(value) and not isinstance(value, type):
            return replace(value, **{f.name: thin(getattr(value, f.name)) for f in fields(value) if f.init})
        return value

    return replace(record, **{f.name: thin(getattr(record, f.name))
                              for f in fields(record) if f.name not in ("path", "profile", "verdict")})


def run_case(params: RobotParams, layout: Layout | str, gamma: float,
             settings: PaperSettings | None = None, round_trip: bool = True,
             path: Path | None = None) -> CaseResult:
    """One layout at one inclination (rad)."""
    return run_layout(params, layout, settings, gammas=(gamma,), round_trip=round_trip, path=path)[0]


def check_feasible(params: RobotParams, settings: PaperSettings, path: Path | None = None) -> PhaseProfile:
    """Raise ValueError unless the case can be solved: a valid path and offset,
    the heading within 90 deg of the path, the phases shorter than the run.

    Cheap (one integration of the geometry over ``p``); ``run_paper`` calls it
    before reporting any progress, so a bad setting is one error and nothing else.
    ``path`` defaults to ``settings.path()``.
    """
    # The distance A travels depends on beta(p) only, the same for both layouts.
    path = settings.path() if path is None else path
    tracking = PathTracking(path, params, settings.layouts[0], settings.track_offset)
    distance = float(tracking.geometry(n=max(settings.samples, 2001)).s_A[-1])
    return PhaseProfile(distance, settings.speed, settings.take_off, settings.braking)


def run_paper(params: RobotParams, settings: PaperSettings | None = None, round_trip: bool = True,
              progress: Progress = quiet, path: Path | None = None) -> PaperResults:
    """Every layout and inclination of ``settings`` (default: the paper's four cases),
    along ``path`` (default ``settings.path()``, e.g. a ``Route``)."""
    settings = settings or PaperSettings()
    path = settings.path() if path is None else path
    check_feasible(params, settings, path)
    for jump in path.curvature_jumps:
        progress(f"warning: {jump}")
    tracking_offset = params.l5 if settings.track_offset is None else settings.track_offset
    cases: list[CaseResult] = []
    for layout in settings.layouts:
        cases += run_layout(params, layout, settings, round_trip=round_trip, path=path,
                            progress=progress)
    return PaperResults(params, settings, path, float(tracking_offset), tuple(cases))

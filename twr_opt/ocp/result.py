"""Result of an optimal velocity profile: success, status, named arrays, a sampler."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np

from ..model.validity import Verdict

__all__ = ["OptimalProfile", "Overshoot", "LazyColumns"]


class LazyColumns(Mapping):
    """Named columns computed at their first use, then kept.

    A result's histories are for files and plots, not for its verdict (the
    dense check has its own samples): a solve that is only judged, as in a
    sweep or a refinement round, does not pay for them.
    """

    def __init__(self, compute: Callable[[], dict]):
        self._compute: Callable[[], dict] | None = compute
        self._columns: dict | None = None

    def _get(self) -> dict:
        if self._columns is None:
            self._columns, self._compute = self._compute(), None
        return self._columns

    def __getitem__(self, key):
        return self._get()[key]

    def __iter__(self) -> Iterator:
        return iter(self._get())

    def __len__(self) -> int:
        return len(self._get())

    def __or__(self, other: Mapping) -> dict:
        return dict(self._get()) | dict(other)

    def __ror__(self, other: Mapping) -> dict:
        return dict(other) | dict(self._get())


@dataclass(frozen=True)
class Overshoot:
    """Largest limit violation found by dense sampling between the nodes.

    ``torque`` (N m) and ``wheel_speed`` (rad/s) beyond their limits,
    ``friction`` the largest ``mu_i - friction`` (the friction a wheel needs
    beyond the limit), ``current`` (A) and ``voltage`` (V) beyond the drive's
    peak current and supply, by its exact model, ``lift_off`` how far (N) a
    normal load falls below its margin, ``speed`` (m/s) how far H's speed
    exceeds a route segment's speed limit; 0 where the limit holds everywhere
    or is not set.
    """

    torque: float = 0.0
    wheel_speed: float = 0.0
    friction: float = 0.0
    current: float = 0.0
    voltage: float = 0.0
    lift_off: float = 0.0
    speed: float = 0.0

    def as_dict(self) -> dict[str, float]:
        """The overshoots by name with their units."""
        return {"torque_Nm": self.torque, "wheel_speed_rad_s": self.wheel_speed,
                "friction": self.friction, "current_A": self.current, "voltage_V": self.voltage,
                "lift_off_N": self.lift_off, "speed_m_s": self.speed}


@dataclass(frozen=True)
class OptimalProfile:
    """An optimal velocity profile along the path, or the reason there is none.

    Attributes
    ----------
    success : bool
        True only when the solver converged to a point that meets every limit.
    status : str
        IPOPT's return status (or the pre-check that refused the problem;
        ``"Stopped_Cycling"``: stopped where it cycled, no other rule tried after;
        ``"Newton_Converged"``: a warm re-solve by Newton's method, ``warm_newton.py``).
    message : str
        One line for people: what was found, or which limit binds where.
    objective_name, scheme : str
    intervals, iterations : int
        (``iterations``: IPOPT's, and the Newton steps of a warm re-solve tried first.)
    solve_time : float
        Wall time of the solve (s), the build excluded.
    objective : float
        The optimal value (``s``, ``N^2 m^2 s`` or mixed, by objective); NaN on failure.
    duration : float
        ``T`` (s); NaN on failure.
    gamma : float
        Inclination (rad).
    histories : mapping of ndarray (n,)
        The paper's CSV columns on the solution grid (nodes and collocation
        points), computed at first use (``LazyColumns``); empty on failure.
    overshoot : Overshoot
    effort : float
        ``int (M1^2 + M2^2) dt`` (N^2 m^2 s), by the scheme's quadrature.
    model_error : float
        Largest difference (N m) between the torques the NLP saw (its
        polynomial coefficient functions, ``path_model.py``) and the full
        inverse dynamics of the solution, at the evaluation points.
    p_nodes : ndarray (N+1,)
        The interval boundaries in ``p`` (fixed by the problem: evenly spaced
        within each path segment).
    node_times : ndarray (N+1,)
        When the motion passes them (s).
    dwell : (float, float)
        How long the robot waits at rest at the start and at the end (s),
        part of ``duration`` (min-torque only; 0 otherwise).
    verdict : Verdict
        Whether the result can be trusted (``model.validity``): no wheel or
        caster lifts off, the friction each wheel needs is within the limit
        (or a plausible ceiling), the limits hold between the nodes, the
        model error is small. ``valid`` is ``success`` and this together.
    drive : DriveParams or None
        The drive the problem had (its limits and battery), if any.
    battery_energy : float
        The drive's battery energy over the run (J), by its exact model on
        the dense grid, the waits included; NaN without a drive.
    battery_energy_smoothed : float
        The same by the optimiser's smoothed drive model (J): what the smoothing
        adds (NaN without a drive).
    drive_eps : float
        The width (W) of that smoothing (``transcription.DRIVE_EPS``, narrower
        where the solve sharpened it: ``start``); NaN without a drive.
    dense : dict of ndarray
        The dense check's samples between the nodes, ``dense_per_interval``
        an interval in order, its ends included (the along-path outputs and
        ``t, p, dp, ddp``); empty on failure.
    dense_per_interval : int
        The scheme's (``Collocation.dense_per_interval``); 0 on failure.
    start : str
        How the solve started: ``"cold"``, ``"warm"`` or ``"warm then cold"``
        (a warm start that failed, repeated cold), followed by what a cold solve
        that did not converge was repeated with (``ocp.fallbacks``: ``" then
        loqo"``, ``" then from min-torque"``, ``" then loqo from trapezoidal"``,
        ``" then monotone"``...; with a drive first ``" then from 1.6 W"``, a
        smoother drive model halved back to the problem's; ``iterations`` and
        ``solve_time`` count every attempt, the easier problem's included), and
        ``" then sharpened"`` where its drive model's smoothing was narrowed
        (``drive_eps``; ``ocp.drive_smoothing``).
    """

    success: bool
    status: str
    message: str
    objective_name: str
    scheme: str
    intervals: int
    iterations: int
    solve_time: float
    objective: float
    duration: float
    gamma: float
    limits: dict = field(default_factory=dict)
    histories: Mapping = field(default_factory=dict, repr=False, compare=False)
    overshoot: Overshoot = field(default_factory=Overshoot)
    effort: float = float("nan")
    model_error: float = float("nan")
    p_nodes: np.ndarray | None = field(default=None, repr=False, compare=False)
    node_times: np.ndarray | None = field(default=None, repr=False, compare=False)
    dwell: tuple[float, float] = (0.0, 0.0)
    start: str = "cold"
    drive: object = None
    battery_energy: float = float("nan")
    battery_energy_smoothed: float = float("nan")
    drive_eps: float = float("nan")
    verdict: Verdict = field(default_factory=Verdict)
    dense: dict = field(default_factory=dict, repr=False, compare=False)
    dense_per_interval: int = 0

    @property
    def valid(self) -> bool:
        """Solved, and every check of ``verdict`` passed: a result to trust."""
        return self.success and self.verdict.valid
    _sampler: object = field(default=None, repr=False, compare=False)

    def sample(self, t) -> dict[str, np.ndarray]:
        """Every history column at the times ``t`` (s), from the collocation polynomials
        (at rest during the waits, ``dwell``, and before 0 and after ``duration``, at the ends)."""
        if not self.success or self._sampler is None:
            raise ValueError(f"no solution to sample: {self.message}")
        t = np.asarray(t, dtype=float)
        if t.ndim > 1 or t.size == 0 or not np.all(np.isfinite(t)):
            raise ValueError(f"t must be finite times (s), a number or a non-empty 1-D array, got {t!r}")
        return self._sampler(t)

    @property
    def peaks(self) -> dict[str, float]:
        """Largest absolute value of M1, M2, lam1, lam2 on the solution grid."""
        if not self.success:
            return {}
        return {k: float(np.max(np.abs(self.histories[k]))) for k in ("M1", "M2", "lam1", "lam2")}

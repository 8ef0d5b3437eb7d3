"""Figures of merit of a motion, from its time histories, the same way for every motion.

A motion is given by its *samples*: a dict of arrays of the history columns
(``paper.case.CSV_COLUMNS``), ``dp``, ``ddp`` and a quadrature weight ``w``
(s) per sample, such that ``int f dt = sum(w * f)``; ``figures_of`` takes
the peaks as the largest value over every sample and the integrals as those
sums.

- The paper's motion (``paper_samples``): its uniform grid with Simpson
  weights (``util.quadrature``, the rule of ``CaseResult.rms`` and
  ``CaseResult.energy``, so the figures equal those).
- An optimal profile (``optimal_samples``): its solution grid (weight 0,
  where the peaks are looked for too) and ``points`` Gauss-Legendre points
  inside each collocation interval and each wait at rest, which carry the
  weights. The control is continuous and piecewise linear, so the torques
  are continuous with kinks at the interval boundaries: a rule that never
  samples a boundary integrates each smooth piece to high order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..ocp import OptimalProfile, PathDynamics
from ..ocp.histories import motion_histories
from ..paper.case import CSV_COLUMNS, CaseResult
from ..util.quadrature import simpson_weights

__all__ = ["SAMPLE_COLUMNS", "Figures", "figures_of", "paper_samples", "optimal_samples", "segment_times"]

#: Columns of the samples of every motion: the history columns, ``dp``, ``ddp`` and ``w`` (s).
SAMPLE_COLUMNS = CSV_COLUMNS + ("dp", "ddp", "w")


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
        (negative power counted as returned: every joule of braking regenerated).
    positive_work : float
        ``int (max(M1 dalpha1, 0) + max(M2 dalpha2, 0)) dt`` (J): the work the drives put in,
        what a supply that takes nothing back gives at the wheels (the motor's and the
        gearbox's losses not included: ``twr_opt.drive`` has those).
    effort : float
        ``int (M1^2 + M2^2) dt`` (N^2 m^2 s): the min-torque objective.
    friction_needed : float
        ``max(mu1_needed, mu2_needed)``: the friction coefficient the no-slip
        assumption needs at the wheel that needs most.
    mu1_needed, mu2_needed : float
        ``max mu_i = |F_i| / N_i`` over the samples where wheel ``i`` is
        loaded (``N_i > 0``): the friction each drive wheel needs (``inf`` if
        it is never loaded).
    least_load : float
        ``min`` of ``N1, N2, N3`` over every sample (N): below 0 a wheel or the
        caster lifts off.
    """

    duration: float
    peak_M1: float
    peak_M2: float
    rms_M1: float
    rms_M2: float
    peak_lambda: float
    peak_wheel_speed: float
    energy: float
    positive_work: float
    effort: float
    friction_needed: float
    mu1_needed: float
    mu2_needed: float
    least_load: float

    def as_dict(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    @property
    def peak_torque(self) -> float:
        """``max(peak_M1, peak_M2)`` (N m)."""
        return max(self.peak_M1, self.peak_M2)


def figures_of(samples: dict[str, np.ndarray]) -> Figures:
    """The figures of merit of a motion from its samples (``SAMPLE_COLUMNS``, shape (n,)).

    Integrals are ``sum(w * f)``; peaks the largest value over every sample.
    """
    t, w = samples["t"], samples["w"]
    M1, M2 = samples["M1"], samples["M2"]
    P1, P2 = M1 * samples["dalpha1"], M2 * samples["dalpha2"]  # each drive's power (W)
    duration = float(t[-1] - t[0])
    lam = np.hypot(samples["lam1"], samples["lam2"])
    mu = [float(np.max(samples[f"mu{i}"], where=samples[f"N{i}"] > 0, initial=-np.inf)) for i in (1, 2)]
    mu = [m if m > -np.inf else np.inf for m in mu]
    return Figures(
        duration=duration,
        peak_M1=float(np.max(np.abs(M1))), peak_M2=float(np.max(np.abs(M2))),
        rms_M1=math.sqrt(float(np.sum(w * M1**2)) / duration),
        rms_M2=math.sqrt(float(np.sum(w * M2**2)) / duration),
        peak_lambda=float(np.max(lam)),
        peak_wheel_speed=float(max(np.max(np.abs(samples["dalpha1"])), np.max(np.abs(samples["dalpha2"])))),
        energy=float(np.sum(w * (P1 + P2))),
        positive_work=float(np.sum(w * (np.maximum(P1, 0.0) + np.maximum(P2, 0.0)))),
        effort=float(np.sum(w * (M1**2 + M2**2))),
        friction_needed=max(mu), mu1_needed=mu[0], mu2_needed=mu[1],
        least_load=float(min(np.min(samples[k]) for k in ("N1", "N2", "N3"))))


def paper_samples(case: CaseResult, dynamics: PathDynamics | None = None) -> dict[str, np.ndarray]:
    """The samples of the paper's motion: its uniform grid, Simpson weights; with ``dynamics``
    (the optima's model) its outputs by that model, not by the case's own. The two differ
    where a wheel turns slowly: the case's rolling resistance follows the wheel's rate, and
    is none at rest; along the path it is that of the motion about to start
    (docs/conventions.md), which the optima are solved and checked with. Compared by the
    case's own, a min-torque optimum on a ramp cost more than the paper's motion (-0.1 %)."""
    tr = case.trajectory
    columns = case.columns() if dynamics is None else motion_histories(
        dynamics, tr.t, tr.p, tr.dp, tr.ddp, case.gamma, dynamics.tracking.params.vector())
    return {k: np.asarray(columns[k], dtype=float) for k in CSV_COLUMNS} | {
        "dp": tr.dp, "ddp": tr.ddp, "w": simpson_weights(tr.t)}


def segment_times(profile: OptimalProfile) -> np.ndarray:
    """The interval boundaries (s) with the waits at rest before and after the
    motion as segments of their own: ``[0, t_0, ..., t_N, T]`` without empty ones."""
    nodes = np.asarray(profile.node_times, dtype=float)
    return np.r_[[0.0] if profile.dwell[0] else [], nodes, [profile.duration] if profile.dwell[1] else []]


def optimal_samples(profile: OptimalProfile, points: int = 8) -> dict[str, np.ndarray]:
    """The samples of an optimal profile (module notes), sorted by time."""
    if not profile.success:
        raise ValueError(f"no samples of a failed solve: {profile.message}")
    t_nodes = segment_times(profile)
    h = np.diff(t_nodes)
    x, wx = np.polynomial.legendre.leggauss(points)
    t_gauss = (t_nodes[:-1, None] + 0.5 * (x[None, :] + 1.0) * h[:, None]).ravel()
    w_gauss = (0.5 * wx[None, :] * h[:, None]).ravel()
    grid = profile.histories["t"]
    t = np.r_[grid, t_gauss]
    w = np.r_[np.zeros(grid.size), w_gauss]
    order = np.argsort(t, kind="stable")
    values = profile.sample(t[order])
    return {k: np.asarray(values[k], dtype=float) for k in SAMPLE_COLUMNS[:-1]} | {"w": w[order]}

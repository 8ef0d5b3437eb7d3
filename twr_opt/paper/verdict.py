"""The verdict of a run of the paper's case: the model's assumptions and the round trip.

A case is valid when no drive wheel or the caster lifts off, the friction
each drive wheel needs stays within the floor's (a route segment's own, or
``model.validity.FRICTION_CEILING``), H keeps to a route segment's own speed
limit, and the round trip through the forward dynamics keeps H within
``ROUND_TRIP_TOL`` of the path (``model.validity``). ``motion_verdict`` is that
verdict without the round trip, on any sampled motion: the paper's motion as a
drive's duty (``twr-opt size``) is judged by it.

A case is judged on at least ``VERDICT_SAMPLES`` samples whatever grid its outputs are on:
a coarser grid is every ``k``-th sample of a finer one (``verdict_step``), on which the case
is computed, checked and round-tripped, then thinned to its own; the verdict keeps the fine
grid's samples (``CaseResult.judged``), so a verdict given again (another ``friction``) is
judged on them too. Three samples of the paper's motion see 0.23 of the 0.35 friction it needs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from ..model.validity import Finding, Verdict, assumption_findings
from ..path.geometry import Path
from ..path.route import Route

if TYPE_CHECKING:
    from .case import CaseResult

__all__ = ["ROUND_TRIP_TOL", "SPEED_TOL", "VERDICT_SAMPLES", "case_verdict", "motion_verdict",
           "sample_gammas", "verdict_step", "verdict_samples"]

#: The largest distance (m) of the round trip's simulated H from the path for a valid case:
#: the integration error is about 1e-7 m on the paper's slope (propelling; restarted every
#: ``round_trip.WINDOW_S`` s), a model that disagrees with itself leaves the path by
#: centimetres (tests/test_paper_case.py).
ROUND_TRIP_TOL = 1e-3
#: H's speed may exceed a route segment's speed limit by this much (relative): the allowance
#: an optimal profile has for its limits between the nodes.
SPEED_TOL = 1e-3
#: The fewest samples of the uniform time grid a case is judged on (the paper's figures' grid).
VERDICT_SAMPLES = 2001
#: The columns of a case's samples the verdict reads.
VERDICT_COLUMNS = ("t", "p", "dp", "N1", "N2", "N3", "mu1", "mu2")


def verdict_step(samples: int) -> int:
    """``k``: a uniform grid of ``samples`` points is every ``k``-th point of the grid of
    ``(samples - 1) k + 1 >= VERDICT_SAMPLES`` points a case on it is judged on (1: its own)."""
    return max(1, -(-(VERDICT_SAMPLES - 1) // (int(samples) - 1)))


def verdict_samples(trajectory, dynamics) -> dict[str, np.ndarray]:
    """The samples ``case_verdict`` reads (``VERDICT_COLUMNS``) of a trajectory and its
    inverse dynamics (``Trajectory``, ``InverseDynamics``)."""
    return {k: getattr(trajectory if hasattr(trajectory, k) else dynamics, k) for k in VERDICT_COLUMNS}


def sample_gammas(path: Path, p: np.ndarray, gamma: float) -> np.ndarray | None:
    """The inclination at each path parameter ``p`` (rad, (n,)): a ``Route``
    segment's own ``gamma`` where it sets one, ``gamma`` elsewhere; None where
    the path sets none (``gamma`` everywhere)."""
    own = path.gammas if isinstance(path, Route) else ()
    if all(g is None for g in own):
        return None
    values = np.array([np.nan if g is None else float(g) for g in own])[path.segment_at(p)]
    return np.where(np.isnan(values), float(gamma), values)


def case_verdict(case: CaseResult, friction: float | None = None, lift_off: float = 0.0,
                 round_trip_tol: float = ROUND_TRIP_TOL) -> Verdict:
    """Whether a case can be trusted (``model.validity``), on its ``judged`` samples where it
    has them (a grid finer than its own, module notes), else on its own.

    Parameters
    ----------
    case : CaseResult
    friction : float, optional
        The floor's friction coefficient where a route segment sets none of its
        own (a segment's own applies on its samples); None: ``FRICTION_CEILING``.
    lift_off : float
        The least normal load (N) each wheel and the caster must keep.
    round_trip_tol : float
        The largest distance (m) of the round trip's H from the path.
    """
    samples = case.judged if case.judged is not None else verdict_samples(case.trajectory, case.dynamics)
    verdict = motion_verdict(case.path, samples, friction, lift_off)
    if case.round_trip is None:
        return verdict
    distance = case.round_trip.max_path_distance
    found = [] if distance <= round_trip_tol else [
        Finding("round trip", f"the simulated H leaves the path by {distance:.3g} m "
                f"(tolerance {round_trip_tol:g} m): the forward dynamics does not "
                "return the motion the torques were computed for", distance, round_trip_tol)]
    return verdict.with_findings(found, ("round trip",))


def motion_verdict(path: Path, samples: Mapping, friction: float | None = None,
                   lift_off: float = 0.0) -> Verdict:
    """The model's assumptions on a sampled motion along ``path``: no wheel or the caster
    lifts off, the friction each drive wheel needs within a route segment's own or
    ``friction`` (None: ``FRICTION_CEILING``), and H within a route segment's own speed
    limit (``SPEED_TOL``). ``samples``: ``t`` (s), ``p``, ``dp``, ``N1, N2, N3`` (N),
    ``mu1, mu2``: the paper's motion of a case, or the same motion as a drive's duty."""
    own = path.frictions if isinstance(path, Route) else ()
    per_segment = any(f is not None for f in own)
    findings = [f for f in assumption_findings(samples, friction, lift_off)
                if not (per_segment and f.check == "friction")]
    if per_segment:
        limits = np.array([np.nan if f is None else f for f in own])[path.segment_at(samples["p"])]
        for value in np.unique(limits):  # NaN (the ceiling's samples) is its own group
            mask = np.isnan(limits) if np.isnan(value) else limits == value
            if mask.any():
                part = {k: samples[k][mask] for k in ("t", "p", "mu1", "mu2")}
                findings += assumption_findings(part, friction if np.isnan(value) else float(value))
    checks = ["lift-off", "friction"]
    speed_limits = path.speed_limits if isinstance(path, Route) else ()
    if any(v is not None for v in speed_limits):
        checks.append("speed limit")
        findings += _speed_findings(path, samples)
    return Verdict(tuple(findings), tuple(checks))


def _speed_findings(route: Route, samples: Mapping) -> list[Finding]:
    """H's speed on ``samples`` (``t``, ``p``, ``dp``) against each segment's own speed limit
    (relative tolerance ``SPEED_TOL``), the worst sample of each segment that exceeds it."""
    t, p = samples["t"], samples["p"]
    v_H = samples["dp"] * route.parameter_speed(p)
    segment = route.segment_at(p)
    found = []
    for k, limit in enumerate(route.speed_limits):
        on = np.flatnonzero(segment == k)
        if limit is None or on.size == 0:
            continue
        worst = on[np.argmax(v_H[on])]
        if v_H[worst] > limit * (1 + SPEED_TOL):
            found.append(Finding("speed limit", f"H's speed {v_H[worst]:.4g} m/s exceeds segment {k}'s speed "
                                 f"limit {limit:g} m/s at t = {t[worst]:.4g} s, p = {p[worst]:.4g}",
                                 float(v_H[worst]), float(limit), float(t[worst]), float(p[worst])))
    return found

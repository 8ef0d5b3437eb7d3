"""Optimal profiles that keep the model's assumptions: traction limits held between the nodes.

The main job's motions must be ones the model describes: every drive wheel
rolls without slipping (the friction it needs, ``mu_i``, within the floor's)
and no wheel or the caster lifts off (each normal load above a margin). The
fastest motion runs into both, so ``fastest`` solves min-time with the
per-wheel friction and the no-lift-off limits (``ocp.spec.LIMITS``) as a
cone program (``ocp.conic_min_time``) and refines its grid until every limit
holds between the nodes as well, as ``ocp.refine.solve_refined`` does for the
boxes, here with the friction of each wheel and the loads checked too
(``traction_excess``, on the same dense samples as the profile's verdict).

The slow motions (min-torque in the paper's time) need a small part of the
floor's friction; ``judged`` checks a profile solved without the traction
limits against them (``model.validity``), and ``comparison`` solves again
with the limits only when that check fails.
"""

from __future__ import annotations

import numpy as np

from ..model.validity import FRICTION_TOL, LOAD_TOL, Verdict, assumption_findings
from ..ocp import OptimalProfile, PathDynamics
from ..ocp.conic_min_time import ConicMinTime
from ..ocp.postprocess import DENSE_PER_INTERVAL
from ..ocp.refine import DEFAULT_TOLERANCE, interval_excess, refine_nodes
from .metrics import segment_times

__all__ = ["BOX_LIMITS", "TRACTION_LIMITS", "traction_excess", "fastest", "judged", "dense_samples"]

BOX_LIMITS = ("torque_limit", "wheel_speed_limit")
TRACTION_LIMITS = ("friction", "lift_off")
# A load below its margin by LOAD_TOL fails the verdict where a friction over its limit by
# FRICTION_TOL (relative) does: a lift-off excess is counted in units of this (N), so that
# one refinement tolerance serves both.
_LOAD_SCALE = LOAD_TOL / FRICTION_TOL


def dense_samples(profile: OptimalProfile, per_interval: int = DENSE_PER_INTERVAL) -> dict[str, np.ndarray]:
    """Every history column at ``per_interval`` evenly spaced times in each interval
    (and each wait at rest) of a solved profile: the samples its verdict is judged on."""
    edges = segment_times(profile)
    s = np.linspace(0.0, 1.0, per_interval)
    t = np.unique((edges[:-1, None] + np.diff(edges)[:, None] * s[None, :]).ravel())
    return profile.sample(t)


def traction_excess(profile: OptimalProfile, friction: float | None, lift_off: float | None) -> np.ndarray:
    """Worst excess per interval (N,) of the traction limits between the nodes:
    ``mu_i / friction - 1`` of each loaded drive wheel, ``(lift_off - N) / 10 N`` of
    each load (0.01 N below the margin counts as 1e-3); ``-inf`` where none is set."""
    t_nodes = np.asarray(profile.node_times, dtype=float)
    N = t_nodes.size - 1
    s = np.linspace(0.0, 1.0, DENSE_PER_INTERVAL)
    t = (t_nodes[:-1, None] + np.diff(t_nodes)[:, None] * s[None, :]).ravel()
    h = profile.sample(t)
    excess = np.full(t.size, -np.inf)
    if friction is not None:
        for i in ("1", "2"):
            mu = np.where(h["N" + i] > 0, h["mu" + i], -np.inf)
            excess = np.maximum(excess, mu / friction - 1.0)
    if lift_off is not None:
        for k in ("N1", "N2", "N3"):
            excess = np.maximum(excess, (lift_off - h[k]) / _LOAD_SCALE)
    return excess.reshape(N, s.size).max(axis=1)


def fastest(dynamics: PathDynamics, gamma: float, torque_limit: float, wheel_speed_limit: float,
            friction: float | None = None, lift_off: float | None = None, intervals: int = 200,
            tolerance: float = DEFAULT_TOLERANCE, max_rounds: int = 6,
            max_intervals: int = 8000) -> tuple[OptimalProfile, int]:
    """The min-time profile under the boxes and, where given, the traction limits,
    every limit held between the nodes within ``tolerance`` (relative).

    Parameters
    ----------
    dynamics : PathDynamics
    gamma : float
        Inclination (rad).
    torque_limit, wheel_speed_limit : float
        ``|M_i|`` (N m) and ``|dalpha_i|`` (rad/s) limits.
    friction : float, optional
        The friction coefficient each drive wheel may use (``mu_i <= friction``).
    lift_off : float, optional
        The least normal load (N) of each wheel and the caster.
    intervals : int
        ``N`` of the first grid; intervals over the tolerance are split (``refine.refine_nodes``).
    max_rounds, max_intervals : int
        The refinement's budget: solves after the first, and the largest grid.

    Returns
    -------
    (OptimalProfile, int)
        The last solve (a failed one as it is) and the number of solves. When the
        budget ran out first, the profile's verdict says which limit it misses.
    """
    limits = BOX_LIMITS + tuple(n for n, v in zip(TRACTION_LIMITS, (friction, lift_off), strict=True)
                                if v is not None)
    values = {"torque_limit": torque_limit, "wheel_speed_limit": wheel_speed_limit, "friction": friction,
              "lift_off": lift_off}
    values = {k: v for k, v in values.items() if v is not None}
    nodes, solves = None, 0
    while True:
        problem = ConicMinTime(dynamics, intervals=intervals, nodes=nodes, limits=limits)
        result = problem.solve(gamma=gamma, **values)
        solves += 1
        if not result.success:
            return result, solves
        box, _ = interval_excess(result, {k: values[k] for k in BOX_LIMITS})
        excess = np.maximum(box, traction_excess(result, friction, lift_off))
        if not np.any(excess > tolerance) or solves > max_rounds:
            return result, solves
        nodes = refine_nodes(result.p_nodes, excess, tolerance)
        if nodes.size - 1 > max_intervals:
            return result, solves


def judged(profile: OptimalProfile, friction: float | None, lift_off: float) -> Verdict:
    """The verdict of a solved profile against the traction limits given (``model.validity``
    on ``dense_samples``): its own findings but friction and lift-off, which were judged
    against the limits it was solved with, and the findings of these."""
    kept = tuple(f for f in profile.verdict.findings if f.check not in ("friction", "lift-off"))
    found = assumption_findings(dense_samples(profile), friction, lift_off)
    checks = tuple(dict.fromkeys(profile.verdict.checks + ("lift-off", "friction")))
    return Verdict(kept + tuple(found), checks)

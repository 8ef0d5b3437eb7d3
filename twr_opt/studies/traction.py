"""Optimal profiles that keep the model's assumptions: traction limits held between the nodes.

The main job's motions must be ones the model describes: every drive wheel
rolls without slipping (the friction it needs, ``mu_i``, within the floor's)
and no wheel or the caster lifts off (each normal load above a margin). The
fastest motion runs into both, so ``fastest`` solves min-time with the
per-wheel friction and the no-lift-off limits (``ocp.spec.LIMITS``) as a
cone program (``ocp.conic_min_time``) and refines its grid until every limit
holds between the nodes as well (``refined_mesh.refine_case``: the boxes,
the friction of each wheel and the loads).

The slow motions (min-torque in the paper's time) need a small part of the
floor's friction; ``judged`` checks a profile solved without the traction
limits against them (``model.validity``), and ``comparison`` solves again
with the limits only when that check fails.
"""

from __future__ import annotations

import numpy as np

from ..model.validity import Verdict, assumption_findings
from ..ocp import OptimalProfile, PathDynamics
from ..ocp.postprocess import dense_times
from ..ocp.refine import DEFAULT_TOLERANCE
from .metrics import segment_times
from .refined_mesh import refine_case

__all__ = ["BOX_LIMITS", "TRACTION_LIMITS", "fastest", "judged", "dense_samples", "refined_again",
           "slips_or_lifts"]

BOX_LIMITS = ("torque_limit", "wheel_speed_limit")
TRACTION_LIMITS = ("friction", "lift_off")

def dense_samples(profile: OptimalProfile, per_interval: int | None = None) -> dict[str, np.ndarray]:
    """Every history column at ``per_interval`` (by default the profile's
    ``dense_per_interval``) evenly spaced times in each interval (and each wait at
    rest) of a solved profile, its ends included, interval after interval: the
    samples its verdict is judged on (``model.validity``, ``per_interval``)."""
    if not profile.success:
        raise ValueError(f"no solution to sample: {profile.message}")
    return profile.sample(dense_times(segment_times(profile), per_interval or profile.dense_per_interval))


def fastest(dynamics: PathDynamics, gamma: float, torque_limit: float, wheel_speed_limit: float,
            friction: float | None = None, lift_off: float | None = None, intervals: int = 200,
            tolerance: float = DEFAULT_TOLERANCE, nodes=None) -> tuple[OptimalProfile, int]:
    """The min-time profile under the boxes and, where given, the traction limits,
    every limit held between the nodes within ``tolerance`` (relative): the refined
    mesh of ``refined_mesh.refine_case`` (the cone program where it applies).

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
        ``N`` of the first grid.
    nodes : array, optional
        The first grid itself instead (another solve's: ``ocp.refine.solve_refined``).

    Returns
    -------
    (OptimalProfile, int)
        The last solve (a failed one as it is) and the number of solves. When the
        budget ran out first, the profile's verdict says which limit it misses.
    """
    limits = BOX_LIMITS + tuple(n for n, v in zip(TRACTION_LIMITS, (friction, lift_off), strict=True)
                                if v is not None)
    values = {"gamma": gamma, "torque_limit": torque_limit, "wheel_speed_limit": wheel_speed_limit,
              "friction": friction, "lift_off": lift_off}
    values = {k: v for k, v in values.items() if v is not None}
    result, rounds = refine_case(dynamics, "min-time", limits, values, intervals=intervals,
                                 tolerance=tolerance, nodes=nodes)
    return result, len(rounds)


def judged(profile: OptimalProfile, friction: float | None, lift_off: float) -> Verdict:
    """The verdict of a solved profile against the traction limits given (``model.validity``
    on ``dense_samples``): its own findings but friction and lift-off, which were judged
    against the limits it was solved with, and the findings of these."""
    kept = tuple(f for f in profile.verdict.findings if f.check not in ("friction", "lift-off"))
    found = assumption_findings(dense_samples(profile), friction, lift_off,
                                per_interval=profile.dense_per_interval)
    checks = tuple(dict.fromkeys(profile.verdict.checks + ("lift-off", "friction")))
    return Verdict(kept + tuple(found), checks)


def slips_or_lifts(verdict: Verdict) -> bool:
    """Whether ``verdict`` finds a drive wheel slipping or a wheel or the caster lifting off."""
    return any(f.check in ("friction", "lift-off") for f in verdict.findings)


def refined_again(dynamics: PathDynamics, profile: OptimalProfile, values: dict, scheme: str,
                  intervals: int) -> tuple[OptimalProfile, str]:
    """``profile`` (a solve of min-torque at ``values``, the keywords of ``solve``) solved again
    on a refined mesh (``refined_mesh.refine_case``: split, or held forward where a crawl ran
    back) where its verdict finds a limit broken between the nodes, and a note saying so;
    else ``(profile, "")``."""
    if not profile.success or all(f.check != "limit between nodes" for f in profile.verdict.findings):
        return profile, ""
    limits = tuple(k for k in TRACTION_LIMITS if k in values)
    result, rounds = refine_case(dynamics, "min-torque", limits, values, scheme=scheme, intervals=intervals)
    return result, (f"{'; ' if limits else ''}solved again on a refined mesh ({len(rounds)} solves, "
                    f"N = {result.intervals}): the first broke a limit between the nodes")

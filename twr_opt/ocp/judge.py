"""The verdict of a solved profile: the model's assumptions on the dense grid, the limits
between the nodes, and the optimiser's model against the full one.

``postprocess.profile_of`` samples a result densely between its nodes with the full
model; ``judge`` reads those samples and says whether the result can be trusted
(``model.validity``): a wheel lifts off or slips (against the floor's friction, a
route segment's own where it sets one, or a plausible ceiling), a limit is exceeded
between the nodes, the optimiser's torques, int M^2 or battery energy miss the full model's.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.validity import Finding, Verdict, assumption_findings
from .result import Overshoot
from .transcription import DRIVE_EPS

__all__ = ["judge", "BETWEEN_NODES_TOL", "MODEL_ERROR_TOL", "BATTERY_TOL", "EFFORT_TOL", "PATH_TOL",
           "SPEED_TOL", "speed_held"]

# A limit may be exceeded between the nodes by this much (relative to it) and the
# result still count as holding it; the NLP's torques may miss the full model's by
# MODEL_ERROR_TOL (relative to the peak torque).
BETWEEN_NODES_TOL = 1e-3
MODEL_ERROR_TOL = 1e-6
# The optimiser's battery energy (its quadrature of the smoothed power) may differ from the exact
# model's on the dense grid by this much (relative). The smoothing overstates it by ~0.1 % on a
# motion that draws power throughout; by 2-4 % on downhill min-energy runs, which coast near zero
# wheel power (12 V drives, N = 100, hermite-simpson), where the finding says so.
BATTERY_TOL = 1e-2
# The optimiser's int M^2 dt may differ from the full model's on the dense grid by this much
# (relative), where it is minimised: Radau-3 at N = 100 on a route of three grades, whose
# optimum crawls through the first interval after a joint, misses it by 0.7 %.
EFFORT_TOL = 1e-2
# The dense samples may run past the path's ends, or back along it, by this much (m) before
# the motion counts as leaving the path or reversing between the nodes (where the NLP bounds
# p and dp >= 0 at its points only): below a floor's or a sensor's resolution, the wheel
# turning 0.07 deg back. Hermite-Simpson's cubic set off on a 0.2 rad slope 1.6 mm back past
# the start, the wait's hold let go, Legendre-2's 0.64 mm (N = 60); Radau-3 crawling over a
# joint of grades dips 0.04 mm at N = 100, half that at N = 200.
PATH_TOL = 1e-4
# The samples' speed along the path (dp, m/s) may be this far below zero before the motion
# counts as running backwards between the nodes: the rolling resistance's smoothed sign flips
# within a rim speed of 0.25 mm/s (path_dynamics.SIGN_WIDTH). Where a Gauss scheme's speed and
# position polynomials disagree (its ODE holds at its points only), the position can keep going
# forward while the speed runs back: Legendre-2's crawl on the S-bend's slope, dp down to
# -0.21 m/s in a result marked valid, its int M^2 0.4 % below every consistent scheme's. The
# trapezoidal scheme is not held to it: its speed between the nodes is the quadratic of its
# accelerations, not the rate of its position, which its node speeds keep going forward.
SPEED_TOL = 1e-3
# The box limits; friction and lift-off are judged as assumptions on the dense grid.
_OVERSHOOTS = (("torque", "torque_limit", "N m", "|M_i|"),
               ("wheel_speed", "wheel_speed_limit", "rad/s", "|dalpha_i|"))


def judge(fine: dict, per_interval: int, values: dict, overshoot: Overshoot, model_error: float,
          battery: tuple[float, float, float] = (math.nan,) * 3, speed_limit: float = math.inf,
          family: str = "trapezoidal", effort: tuple[float, float] = (math.nan,) * 2,
          frictions: np.ndarray | None = None, peaks: dict | None = None,
          path_ends: tuple[float, float] | None = None) -> Verdict:
    """The verdict of a solved profile (``model.validity``): the model's
    assumptions on the dense grid (``per_interval`` samples an interval), the limits
    between the nodes, the model error,
    and with a drive the optimiser's battery energy against the exact model's
    (``battery``: the optimiser's, the exact model's and the smoothed model's on the
    dense grid, J; ``family`` the scheme's); ``speed_limit`` (m/s) the slowest of a
    route's segment speed limits, the scale of their tolerance; ``frictions`` the friction
    limit per sample where a route's segments set their own (NaN: none), else the solve's;
    ``peaks`` what the caller took with its own series in one pass (``util.peaks.peak_rows``):
    ``"torque"`` the largest |M_i| (the scale of the model error), ``"traction"`` the extremes
    of ``traction_rows(fine)`` (``model.validity``); taken here where absent; ``path_ends`` the
    path's first and last ``p`` (m), which the samples keep within, going forward (``PATH_TOL``)."""
    peaks = peaks or {}
    friction = values.get("friction") if frictions is None else frictions
    findings = _traction_findings(fine, per_interval, friction, values.get("lift_off", 0.0),
                                  peaks.get("traction"))
    for field, name, unit, what in _OVERSHOOTS:
        excess = getattr(overshoot, field)
        if name in values and excess > BETWEEN_NODES_TOL * values[name]:
            findings.append(Finding("limit between nodes", f"{what} exceeds {name} = {values[name]:g} {unit} "
                                    f"by {excess:.3g} {unit} between the collocation nodes (refine the grid: "
                                    "more intervals, or another scheme)", excess, values[name]))
    if path_ends is not None:
        # (a speed running back where the position does too is the same finding)
        findings += _path_findings(fine, *path_ends) or _speed_findings(fine, family)
    drive = values.get("drive_params")
    if drive is not None:
        for field, rating, unit in (("current", drive.current_peak, "A"), ("voltage", drive.voltage, "V")):
            excess = getattr(overshoot, field)
            if excess > BETWEEN_NODES_TOL * rating:
                findings.append(Finding("limit between nodes", f"the drive's {field} exceeds its {rating:g} "
                                        f"{unit} by {excess:.3g} {unit} between the nodes", excess, rating))
    if overshoot.speed > BETWEEN_NODES_TOL * speed_limit:  # m/s: relative to the slowest segment limit
        findings.append(Finding("limit between nodes", f"H's speed exceeds its segment's speed limit by "
                                f"{overshoot.speed:.3g} m/s between the nodes", overshoot.speed, 0.0))
    findings += _battery_findings(*battery, family, values.get("drive_eps", DRIVE_EPS))
    seen, exact = effort
    if math.isfinite(seen) and math.isfinite(exact) and \
            abs(seen - exact) > EFFORT_TOL * max(abs(exact), 1e-6):
        miss = abs(seen - exact) / abs(exact)
        findings.append(Finding("model error", f"the optimiser's int M^2 dt {seen:.4g} N^2 m^2 s misses the "
                                f"full model's on the dense grid ({exact:.4g}) by {miss:.2%}: its quadrature "
                                "does not resolve the torques (more intervals, or another scheme)",
                                seen, exact))
    peak = max(peaks["torque"] if "torque" in peaks else
               max(float(fine["M1"].max()), -float(fine["M1"].min()), float(fine["M2"].max()),
                   -float(fine["M2"].min())), 1e-9)
    if model_error > MODEL_ERROR_TOL * peak:
        findings.append(Finding("model error", f"the optimiser's torques miss the full model by "
                                f"{model_error:.3g} N m", model_error, MODEL_ERROR_TOL * peak))
    return Verdict(tuple(findings), ("lift-off", "friction", "limits between nodes", "model error"))


def _path_findings(fine: dict, start: float, end: float) -> list[Finding]:
    """The samples' ``p`` beyond the path's ends, or back along it from the furthest it had
    reached, by more than ``PATH_TOL``."""
    p, t = fine["p"], fine["t"]
    if p.size > 1 and float(np.min(np.diff(p))) >= 0.0:  # going forward (the trapezoidal scheme's)
        places = ((0, start - float(p[0])), (p.size - 1, float(p[-1]) - end), (0, 0.0))
    else:
        back = np.maximum.accumulate(p) - p  # how far behind its furthest point so far
        places = ((int(np.argmin(p)), start - float(np.min(p))), (int(np.argmax(p)), float(np.max(p)) - end),
                  (int(np.argmax(back)), float(np.max(back))))
    found = []
    for (k, amount), what in zip(places, ("back past the path's start", "on past the path's end",
                                          "back along the path"), strict=True):
        if amount > PATH_TOL and not (found and what == "back along the path"):
            found.append(Finding("limit between nodes", f"the motion runs {amount * 1e3:.3g} mm {what} "
                                 f"between the nodes (at t = {t[k]:.4g} s, p = {p[k]:.4g} m: refine the "
                                 "grid, or another scheme)", amount, PATH_TOL, float(t[k]), float(p[k])))
    return found


def speed_held(family: str) -> bool:
    """Whether the samples' speed of a scheme of ``family`` is judged (``SPEED_TOL``): its motion
    can run back between the nodes, and the refinement can hold it forward there
    (``Collocation.forward_rows``); not the trapezoidal scheme's (module notes)."""
    return family != "trapezoidal"


def _speed_findings(fine: dict, family: str) -> list[Finding]:
    """The samples' speed along the path below ``-SPEED_TOL`` (a scheme ``speed_held``)."""
    if not speed_held(family):
        return []
    k = int(np.argmin(fine["dp"]))
    slowest = float(fine["dp"][k])
    if slowest >= -SPEED_TOL:
        return []
    t, p = float(fine["t"][k]), float(fine["p"][k])
    return [Finding("limit between nodes", f"the motion's speed along the path runs negative between the "
                    f"nodes, dp = {slowest:.3g} m/s, its wheels turning backwards (at t = {t:.4g} s, "
                    f"p = {p:.4g} m: refine the grid, or another scheme)", -slowest, SPEED_TOL, t, p)]


def _traction_findings(fine: dict, per_interval: int, friction, lift_off: float,
                       extremes: tuple | None = None) -> list[Finding]:
    """``assumption_findings`` on the dense grid, ``friction`` the limit (None: the plausible
    ceiling) or, where a route's segments set their own, one per sample (NaN: the ceiling
    there), judged in groups of the intervals with one limit; ``extremes`` those of
    ``traction_rows(fine)``, where taken."""
    if not isinstance(friction, np.ndarray):
        return assumption_findings(fine, friction, lift_off, per_interval=per_interval, extremes=extremes)
    found = [f for f in assumption_findings(fine, None, lift_off, per_interval=per_interval,
                                            extremes=extremes) if f.check != "friction"]
    of_interval = np.reshape(friction, (-1, per_interval))[:, 0]  # at its first node: inside it
    for limit in np.unique(of_interval):
        group = np.repeat(np.isnan(of_interval) if np.isnan(limit) else of_interval == limit, per_interval)
        part = {k: fine[k][group] for k in ("t", "p", "mu1", "mu2", "N1", "N2") if k in fine}
        found += [f for f in assumption_findings(part, None if np.isnan(limit) else float(limit),
                                                 per_interval=per_interval) if f.check == "friction"]
    return found


def _battery_miss(seen: float, exact: float) -> bool:
    """The optimiser's battery energy ``seen`` misses the exact model's by more than ``BATTERY_TOL``."""
    return math.isfinite(seen) and math.isfinite(exact) and \
        abs(seen - exact) > BATTERY_TOL * max(abs(exact), 1.0)


def _smoothing_misses(seen: float, exact: float, smoothed: float) -> bool:
    """A battery miss (``_battery_miss``) that the smoothing of the drive model explains:
    that model on the dense grid (``smoothed``) is as far from the exact one as ``seen``
    is from it, not a quadrature that misses its own model."""
    return _battery_miss(seen, exact) and bool(np.isfinite(smoothed)) \
        and abs(smoothed - exact) >= abs(seen - smoothed)


def _battery_findings(seen: float, exact: float, smoothed: float, family: str, eps: float) -> list[Finding]:
    """The optimiser's battery energy ``seen`` against the exact model's, and why it misses:
    the smoothing of its drive model (``eps`` W wide; ``smoothed``, that model on the dense
    grid, is as far off) or its quadrature (it misses ``smoothed``)."""
    if not _battery_miss(seen, exact):
        return []
    if _smoothing_misses(seen, exact, smoothed):
        why = (f"its drive model, smoothed {eps:g} W wide at the gearbox switch and the battery's "
               f"max(P, 0), is {abs(smoothed - exact) / abs(exact):.2%} off on this motion, which runs near "
               "zero wheel power (coasting, gentle braking); battery_energy is the exact model's")
    else:
        why = ("its quadrature does not resolve the battery power (more intervals"
               + (", or hermite-simpson)" if family == "trapezoidal" else ")"))
    return [Finding("model error", f"the optimiser's battery energy {seen:.4g} J misses the drive's exact "
                    f"model ({exact:.4g} J) by {abs(seen - exact) / abs(exact):.2%}: {why}", seen, exact)]

"""From the NLP's solution to an ``OptimalProfile``: histories, the dense check, the diagnosis of a failure.

Every result is checked where the NLP did not look: the limits on a dense
grid between the nodes (``Overshoot``, the peaks between its samples refined:
``util.peaks``), and the torques the NLP saw (its
interpolated coefficient functions) against the full model (``model_error``).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from ..drive.electrical import electrical
from ..drive.envelope import battery_power_at
from ..model.validity import Finding, Verdict, assumption_findings
from ..util.peaks import peak_rows
from ..util.quadrature import simpson_weights
from .histories import motion_histories
from .path_dynamics import PathDynamics
from .result import LazyColumns, OptimalProfile, Overshoot
from .spec import battery_in_objective, effort_in_objective
from .transcription import DRIVE_EPS, Transcription

__all__ = ["profile_of", "failure", "diagnose", "dense_times", "signed_series"]

BINDING = 0.999  # a limit the last iterate of a failed solve uses this much of (or more) is named


def dense_times(node_times, per_interval: int) -> np.ndarray:
    """The dense check's times (s): ``per_interval`` an interval (the scheme's
    ``Collocation.dense_per_interval``), evenly spaced, its ends included (each
    node twice, closing one interval and opening the next), in order."""
    node_times = np.asarray(node_times, dtype=float)
    t = node_times[:-1, None] + np.diff(node_times)[:, None] * _fractions(per_interval)
    t[:, -1] = node_times[1:]  # exactly: the times never run back at a node
    return t.ravel()


@cache
def _fractions(per_interval: int) -> np.ndarray:
    return np.linspace(0.0, 1.0, per_interval)


@cache
def _simpson(per_interval: int) -> np.ndarray:
    """Composite Simpson over one interval of the dense check, as fractions of its duration."""
    return simpson_weights(np.linspace(0.0, 1.0, per_interval))


def _header(tr: Transcription, values: dict, iterations: int, solve_time: float, start: str) -> dict:
    """The fields every result has, success or not."""
    return {"objective_name": tr.objective.name, "scheme": tr.scheme.name,
            "intervals": tr.collocation.N, "iterations": iterations, "solve_time": solve_time,
            "gamma": values["gamma"], "limits": limits_of(values), "start": start}


_NOT_LIMITS = ("gamma", "params", "drive", "drive_params", "drive_eps")


def limits_of(values: dict) -> dict:
    """The limits, weight and duration of a solve as the result reports them."""
    return {k: v for k, v in values.items() if k not in _NOT_LIMITS}


def failure(tr: Transcription, status: str, message: str, values: dict, iterations: int,
            solve_time: float, start: str) -> OptimalProfile:
    """A failed solve: no histories, NaN figures, the reason in ``message``."""
    return OptimalProfile(success=False, status=status, message=message, objective=float("nan"),
                          duration=float("nan"), **_header(tr, values, iterations, solve_time, start))


def diagnose(tr: Transcription, dynamics: PathDynamics, x, pvec, values: dict, status: str = "") -> str:
    """Which limit binds where, at the last iterate of a failed solve (``status`` IPOPT's)."""
    parts = tr.unpack(x, pvec)
    h = parts["h"].ravel()
    if not np.all(np.isfinite(h)) or np.any(h <= 0):
        return "the solver stopped at an unusable iterate"
    col = tr.collocation
    motion_t = col.point_times(h)
    xs, us = col.dense(tr.states(parts), motion_t, h)
    t = motion_t + max(float(np.ravel(parts["dwell"])[0]), 0.0)  # after the wait at the start
    out = dynamics.evaluate(xs[0], xs[1], us[0], values["gamma"], values["params"])
    worst = [(ratio, f"{text} at t = {t[k]:.4g} s, p = {xs[0, k]:.4g}")
             for ratio, text, k in _iterate_limits(out, values, t)]
    found = ("IPOPT found no motion within the limits (locally infeasible)"
             if status == "Infeasible_Problem_Detected" else "the solver did not converge")
    found += f" (T = {h.sum():.4g} s" + (", fixed: it may be below the least time; min-time finds that)"
                                          if tr.objective.fixed_duration else ")")
    if not worst:
        return found
    worst.sort(key=lambda w: -w[0])
    binding = [w for ratio, w in worst if ratio >= BINDING] or [worst[0][1]]
    return f"{found}; at the last iterate: " + "; ".join(binding)


def _iterate_limits(out: dict, values: dict, t) -> list[tuple[float, str, int]]:
    """Each limit of ``values`` at the samples of ``out``: (its worst use relative to the
    limit, what and how much, the sample), the drive's current and voltage with a drive."""
    found = []

    def use(what, unit, value, limit):
        k = int(np.argmax(value))
        found.append((value[k] / limit, f"{what} {value[k]:.4g}{unit} (limit {limit:g}{unit})", k))

    for name, keys, unit, what in (("torque_limit", ("M1", "M2"), " N m", "torque"),
                                   ("wheel_speed_limit", ("dalpha1", "dalpha2"), " rad/s", "wheel speed")):
        if name in values:
            use(what, unit, np.maximum(np.abs(out[keys[0]]), np.abs(out[keys[1]])), values[name])
    if "friction" in values and "mu1" in out:
        use("friction needed", "", np.maximum(out["mu1"], out["mu2"]), values["friction"])
    drive = values.get("drive_params")
    if drive is not None:
        e = electrical(drive, t, out["dalpha1"], out["dalpha2"], out["ddalpha1"], out["ddalpha2"],
                       out["M1"], out["M2"])
        use("motor current", " A", np.maximum(np.abs(e["I1"]), np.abs(e["I2"])), drive.current_peak)
        use("motor voltage", " V", np.maximum(np.abs(e["V1"]), np.abs(e["V2"])), drive.voltage)
    return found


def profile_of(tr: Transcription, dynamics: PathDynamics, x, pvec, values: dict, status: str,
               iterations: int, solve_time: float, start: str) -> OptimalProfile:
    """The successful solve ``x`` as a result: histories on the solution grid,
    a sampler for any time, the dense check and the model error."""
    col = tr.collocation
    parts = tr.unpack(x, pvec)
    h = parts["h"].ravel()
    states = tr.states(parts)
    gamma, params = values["gamma"], values["params"]
    # The waits at rest (an inactive one ends a hair above its bound: none), and
    # the node times of the motion between them.
    dwell = np.asarray(parts["dwell"], dtype=float).ravel()
    wait_start, wait_end = (float(w) if w > 1e-9 * float(parts["T"].item()) else 0.0 for w in dwell)
    moving = float(h.sum())
    T = wait_start + moving + wait_end
    node_times = wait_start + np.concatenate([[0.0], np.cumsum(h)])

    def motion(t):
        """(p, dp, ddp) at the times t."""
        xs, us = col.dense(states, t - wait_start, h)  # clipped to the motion: at rest outside
        slack = 1e-12 * T  # the point times and the node times round differently
        at_rest = (t < wait_start - slack) | (t > wait_start + moving + slack)
        xs[1, at_rest], us[0, at_rest] = 0.0, 0.0
        return xs[0], xs[1], us[0]

    def sampler(t):
        t = np.asarray(t, dtype=float)
        return motion_histories(dynamics, t, *motion(t), gamma, params)

    def grid():  # the histories' times: the nodes, the evaluation points and the waits' ends
        points = wait_start + col.point_times(h)
        return np.unique(np.r_[[0.0] if wait_start else [], node_times, points, [T] if wait_end else []])

    # One evaluation of the full model, densely between the nodes (the scheme's
    # dense_per_interval samples an interval, its ends included) for the limits where the
    # NLP did not look, and at the evaluation points (most of them among those samples) for
    # what the NLP's torques (interpolated coefficient functions) missed of it. Each sample
    # is on the grade of its interval, as the NLP's points are (an interval never straddles
    # a joint: at one, each side has its own), unless it lies beyond the interval's nodes.
    m = col.dense_per_interval
    fine_t = dense_times(node_times, m)
    interval, _, points = col.check_grid
    xs, us = col.on_check_grid(states, h)
    cond = tr.conditions
    grade = gamma
    if cond.has_grades:
        # A sample where the interval's polynomial runs past its nodes' p by more than a
        # wiggle (a crawl after a joint: Hermite-Simpson's cubic ran 3.6 % of an interval
        # back, Radau-3's 0.24 %) is where p is: past a joint, on the other segment's grade.
        segment = tr.interval_segment[interval]
        p_nodes = tr.model.p_nodes
        slack = 0.01 * np.diff(p_nodes)[interval]
        outside = (xs[0] < p_nodes[interval] - slack) | (xs[0] > p_nodes[interval + 1] + slack)
        segment = np.where(outside, cond.segment_at(xs[0]), segment)
        own = cond.grades[segment]
        grade = np.where(np.isnan(own), gamma, own)
    p_model = _jump_sides(xs[0], interval, tr.model.p_nodes, tr.model.jump_nodes)
    out = dynamics.evaluate(p_model, xs[1], us[0], grade, params, route_grades=False)
    model_error = float(max(np.max(np.abs(parts[key].ravel() - out[key][points])) for key in ("M1", "M2")))
    n = fine_t.size
    fine = {key: v[:n] for key, v in out.items()} | {"t": fine_t, "p": xs[0, :n], "dp": xs[1, :n],
                                                     "ddp": us[0, :n]}
    fine_p, fine_dp = fine["p"], fine["dp"]
    # Each limit as smooth series (a signed quantity each, as ``util.peaks.peak_rows`` reads
    # them: sign and mask, no copies) and its bound: the excess is the series' largest peak
    # over the bound, the peaks refined between the samples (util.peaks).
    limited = {}
    if "torque_limit" in values:
        limited["torque"] = (signed_rows(fine, "M1", "M2"), values["torque_limit"])
    if "wheel_speed_limit" in values:
        limited["wheel_speed"] = (signed_rows(fine, "dalpha1", "dalpha2"), values["wheel_speed_limit"])
    if "friction" in values:  # each drive wheel on the ground
        limited["friction"] = ([(fine["mu" + i], 1.0, fine["N" + i]) for i in "12"], values["friction"])
    if "lift_off" in values:  # the least load under the margin: -N over -margin
        limited["lift_off"] = ([(fine[k], -1.0, None) for k in ("N1", "N2", "N3")], -values["lift_off"])
    if cond.has_speed_limits:  # H's speed on the segments with a limit of their own
        limit = cond.speed_limits[cond.segment_at(fine_p)]
        v_H = fine_dp * np.linalg.norm(dynamics.tracking.path.sample(fine_p)["dP"], axis=1)
        limited["speed"] = ([(np.where(np.isfinite(limit), v_H - limit, -np.inf), 1.0, None)], 0.0)
    battery_energy = smoothed_energy = float("nan")
    weights = _simpson(m) * h[:, None]
    # The optimiser's int M^2 against the full model's on the dense grid, where it is minimised.
    effort = (float(parts["effort"].item()), float(np.sum(weights * np.reshape(
        fine["M1"] ** 2 + fine["M2"] ** 2, (h.size, -1))))) if effort_in_objective(tr.objective, tr.limits) \
        else (math.nan, math.nan)
    held = None
    if wait_start or wait_end:  # holding at rest at either end
        held = dynamics.holding(tr.model.p_nodes[[0, -1]], gamma, params)
        effort = (effort[0], effort[1] + wait_start * (held["M1"][0] ** 2 + held["M2"][0] ** 2)
                  + wait_end * (held["M1"][1] ** 2 + held["M2"][1] ** 2))
    drive = values.get("drive_params")
    if drive is not None:
        # The drive's exact model (no smoothing) between the nodes, and its battery energy.
        e = electrical(drive, fine_t, fine["dalpha1"], fine["dalpha2"], fine["ddalpha1"], fine["ddalpha2"],
                       fine["M1"], fine["M2"])
        limited["current"] = (signed_rows(e, "I1", "I2"), drive.current_peak)
        limited["voltage"] = (signed_rows(e, "V1", "V2"), drive.voltage)
        # The optimiser's smoothed drive model on the same samples: tells a miss of its
        # smoothing from one of its quadrature (``judge``).
        smooth = battery_power_at(drive, *(fine[k] for k in ("dalpha1", "dalpha2", "ddalpha1", "ddalpha2")),
                                  fine["M1"], fine["M2"], values["drive_eps"])
        battery_energy, smoothed_energy = (float(np.sum(weights * np.reshape(P, (h.size, -1))))
                                           for P in (e["P_battery"], smooth))
        if held is not None:
            zero = np.zeros(2)
            rest = electrical(drive, zero, zero, zero, zero, zero, held["M1"], held["M2"])
            held_energy = wait_start * rest["P_battery"][0] + wait_end * rest["P_battery"][1]
            battery_energy, smoothed_energy = battery_energy + held_energy, smoothed_energy + held_energy
    overshoot = Overshoot(**_excesses(limited, m))
    slowest = np.nanmin(cond.speed_limits) if cond.has_speed_limits else math.inf
    # The optimiser's own battery energy is judged where it is what it minimised; elsewhere
    # it steers nothing, and the result reports the exact model's.
    seen = float(parts["battery"].item()) if battery_in_objective(tr.objective, tr.limits) else math.nan
    verdict = judge(fine, m, values, overshoot, model_error, (seen, battery_energy, smoothed_energy), slowest,
                    tr.scheme.family, effort)
    objective = float(parts["f"].item())
    message = (f"{tr.objective.name}: objective {objective:.6g}, T = {T:.4g} s, "
               f"{iterations} iterations, {solve_time * 1e3:.0f} ms")
    return OptimalProfile(success=True, status=status, message=message, objective=objective, duration=T,
                          histories=LazyColumns(lambda: sampler(grid())), overshoot=overshoot,
                          effort=float(parts["effort"].item()),
                          model_error=model_error, p_nodes=tr.model.p_nodes, node_times=node_times,
                          dwell=(wait_start, wait_end), _sampler=sampler, drive=drive,
                          battery_energy=battery_energy, battery_energy_smoothed=smoothed_energy,
                          drive_eps=values.get("drive_eps", math.nan), verdict=verdict, dense=fine,
                          dense_per_interval=m,
                          **_header(tr, values, iterations, solve_time, start))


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
# The box limits; friction and lift-off are judged as assumptions on the dense grid.
_OVERSHOOTS = (("torque", "torque_limit", "N m", "|M_i|"),
               ("wheel_speed", "wheel_speed_limit", "rad/s", "|dalpha_i|"))


def judge(fine: dict, per_interval: int, values: dict, overshoot: Overshoot, model_error: float,
          battery: tuple[float, float, float] = (math.nan,) * 3, speed_limit: float = math.inf,
          family: str = "trapezoidal", effort: tuple[float, float] = (math.nan,) * 2) -> Verdict:
    """The verdict of a solved profile (``model.validity``): the model's
    assumptions on the dense grid (``per_interval`` samples an interval), the limits
    between the nodes, the model error,
    and with a drive the optimiser's battery energy against the exact model's
    (``battery``: the optimiser's, the exact model's and the smoothed model's on the
    dense grid, J; ``family`` the scheme's); ``speed_limit`` (m/s) the slowest of a
    route's segment speed limits, the scale of their tolerance."""
    findings = assumption_findings(fine, values.get("friction"), values.get("lift_off", 0.0),
                                   per_interval=per_interval)
    for field, name, unit, what in _OVERSHOOTS:
        excess = getattr(overshoot, field)
        if name in values and excess > BETWEEN_NODES_TOL * values[name]:
            findings.append(Finding("limit between nodes", f"{what} exceeds {name} = {values[name]:g} {unit} "
                                    f"by {excess:.3g} {unit} between the collocation nodes (refine the grid: "
                                    "more intervals, or another scheme)", excess, values[name]))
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
    if np.isfinite(seen) and np.isfinite(exact) and abs(seen - exact) > EFFORT_TOL * max(abs(exact), 1e-6):
        miss = abs(seen - exact) / abs(exact)
        findings.append(Finding("model error", f"the optimiser's int M^2 dt {seen:.4g} N^2 m^2 s misses the "
                                f"full model's on the dense grid ({exact:.4g}) by {miss:.2%}: its quadrature "
                                "does not resolve the torques (more intervals, or another scheme)",
                                seen, exact))
    peak = max(float(np.max(np.abs(fine["M1"]))), float(np.max(np.abs(fine["M2"]))), 1e-9)
    if model_error > MODEL_ERROR_TOL * peak:
        findings.append(Finding("model error", f"the optimiser's torques miss the full model by "
                                f"{model_error:.3g} N m", model_error, MODEL_ERROR_TOL * peak))
    return Verdict(tuple(findings), ("lift-off", "friction", "limits between nodes", "model error"))


def _battery_miss(seen: float, exact: float) -> bool:
    """The optimiser's battery energy ``seen`` misses the exact model's by more than ``BATTERY_TOL``."""
    return bool(np.isfinite(seen) and np.isfinite(exact)
                and abs(seen - exact) > BATTERY_TOL * max(abs(exact), 1.0))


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


def _jump_sides(p: np.ndarray, interval: np.ndarray, p_nodes: np.ndarray, jump_nodes) -> np.ndarray:
    """``p`` of the check's samples (of ``interval``) as the full model takes them where the
    curvature jumps at a node: a sample at the node, or past it by a wiggle (1 % of its
    interval), is taken there from its own interval's side, as the NLP takes the node (the
    path takes a joint's own ``p`` as the segment after it). Elsewhere ``p`` itself."""
    if not len(jump_nodes):
        return p
    p, slack = p.copy(), 0.01 * np.diff(p_nodes)[interval]
    for j in jump_nodes:
        at = p_nodes[j]
        closing = (interval == j - 1) & (p >= at) & (p <= at + slack)
        p[closing] = np.nextafter(at, -np.inf)
        opening = (interval == j) & (p < at) & (p >= at - slack)
        p[opening] = at
    return p


def signed_series(h: dict, *keys) -> list[np.ndarray]:
    """``h[k]`` and ``-h[k]`` of each key: the smooth series of ``|h[k]|`` where it is large."""
    return [sign * h[k] for k in keys for sign in (1.0, -1.0)]


def signed_rows(h: dict, *keys) -> list[tuple[np.ndarray, float, None]]:
    """``signed_series`` as rows of ``util.peaks.peak_rows``: each array read twice, not copied."""
    return [(h[k], sign, None) for k in keys for sign in (1.0, -1.0)]


def _excesses(limited: dict, per_interval: int) -> dict[str, float]:
    """``{name: max(0, peak of its series - bound)}`` for ``limited`` ``{name: (rows, bound)}``
    (``util.peaks.peak_rows``), the peaks of every series in one pass."""
    if not limited:
        return {}
    highest = peak_rows([row for rows, _ in limited.values() for row in rows], per_interval)[0]
    found, k = {}, 0
    for name, (series, bound) in limited.items():
        found[name] = max(0.0, float(np.max(highest[k:k + len(series)])) - bound)
        k += len(series)
    return found

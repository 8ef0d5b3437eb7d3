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
from ..model.validity import traction_rows
from ..util.peaks import peak_rows
from ..util.quadrature import simpson_weights
from .conditions import ROUTE_ONLY_FRICTION
from .histories import motion_histories
from .judge import judge
from .path_dynamics import MODEL_INPUTS, PathDynamics
from .result import LazyColumns, OptimalProfile, Overshoot
from .spec import battery_in_objective, effort_in_objective
from .transcription import Transcription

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
    """The limits, weight and duration of a solve as the result reports them (no friction
    where only a route's segments set one: ``ROUTE_ONLY_FRICTION`` is none)."""
    return {k: v for k, v in values.items() if k not in _NOT_LIMITS
            and not (k == "friction" and v >= ROUTE_ONLY_FRICTION)}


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
    cond = tr.conditions
    frictions = cond.friction_limits(cond.segment_at(xs[0]), values.get("friction")) \
        if cond.has_frictions else values.get("friction")
    worst = [(ratio, f"{text} at t = {t[k]:.4g} s, p = {xs[0, k]:.4g}")
             for ratio, text, k in _iterate_limits(out, values, t, frictions)]
    found = ("IPOPT found no motion within the limits (locally infeasible)"
             if status == "Infeasible_Problem_Detected" else "the solver did not converge")
    if tr.objective.fixed_duration:  # the duration asked (the last iterate need not meet it)
        found += (f" (T = {values['duration']:.4g} s, fixed: it may be below the least time; "
                  "min-time finds that)")
    else:
        found += f" (T = {h.sum():.4g} s at the last iterate)"
    if not worst:
        return found
    worst.sort(key=lambda w: -w[0])
    binding = [w for ratio, w in worst if ratio >= BINDING] or [worst[0][1]]
    return f"{found}; at the last iterate: " + "; ".join(binding)


def _iterate_limits(out: dict, values: dict, t, frictions=None) -> list[tuple[float, str, int]]:
    """Each limit of ``values`` at the samples of ``out``: (its worst use relative to the
    limit, what and how much, the sample), the drive's current and voltage with a drive, the
    least normal load with a lift-off margin (1 at the margin, more below it: a caster that
    lifts was named as the friction it used, 0.81 of its limit); ``frictions`` the friction
    limit, one or per sample (NaN: none there)."""
    found = []

    def use(what, unit, value, limit):
        limit = np.broadcast_to(np.asarray(limit, dtype=float), value.shape)
        with np.errstate(invalid="ignore"):
            ratio = np.where(np.isfinite(limit), value / limit, -np.inf)
        k = int(np.argmax(ratio))
        if np.isfinite(ratio[k]):
            found.append((ratio[k], f"{what} {value[k]:.4g}{unit} (limit {limit[k]:g}{unit})", k))

    for name, keys, unit, what in (("torque_limit", ("M1", "M2"), " N m", "torque"),
                                   ("wheel_speed_limit", ("dalpha1", "dalpha2"), " rad/s", "wheel speed")):
        if name in values:
            use(what, unit, np.maximum(np.abs(out[keys[0]]), np.abs(out[keys[1]])), values[name])
    if frictions is not None and "mu1" in out:
        use("friction needed", "", np.maximum(out["mu1"], out["mu2"]), frictions)
    margin = values.get("lift_off")
    if margin is not None and "N3" in out:  # the least load, 1 at the margin, above it below
        loads = np.stack([out["N1"], out["N2"], out["N3"]])
        j, k = np.unravel_index(int(np.argmin(loads)), loads.shape)
        found.append((1.0 + (margin - loads[j, k]) / max(margin, 1.0),
                      f"normal load N{j + 1} {loads[j, k]:.4g} N (limit >= {margin:g} N)", int(k)))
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
    floor = 1e-9 * parts["T"].item()
    wait_start, wait_end = (w if w > floor else 0.0 for w in parts["dwell"].ravel().tolist())
    moving = float(h.sum())
    T = wait_start + moving + wait_end
    node_times = np.empty(h.size + 1)
    node_times[0] = 0.0
    np.cumsum(h, out=node_times[1:])
    if wait_start:
        node_times += wait_start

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
    # The grid's states and controls in the first rows of the model's inputs (path_dynamics).
    block = np.empty((len(MODEL_INPUTS), interval.size))
    xs, us = col.on_check_grid(states, h, out=block[:3])
    cond = tr.conditions
    grade, segment = gamma, None
    if cond.has_grades or cond.has_frictions:
        # A sample where the interval's polynomial runs past its nodes' p by more than a
        # wiggle (a crawl after a joint: Hermite-Simpson's cubic ran 3.6 % of an interval
        # back, Radau-3's 0.24 %) is where p is: past a joint, on the other segment.
        segment = tr.interval_segment[interval]
        p_nodes = tr.model.p_nodes
        slack = 0.01 * np.diff(p_nodes)[interval]
        outside = (xs[0] < p_nodes[interval] - slack) | (xs[0] > p_nodes[interval + 1] + slack)
        segment = np.where(outside, cond.segment_at(xs[0]), segment)
    if cond.has_grades:
        own = cond.grades[segment]
        grade = np.where(np.isnan(own), gamma, own)
    p_model = _jump_sides(xs[0], interval, tr.model.p_nodes, tr.model.jump_nodes)
    out = dynamics.evaluate(p_model, xs[1], us[0], grade, params, route_grades=False, block=block)
    model_error = max(float(np.max(np.abs(parts[key].ravel() - out[key][points]))) for key in ("M1", "M2"))
    n = fine_t.size
    fine = (out if n == p_model.size else {key: v[:n] for key, v in out.items()}) | \
        {"t": fine_t, "p": xs[0, :n], "dp": xs[1, :n], "ddp": us[0, :n]}
    fine_p, fine_dp = fine["p"], fine["dp"]
    # Each limit as smooth series (a signed quantity each, as ``util.peaks.peak_rows`` reads
    # them: sign and mask, no copies) and its bound: the excess is the series' largest peak
    # over the bound, the peaks refined between the samples (util.peaks).
    limited = {}
    if "torque_limit" in values:
        limited["torque"] = (signed_rows(fine, "M1", "M2"), values["torque_limit"])
    if "wheel_speed_limit" in values:
        limited["wheel_speed"] = (signed_rows(fine, "dalpha1", "dalpha2"), values["wheel_speed_limit"])
    # The friction limit: the solve's, or per sample where a route's segments set their own (NaN: none).
    frictions = cond.friction_limits(segment[:n], values.get("friction")) if cond.has_frictions else None
    if frictions is not None:  # each loaded drive wheel: what it needs over the limit where it is
        need = [np.where((fine["N" + i] > 0) & np.isfinite(frictions), fine["mu" + i] - frictions, -np.inf)
                for i in "12"]
        limited["friction"] = ([(x, 1.0, None) for x in need], 0.0)
    elif "friction" in values:  # each drive wheel on the ground
        limited["friction"] = ([(fine["mu" + i], 1.0, fine["N" + i]) for i in "12"], values["friction"])
    if "lift_off" in values:  # the least load under the margin: -N over -margin
        limited["lift_off"] = ([(fine[k], -1.0, None) for k in ("N1", "N2", "N3")], -values["lift_off"])
    if cond.has_speed_limits:  # H's speed on the segments with a limit of their own
        limit = cond.speed_limits[cond.segment_at(fine_p)]
        v_H = fine_dp * dynamics.tracking.path.parameter_speed(fine_p)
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
    # The peaks of every series in one pass (util.peaks): the limits' (their excesses over
    # the bounds) and the traction's (judge). The torques' scale the model error's tolerance:
    # refined where they are limited, else judge's largest sample (4e-5 apart at most).
    groups = {name: rows for name, (rows, _) in limited.items()} | {"traction": traction_rows(fine)[2]}
    highest = _peaks_of(groups, m)
    overshoot = Overshoot(**{name: max(0.0, float(np.max(highest[name][0])) - bound)
                             for name, (_, bound) in limited.items()})
    peaks = {"traction": highest["traction"]}
    if "torque" in highest:
        peaks["torque"] = float(np.max(highest["torque"][0]))
    slowest = np.nanmin(cond.speed_limits) if cond.has_speed_limits else math.inf
    # The optimiser's own battery energy is judged where it is what it minimised; elsewhere
    # it steers nothing, and the result reports the exact model's.
    seen = float(parts["battery"].item()) if battery_in_objective(tr.objective, tr.limits) else math.nan
    verdict = judge(fine, m, values, overshoot, model_error, (seen, battery_energy, smoothed_energy), slowest,
                    tr.scheme.family, effort, frictions, peaks, (tr.model.p_nodes[0], tr.model.p_nodes[-1]))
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


def _peaks_of(groups: dict[str, list], per_interval: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``{name: (peaks, samples)}`` of each group of rows of ``util.peaks.peak_rows``, every
    series in one pass."""
    highest, index = peak_rows([row for rows in groups.values() for row in rows], per_interval)
    found, k = {}, 0
    for name, rows in groups.items():
        found[name] = (highest[k:k + len(rows)], index[k:k + len(rows)])
        k += len(rows)
    return found

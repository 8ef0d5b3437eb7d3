"""The robot at rest at its path's ends: what every motion needs there, refused before any solve.

A profile starts and ends at rest (where the route sets no end speed of its
own). Between the ends nothing is forced: a motion may carry its speed through
a stretch where holding the robot still would need more torque or grip than
the limits give, so only the ends can refuse a problem up front.

At rest (``dp = 0``) every load is affine in the path acceleration ``ddp`` (the
velocity terms vanish): the torques, the normal loads, the ground forces. At
the start the motion sets off (``ddp >= 0``), at the end it stops
(``ddp <= 0``). A limit refuses the problem only where no acceleration of that
sign meets it at an end, together with the others asked: each limit holds on
an interval of ``ddp`` whose ends are the roots of polynomials in ``ddp`` (the
friction's of degree 4), and the limits are tried at every root, between them
and beyond. The loads are the full model's (``PathDynamics.evaluate``) at four
accelerations; loads that are not affine there refuse nothing.

The drive is taken as the torque it gives at rest (``drive.envelope``'s holding
current and voltage); its rotor's inertia is left out there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..drive.envelope import holding_message
from .path_dynamics import PathDynamics

__all__ = ["RestLoads", "end_refusal"]

_AT = np.array([-1.0, 0.0, 1.0, 2.0])  # ddp (per s^2) the loads are evaluated at
_AFFINE_TOL = 1e-7  # relative: a load this far from its line through the others is not affine
_LIMIT_TOL = 1e-9  # relative: a limit met this closely is met


@dataclass(frozen=True)
class _End:
    """One end at rest: its place, the sign of the acceleration allowed there, its name."""

    p: float
    sign: float
    where: str


class RestLoads:
    """The full model at rest at the path's ends that are at rest, at the accelerations
    ``_AT``, kept for the last slope and design asked (a sweep re-solves one of them)."""

    def __init__(self, dynamics: PathDynamics):
        self.dynamics = dynamics
        cond = dynamics.conditions
        start = _End(0.0, 1.0, "the start of the path (p = 0)")
        end = _End(dynamics.p_end, -1.0, f"the end of the path (p = {dynamics.p_end:.4g})")
        self.ends = [e for e, speed in ((start, cond.start_speed), (end, cond.end_speed)) if speed == 0.0]
        self._last: tuple | None = None
        self.last_refusal: tuple | None = None  # (what was asked, end_refusal's answer)

    def __call__(self, gamma: float, params: np.ndarray) -> list[dict[str, np.ndarray]]:
        """Per end: ``PathDynamics.evaluate`` at rest at ``ddp = _AT``, on ``gamma`` (rad)."""
        key = (float(gamma), np.asarray(params, dtype=float).tobytes())
        if self._last is None or self._last[0] != key:
            p = np.repeat([end.p for end in self.ends], _AT.size)
            ddp = np.tile(_AT, len(self.ends))
            out = self.dynamics.evaluate(p, 0.0 * p, ddp, gamma, params) if self.ends else {}
            self._last = (key, [{k: v[i * _AT.size:(i + 1) * _AT.size] for k, v in out.items()}
                                for i in range(len(self.ends))])
        return self._last[1]


def end_refusal(rest: RestLoads, values: dict,
                checked: tuple[str, ...] = ("torque_limit", "drive_params")) -> tuple[str, str] | None:
    """``(status, message)`` where at an end at rest no acceleration of the allowed sign meets
    the limits of ``values`` among ``checked`` (``torque_limit``, ``drive_params``,
    ``friction``, ``lift_off``) together, on its ``gamma`` for its ``params``, or where an end
    with a speed of its own (a route's ``start_speed``, ``end_speed``) turns the wheels faster
    than ``wheel_speed_limit`` (when checked); else None."""
    names = [name for name in checked if name in values]
    if not names:
        return None
    # The same slope, design and limits (a re-solve, a sweep's other parameter): the same answer.
    key = (float(values["gamma"]), np.asarray(values["params"], dtype=float).tobytes(),
           tuple((n, values[n].vector().tobytes() if n == "drive_params" else values[n]) for n in names))
    if rest.last_refusal is None or rest.last_refusal[0] != key:
        found = _moving_end_refusal(rest.dynamics, values) if "wheel_speed_limit" in names else None
        rest.last_refusal = (key, found or _refusal(rest, rest(values["gamma"], values["params"]), values,
                                                    [n for n in names if n != "wheel_speed_limit"]))
    return rest.last_refusal[1]


def _moving_end_refusal(dynamics: PathDynamics, values: dict) -> tuple[str, str] | None:
    """An end whose own speed of H needs the wheels faster than the limit (at any acceleration:
    a wheel's speed is that of the path there times ``D_i(p)``)."""
    cond, limit = dynamics.conditions, values["wheel_speed_limit"]
    ends = ((0.0, cond.start_speed, "start_speed"), (dynamics.p_end, cond.end_speed, "end_speed"))
    for p, speed, name in ends:
        if speed <= 0.0:
            continue
        dp = speed / float(dynamics.tracking.path.parameter_speed([p])[0])
        out = dynamics.evaluate([p], [dp], [0.0], values["gamma"], values["params"])
        need = max(abs(float(out["dalpha1"][0])), abs(float(out["dalpha2"][0])))
        if need > limit * (1 + _LIMIT_TOL):
            return ("infeasible_wheel_speed", f"the route's {name} {speed:g} m/s of H needs a wheel speed of "
                    f"{need:.4g} rad/s at p = {p:.4g}, above the wheel-speed limit {limit:g} rad/s")
    return None


def _refusal(rest: RestLoads, out: list[dict], values: dict, names: list[str]) -> tuple[str, str] | None:
    cond = rest.dynamics.conditions
    for end, loads in zip(rest.ends, out, strict=True):
        lines = {k: _line(loads[k]) for k in _USED if k in loads}
        if any(line is None for line in lines.values()):
            continue  # not affine: nothing refused
        # The friction there: its segment's own where it sets one, else the solve's (NaN: none).
        mu = cond.friction_limits(cond.segment_at([end.p]), values.get("friction"))[0]
        here = values | {"friction": mu}
        limits = [limit for name in names if not (name == "friction" and np.isnan(mu))
                  for limit in _limits(name, here, lines, end.where)]
        if all(limit.holds(np.zeros(1))[0] for limit in limits):
            continue  # held at rest: the common case, no roots needed
        trial = _trial_points(np.concatenate([limit.roots() for limit in limits]), end.sign)
        held = np.array([limit.holds(trial) for limit in limits])
        if np.any(np.all(held, axis=0)):
            continue
        alone = [limit for limit, row in zip(limits, held, strict=True) if not np.any(row)]
        if alone:
            return alone[0].status, alone[0].message()
        what = " and ".join(dict.fromkeys(limit.what for limit in limits))
        return limits[0].status, (f"no acceleration from rest at {end.where} meets the {what} at once: "
                                  f"each alone is met, not together")
    return None


_USED = ("M1", "M2", "N1", "N2", "N3", "F_long1", "F_long2", "lam_perp", "lam1", "lam2")


@dataclass(frozen=True)
class _Limit:
    """One limit at one end: where it holds (``holds(ddp) -> bool array``), the roots of
    its edges (``roots()``), and how it refuses (``message()``); the last two when asked."""

    what: str
    status: str
    message: object
    roots: object
    holds: object


# Polynomials in ddp as coefficient arrays, the constant first.
def _line(values: np.ndarray) -> np.ndarray | None:
    """The load at ``_AT`` (-1, 0, 1, 2) as ``[value at 0, slope]``, None where it is not affine."""
    v = np.asarray(values, dtype=float)
    line = np.array([v[1], 0.5 * (v[2] - v[0])])
    scale = _AFFINE_TOL * (float(np.max(np.abs(v))) + 1.0)
    if not (np.all(np.isfinite(v)) and abs(v[0] - line[0] + line[1]) <= scale
            and abs(v[3] - line[0] - 2 * line[1]) <= scale):
        return None
    return line


def _at(c: np.ndarray, x) -> np.ndarray:
    return np.polyval(c[::-1], x)


def _times(*factors: np.ndarray) -> np.ndarray:
    product = np.ones(1)
    for c in factors:
        product = np.convolve(product, c)
    return product


def _real_roots(c: np.ndarray) -> np.ndarray:
    """The real roots of ``c`` (its negligible leading coefficients dropped)."""
    c = np.trim_zeros(np.where(np.abs(c) > 1e-14 * (np.max(np.abs(c)) + 1e-300), c, 0.0), "b")
    if c.size < 2:
        return np.zeros(0)
    if c.size == 2:  # a line: no eigenvalues needed
        return np.array([-c[0] / c[1]])
    roots = np.roots(c[::-1])
    return np.real(roots[np.abs(np.imag(roots)) <= 1e-9 * (np.abs(roots) + 1.0)])


def _limits(name: str, values: dict, lines: dict, where: str) -> list[_Limit]:
    at_rest = {k: float(c[0]) for k, c in lines.items()}
    if name in ("torque_limit", "drive_params"):
        need = max(abs(at_rest["M1"]), abs(at_rest["M2"]))
        if name == "torque_limit":
            bound = values["torque_limit"]

            def message():
                return (f"torque limit {bound:g} N m is below the {need:.4g} N m needed to hold the robot at "
                        f"rest at {where} (gravity and rolling resistance), and no acceleration from "
                        "rest there lowers it")
            status, what = "infeasible_torque_limit", "torque limit"
        else:
            drive = values["drive_params"]
            bound = _holding_capacity(drive)

            def message():
                return holding_message(drive, need, "rest at " + where) or "the drive"
            status, what = "infeasible_drive", "drive"
        return [_abs_within(lines[k], bound, status, message, what) for k in ("M1", "M2")]
    if name == "lift_off":
        margin = values["lift_off"]
        return [_at_least(lines[k], margin, "infeasible_lift_off",
                          lambda k=k: f"lift-off margin {margin:g} N is above the {at_rest[k]:.4g} N "
                          f"{'the caster' if k == 'N3' else 'a wheel'} carries at rest at {where}, and no "
                          "acceleration from rest there raises it", "lift-off margin")
                for k in ("N1", "N2", "N3")]
    if name == "friction":
        mu, load = values["friction"], lines["N1"] + lines["N2"]
        per_wheel = "F_long1" in lines

        def message():
            total = at_rest["N1"] + at_rest["N2"]
            need = max(np.hypot(at_rest[f"F_long{i}"], at_rest[f"N{i}"] * at_rest["lam_perp"] / total)
                       / at_rest[f"N{i}"] for i in (1, 2)) if per_wheel else \
                np.hypot(at_rest["lam1"], at_rest["lam2"]) / total
            return (f"friction {mu:g} is below the {need:.4g} needed to hold the robot at rest at {where} "
                    "(the wheels slide), and no acceleration from rest there lowers it")
        if per_wheel:  # per wheel, as the NLP has it (model.loads.traction)
            # |F_i| <= mu N_i, F_i = (F_long_i, N_i lam_perp / load): times the load, with both positive.
            return [_grip(_times(lines[f"F_long{i}"], load), _times(lines[f"N{i}"], lines["lam_perp"]),
                          _times(lines[f"N{i}"], load), mu, message, (lines[f"N{i}"], load)) for i in (1, 2)]
        return [_grip(lines["lam1"], lines["lam2"], load, mu, message, (load,))]
    return []


def _holding_capacity(drive) -> float:
    """The largest wheel torque ``drive`` holds at rest (``holding_message``'s current and voltage)."""
    current = min(drive.current_peak, drive.voltage / drive.resistance)
    return current * drive.gear_ratio * drive.efficiency * drive.torque_constant


def _abs_within(line: np.ndarray, bound: float, status: str, message, what: str) -> _Limit:
    """``|line(ddp)| <= bound``."""
    b, a = line
    roots = np.array([(bound - b) / a, (-bound - b) / a]) if a != 0 else np.zeros(0)
    top = bound * (1 + _LIMIT_TOL)
    return _Limit(what, status, message, lambda: roots, lambda x: np.abs(b + a * x) <= top)


def _at_least(line: np.ndarray, bound: float, status: str, message, what: str) -> _Limit:
    """``line(ddp) >= bound``."""
    b, a = line
    roots = np.array([(bound - b) / a]) if a != 0 else np.zeros(0)
    slack = _LIMIT_TOL * (abs(bound) + 1.0)
    return _Limit(what, status, message, lambda: roots, lambda x: b + a * x >= bound - slack)


def _grip(along: np.ndarray, across: np.ndarray, load: np.ndarray, mu: float, message,
          positive: tuple[np.ndarray, ...]) -> _Limit:
    """``hypot(along, across) <= mu load`` with every ``positive`` > 0 (polynomials in ``ddp``)."""
    def roots():
        terms = (mu**2 * _times(load, load), -_times(along, along), -_times(across, across))
        size = max(t.size for t in terms)
        edge = sum(np.pad(t, (0, size - t.size)) for t in terms)
        return np.concatenate([_real_roots(c) for c in (edge, *positive)])

    def holds(x):
        loaded = np.all([_at(q, x) > 0 for q in positive], axis=0)
        return loaded & (np.hypot(_at(along, x), _at(across, x)) <= mu * _at(load, x) * (1 + _LIMIT_TOL))

    return _Limit("friction", "infeasible_friction", message, roots, holds)


def _trial_points(roots: np.ndarray, sign: float) -> np.ndarray:
    """Accelerations of the allowed ``sign`` at which to try the limits: 0, every root of that
    sign, the middles between them and one beyond (each limit's set is a union of intervals
    between roots: wherever the limits hold together, they do at one of these)."""
    ahead = np.sort(np.unique(np.r_[0.0, sign * roots[np.isfinite(roots) & (sign * roots > 0)]]))
    middles = (ahead[1:] + ahead[:-1]) / 2
    beyond = ahead[-1] * 2 + 1.0
    return sign * np.r_[ahead, middles, beyond]

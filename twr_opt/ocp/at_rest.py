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
from numpy.polynomial import Polynomial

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


def end_refusal(rest: RestLoads, out: list[dict], values: dict,
                checked: tuple[str, ...] = ("torque_limit", "drive_params")) -> tuple[str, str] | None:
    """``(status, message)`` where at an end at rest no acceleration of the allowed sign meets
    the limits of ``values`` among ``checked`` (``torque_limit``, ``drive_params``,
    ``friction``, ``lift_off``) together; else None. ``out``: ``rest``'s loads."""
    for end, loads in zip(rest.ends, out, strict=True):
        lines = {k: _line(v) for k, v in loads.items()}
        if any(line is None for k, line in lines.items() if k in _USED):
            continue  # not affine: nothing refused
        limits = [limit for name in checked if name in values
                  for limit in _limits(name, values, lines, end.where)]
        if not limits:
            continue
        roots = np.concatenate([limit.roots for limit in limits])
        trial = _trial_points(roots, end.sign)
        if any(np.all([limit.holds(trial) for limit in limits], axis=0)):
            continue
        alone = [limit for limit in limits if not np.any(limit.holds(trial))]
        if alone:
            return alone[0].status, alone[0].message
        names = " and ".join(dict.fromkeys(limit.what for limit in limits))
        return limits[0].status, (f"no acceleration from rest at {end.where} meets the {names} at once: "
                                  f"each alone is met, not together")
    return None


_USED = ("M1", "M2", "N1", "N2", "N3", "F_long1", "F_long2", "lam_perp", "lam1", "lam2")


@dataclass(frozen=True)
class _Limit:
    """One limit at one end: where it holds (``holds(ddp) -> bool array``), the roots of
    its edges, and how it refuses."""

    what: str
    status: str
    message: str
    roots: np.ndarray
    holds: object


def _line(values: np.ndarray) -> Polynomial | None:
    """The load at ``_AT`` as a polynomial of degree 1 in ``ddp``, None where it is not one."""
    values = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(values)):
        return None
    line = Polynomial.fit(_AT, values, 1).convert()
    scale = float(np.max(np.abs(values))) + 1.0
    return line if np.max(np.abs(line(_AT) - values)) <= _AFFINE_TOL * scale else None


def _limits(name: str, values: dict, lines: dict, where: str) -> list[_Limit]:
    if name in ("torque_limit", "drive_params"):
        need = max(abs(lines["M1"](0.0)), abs(lines["M2"](0.0)))
        if name == "torque_limit":
            bound, status = values["torque_limit"], "infeasible_torque_limit"
            message = (f"torque limit {bound:g} N m is below the {need:.4g} N m needed to hold the robot at "
                       f"rest at {where} (gravity and rolling resistance), and no acceleration from "
                       "rest there lowers it")
            what = "torque limit"
        else:
            drive = values["drive_params"]
            bound = _holding_capacity(drive)
            message = f"{holding_message(drive, need, 'rest at ' + where) or 'the drive'}"
            status, what = "infeasible_drive", "drive"
        return [_abs_within(lines[k], bound, status, message, what) for k in ("M1", "M2")]
    if name == "lift_off":
        margin = values["lift_off"]
        return [_at_least(lines[k], margin, "infeasible_lift_off",
                          f"lift-off margin {margin:g} N is above the {lines[k](0.0):.4g} N "
                          f"{'the caster' if k == 'N3' else 'a wheel'} carries at rest at {where}, and no "
                          "acceleration from rest there raises it", "lift-off margin")
                for k in ("N1", "N2", "N3")]
    if name == "friction":
        mu, load = values["friction"], lines["N1"](0.0) + lines["N2"](0.0)
        need = max(np.hypot(lines[f"F_long{i}"](0.0), lines[f"N{i}"](0.0) * lines["lam_perp"](0.0) / load)
                   / lines[f"N{i}"](0.0) for i in (1, 2)) if "F_long1" in lines else \
            np.hypot(lines["lam1"](0.0), lines["lam2"](0.0)) / load
        message = (f"friction {mu:g} is below the {need:.4g} needed to hold the robot at rest at {where} "
                   "(the wheels slide), and no acceleration from rest there lowers it")
        if "F_long1" in lines:  # per wheel, as the NLP has it (model.loads.traction)
            load = lines["N1"] + lines["N2"]
            # |F_i| <= mu N_i, F_i = (F_long_i, N_i lam_perp / load): times the load, with both positive.
            return [_grip(lines[f"F_long{i}"] * load, lines[f"N{i}"] * lines["lam_perp"],
                          lines[f"N{i}"] * load, mu, message, (lines[f"N{i}"], load)) for i in (1, 2)]
        load = lines["N1"] + lines["N2"]
        return [_grip(lines["lam1"], lines["lam2"], load, mu, message, (load,))]
    return []


def _holding_capacity(drive) -> float:
    """The largest wheel torque ``drive`` holds at rest (``holding_message``'s current and voltage)."""
    current = min(drive.current_peak, drive.voltage / drive.resistance)
    return current * drive.gear_ratio * drive.efficiency * drive.torque_constant


def _abs_within(line: Polynomial, bound: float, status: str, message: str, what: str) -> _Limit:
    """``|line(ddp)| <= bound``."""
    roots = np.concatenate([(line - bound).roots(), (line + bound).roots()]) if line.degree() else np.zeros(0)
    return _Limit(what, status, message, np.real(roots),
                  lambda x: np.abs(line(x)) <= bound * (1 + _LIMIT_TOL))


def _at_least(line: Polynomial, bound: float, status: str, message: str, what: str) -> _Limit:
    """``line(ddp) >= bound``."""
    roots = (line - bound).roots() if line.degree() else np.zeros(0)
    return _Limit(what, status, message, np.real(roots),
                  lambda x: line(x) >= bound - _LIMIT_TOL * (abs(bound) + 1.0))


def _grip(along: Polynomial, across: Polynomial, load: Polynomial, mu: float, message: str,
          positive: tuple[Polynomial, ...]) -> _Limit:
    """``hypot(along, across) <= mu load`` with every ``positive`` > 0 (polynomials in ``ddp``)."""
    edge = mu**2 * load**2 - along**2 - across**2
    roots = np.concatenate([q.roots() for q in (edge, *positive) if q.degree()] or [np.zeros(0)])
    real = np.real(roots[np.abs(np.imag(roots)) <= 1e-9 * (np.abs(roots) + 1.0)])

    def holds(x):
        loaded = np.all([q(x) > 0 for q in positive], axis=0)
        return loaded & (np.hypot(along(x), across(x)) <= mu * load(x) * (1 + _LIMIT_TOL))

    return _Limit("friction", "infeasible_friction", message, real, holds)


def _trial_points(roots: np.ndarray, sign: float) -> np.ndarray:
    """Accelerations of the allowed ``sign`` at which to try the limits: 0, every root of that
    sign, the middles between them and one beyond (each limit's set is a union of intervals
    between roots: wherever the limits hold together, they do at one of these)."""
    ahead = np.sort(np.unique(np.r_[0.0, sign * roots[np.isfinite(roots) & (sign * roots > 0)]]))
    middles = (ahead[1:] + ahead[:-1]) / 2
    beyond = ahead[-1] * 2 + 1.0
    return sign * np.r_[ahead, middles, beyond]

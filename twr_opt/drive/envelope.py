"""The drive's limits as CasADi expressions for the optimiser, the gearbox switch smoothed.

The exact model (``electrical.py``) switches the gearbox factor on the sign
of the wheel power ``s = M dalpha`` (W): ``1/(n eta)`` while the motor drives
(``s >= 0``), ``eta/n`` while the wheel drives it back. A switch has no
derivative, so here the factor is blended::

    g(s) = eta/n + (1/(n eta) - eta/n) * sigma(s/eps + BIAS),
    sigma(x) = (1 + tanh x)/2,

with ``eps`` (W) the width of the blend and ``BIAS = 4`` moving it onto the
braking side, so that at rest (``dalpha = 0``, where the torque is largest at
a take-off) the factor is the driving one to ``1 - sigma(4) = 3.4e-4`` of the
difference. As ``eps -> 0`` the exact factor is recovered at every ``s != 0``
(at ``s = 0`` to that 3.4e-4).

Bound on the effect. ``1 - sigma(x) <= exp(-2x)`` and ``sigma(-x) <= exp(-2x)``
give, per sample, ``|I_smooth - I| <= |M| (1/(n eta) - eta/n)/k_t * b`` with
``b = exp(-2 BIAS)`` where ``s >= 0`` and ``b = exp(-2 (delta/eps - BIAS))``
where ``s <= -delta`` (``switch_error_bound``; ``delta = 2 BIAS eps`` makes
both ``exp(-8) = 3.4e-4``); ``|V_smooth - V|`` is ``R`` times that. Inside
the band ``-delta < s < 0`` the factor lies between the two: a braking
sample is taken as partly driving, which overstates the gear torque ``|M g|``.
That is not conservative for the voltage: braking at speed (``M < 0 < dalpha``),
a larger braking torque lowers the current and with it ``V = R I + k_t w``,
so the smoothed voltage could hold its limit where the exact one (the braking
factor) did not: 12.05 V on a 12 V drive at 0.6 W of braking power with
``eps = 0.2`` W, on every grid. Hence the braking voltage ``V_brake`` (the
factor ``eta/n`` everywhere, no blend) is bound too: exact in the band, and
elsewhere slack (driving forward, ``V_brake < V``; reversing, ``|V_brake| <
|V|``) or equal to ``V`` (braking hard: the two constraints coincide, which
IPOPT tolerates; braking at the voltage limit is rare, at the current limit
common, so the current has no braking term: in the band the smoothed current
is the larger in magnitude unless the rotor's inertia torque outweighs the
wheel's, and the exact model's dense check catches that). Outside
the band the smoothed ``|I|, |V|`` limits hold the exact ones to that bound,
which the caller can take off the limits.

Battery power ``max(P, 0) + r min(P, 0) = r P + (1 - r) max(P, 0)`` uses
``max(P, 0) ~ (P + sqrt(P^2 + eps^2))/2``: above the exact value by at most
``eps/2`` per wheel, so the smoothed energy is an upper bound.

Use in a problem (``drive_p`` an ``opti.parameter(len(DRIVE_FIELDS))`` set to
``drive.vector()``, or the ``DriveParams`` itself)::

    e = envelope_terms(drive_p, dalpha1, dalpha2, ddalpha1, ddalpha2, M1, M2, eps)
    opti.subject_to(opti.bounded(-1, ca.vec(e["current"]), 1))
    opti.subject_to(opti.bounded(-1, ca.vec(e["voltage"]), 1))
    energy = col.integral(e["battery_power"])
    rms1 = col.integral(e["I1"] ** 2) <= drive_p[6] ** 2 * T     # current_continuous
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..util.in_place import InPlaceCall
from .params import DRIVE_FIELDS, DriveParams

__all__ = ["BIAS", "DEFAULT_EPS", "envelope_function", "wheel_terms", "envelope_terms", "battery_power_at",
           "switch_error_bound", "BoxLimits", "box_limits", "holding_message", "check_holding"]

BIAS = 4.0
DEFAULT_EPS = 1e-2  # W: against wheel powers of a few W to tens of W
_INDEX = {k: i for i, k in enumerate(DRIVE_FIELDS)}


def _blend(x):
    return 0.5 * (1 + ca.tanh(x))


@lru_cache(maxsize=1)
def envelope_function() -> ca.Function:
    """``drive_envelope(dalpha, ddalpha, M, drive, eps) -> (w, tau, I, V, P, P_battery, V_brake)``,
    one wheel.

    Scalars in (rad/s, rad/s^2, N m, W; ``drive`` the 9 numbers of
    ``DRIVE_FIELDS``), scalars out (rad/s, N m, A, V, W, W, V): the module
    docstring's smoothed model; ``P_battery`` is this wheel's share; ``V_brake``
    the voltage with the braking factor. Built
    once; ``.map(n)`` broadcasts ``drive`` and ``eps``.
    """
    dalpha, ddalpha, M, eps = (ca.SX.sym(k) for k in ("dalpha", "ddalpha", "M", "eps"))
    drive = ca.SX.sym("drive", len(DRIVE_FIELDS))
    n, eta, kt, R, J, r = (drive[_INDEX[k]] for k in ("gear_ratio", "efficiency", "torque_constant",
                                                       "resistance", "rotor_inertia", "regeneration"))
    lo, hi = eta / n, 1 / (n * eta)
    factor = lo + (hi - lo) * _blend(M * dalpha / eps + BIAS)
    w = n * dalpha
    tau = J * n * ddalpha + M * factor
    current = tau / kt
    voltage = R * current + kt * w
    P = voltage * current
    P_battery = r * P + (1 - r) * 0.5 * (P + ca.sqrt(P**2 + eps**2))
    voltage_brake = R * (J * n * ddalpha + M * lo) / kt + kt * w  # the exact model's while braking
    return ca.Function("drive_envelope", [dalpha, ddalpha, M, drive, eps],
                       [w, tau, current, voltage, P, P_battery, voltage_brake],
                       ["dalpha", "ddalpha", "M", "drive", "eps"],
                       ["w", "tau", "I", "V", "P", "P_battery", "V_brake"])


def _drive_vector(drive):
    if isinstance(drive, DriveParams):
        return ca.DM(drive.vector())
    if isinstance(drive, np.ndarray):
        drive = ca.DM(drive)
    if drive.numel() != len(DRIVE_FIELDS):
        raise ValueError(f"drive must be a DriveParams or {len(DRIVE_FIELDS)} numbers "
                         f"({', '.join(DRIVE_FIELDS)}), got {drive.numel()}")
    return ca.reshape(drive, len(DRIVE_FIELDS), 1)


def _row(x):
    if isinstance(x, (int, float, np.ndarray, list, tuple)):
        x = ca.DM(np.atleast_1d(np.asarray(x, dtype=float)))
    return ca.reshape(x, 1, x.numel())


def wheel_terms(drive, dalpha, ddalpha, M, eps=DEFAULT_EPS) -> dict:
    """One wheel's smoothed ``w, tau, I, V, P, P_battery``, each of shape (1, n).

    Parameters
    ----------
    drive : DriveParams or casadi (9,) vector
        Numbers, or parameters in ``DRIVE_FIELDS`` order.
    dalpha, ddalpha, M : casadi or array_like, n elements
        Wheel rate (rad/s), acceleration (rad/s^2), torque at the wheel (N m);
        any shape, read column-major (``ca.vec``) into a row.
    eps : float or casadi scalar
        Width of the smoothing (W), > 0.
    """
    if isinstance(eps, (int, float)) and not eps > 0:
        raise ValueError(f"eps must be > 0 (W), got {eps!r}")
    args = [_row(x) for x in (dalpha, ddalpha, M)]
    n = args[0].numel()
    if any(a.numel() != n for a in args):
        raise ValueError(f"dalpha, ddalpha and M must have one length, got {[a.numel() for a in args]}")
    f = envelope_function().map(n)
    out = f(*args, _drive_vector(drive), eps)
    return dict(zip(f.name_out(), out, strict=True))


def envelope_terms(drive, dalpha1, dalpha2, ddalpha1, ddalpha2, M1, M2, eps=DEFAULT_EPS) -> dict:
    """Both wheels' smoothed terms and the limits as ratios to bound in ``[-1, 1]``.

    Returns
    -------
    dict
        ``w1, tau1, I1, V1, P1, V_brake1`` and the same for wheel 2
        (shape (1, n)); ``current = [I1, I2]/current_peak`` (2, n), ``voltage =
        [V1, V2, V_brake1, V_brake2]/voltage`` (4, n: the braking terms too,
        module docstring),
        ``speed = [w1, w2]/(voltage/k_t)`` (shape (2, n)), all dimensionless;
        ``battery_power``: the smoothed battery power (1, n), W (an upper bound).
        The RMS limit is the caller's: ``int I_i^2 dt <= current_continuous^2 T``.
    """
    d = _drive_vector(drive)
    out = {}
    battery = 0
    for k, (da, dda, M) in enumerate(((dalpha1, ddalpha1, M1), (dalpha2, ddalpha2, M2)), start=1):
        terms = wheel_terms(d, da, dda, M, eps)
        battery = battery + terms.pop("P_battery")
        out.update({f"{q}{k}": v for q, v in terms.items()})
    kt, V, Ipk = d[_INDEX["torque_constant"]], d[_INDEX["voltage"]], d[_INDEX["current_peak"]]
    out["current"] = ca.vertcat(out["I1"], out["I2"]) / Ipk
    out["voltage"] = ca.vertcat(out["V1"], out["V2"], out["V_brake1"], out["V_brake2"]) / V
    out["speed"] = ca.vertcat(out["w1"], out["w2"]) * kt / V
    out["battery_power"] = battery
    return out


@lru_cache(maxsize=8)
def _envelope_map(n: int) -> InPlaceCall:
    return InPlaceCall(envelope_function().map(n))


def battery_power_at(drive: DriveParams, dalpha1, dalpha2, ddalpha1, ddalpha2, M1, M2,
                     eps: float = DEFAULT_EPS) -> np.ndarray:
    """``envelope_terms``' ``battery_power`` (W) at numeric samples (n,): one mapped call a
    wheel through CasADi's buffers (the map kept per sample count), no DM conversion."""
    n = np.size(dalpha1)
    call = _envelope_map(n)
    constants = {"drive": np.tile(drive.vector(), n), "eps": np.full(n, float(eps))}  # at every sample
    wheel1 = call.named(dalpha=dalpha1, ddalpha=ddalpha1, M=M1, **constants)["P_battery"]
    wheel2 = call.named(dalpha=dalpha2, ddalpha=ddalpha2, M=M2, **constants)["P_battery"]
    return (wheel1 + wheel2).ravel()


def switch_error_bound(drive: DriveParams, M, delta: float, eps: float = DEFAULT_EPS) -> np.ndarray:
    """Bound on ``|I_smooth - I_exact|`` (A) where ``M dalpha >= 0`` or ``M dalpha <= -delta``.

    Parameters
    ----------
    drive : DriveParams
    M : array_like
        Torques at the wheel (N m).
    delta : float
        Width (W, > 0) of the braking band left out; useful above ``BIAS eps``
        (at ``2 BIAS eps`` both sides give ``exp(-2 BIAS)``).
    eps : float
        The smoothing's width (W).

    Returns
    -------
    ndarray, shaped like ``M``
        ``|M| (1/(n eta) - eta/n)/k_t * max(exp(-2 BIAS), exp(-2 (delta/eps - BIAS)))``;
        times ``R`` it bounds ``|V_smooth - V_exact|``.
    """
    if not (delta > 0 and eps > 0):
        raise ValueError(f"delta and eps must be > 0 (W), got {delta!r}, {eps!r}")
    n, eta = drive.gear_ratio, drive.efficiency
    b = max(math.exp(-2 * BIAS), math.exp(-2 * (delta / eps - BIAS)))
    return np.abs(np.asarray(M, dtype=float)) * (1 / (n * eta) - eta / n) / drive.torque_constant * b


@dataclass(frozen=True)
class BoxLimits:
    """The drive as the box limits of a torque-and-speed problem.

    Parameters
    ----------
    torque : float
        ``n eta k_t current_peak`` (N m at the wheel): the peak current's
        torque while driving, rotor inertia aside (braking allows ``1/eta^2`` more).
    wheel_speed : float
        ``voltage / (k_t n)`` (rad/s): the no-load speed at the wheel.
    """

    torque: float
    wheel_speed: float


def box_limits(drive: DriveParams) -> BoxLimits:
    """``BoxLimits`` of a drive (a first guess, and the sanity check: with ``efficiency = 1``,
    ``rotor_inertia = 0`` and a huge voltage the envelope's current limit is ``|M_i| <= torque``)."""
    n, kt = drive.gear_ratio, drive.torque_constant
    return BoxLimits(torque=n * drive.efficiency * kt * drive.current_peak,
                     wheel_speed=drive.voltage / (kt * n))


def holding_message(drive: DriveParams, M_hold, where: str, continuous: bool = False) -> str | None:
    """Why ``drive`` cannot hold the robot at rest, or ``None`` if it can.

    At rest (``dalpha = ddalpha = 0``, the driving side of the switch) the
    current is ``|M|/(n eta k_t)`` and the voltage ``R`` times it.

    Parameters
    ----------
    drive : DriveParams
    M_hold : float or array_like
        Holding torques at the wheels (N m), e.g. ``M1, M2`` at the start and end.
    where : str
        The place, for the message (``"the start of the path (p = 0)"``).
    continuous : bool
        Also require the current within ``current_continuous`` (holding for long).
    """
    M = float(np.max(np.abs(np.asarray(M_hold, dtype=float))))
    current = M / (drive.gear_ratio * drive.efficiency * drive.torque_constant)
    voltage = drive.resistance * current
    head = (f"drive {drive.name!r} cannot hold the robot at {where}: holding |M| = {M:.4g} N m "
            f"at a wheel (gravity on the slope, and the rolling resistance the wheels meet as they set "
            f"off) needs {current:.4g} A and {voltage:.4g} V")
    if current > drive.current_peak:
        return f"{head}, above current_peak = {drive.current_peak:g} A"
    if voltage > drive.voltage:
        return f"{head}, above the supply voltage = {drive.voltage:g} V"
    if continuous and current > drive.current_continuous:
        return f"{head}, above current_continuous = {drive.current_continuous:g} A"
    return None


def check_holding(drive: DriveParams, M_hold, where: str, continuous: bool = False) -> None:
    """Raise ``ValueError`` with ``holding_message`` if the drive cannot hold the robot there."""
    message = holding_message(drive, M_hold, where, continuous)
    if message is not None:
        raise ValueError(message)

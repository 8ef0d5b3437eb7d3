"""The drive's electrical side of a motion: motor speed, torque, current, voltage and power.

Per wheel ``i`` (``M_i`` is the torque at the wheel, the gearbox output, as
in the robot model; ``n, eta, k_t, R, J_m`` from ``DriveParams``):

- motor speed ``w_i = n dalpha_i``;
- motor torque ``tau_i = J_m n ddalpha_i + M_i/(n eta)`` while the gearbox
  drives the wheel (``M_i dalpha_i >= 0``, and at rest, ``|dalpha_i| <= REST_RATE``) and
  ``J_m n ddalpha_i + M_i eta/n`` while the wheel drives it back. The switch
  is exact here (not smoothed; the optimiser's smooth form is ``envelope.py``).
  The rotor inertia is carried by the motor torque, not added to the robot:
  ``M_i`` does not change with it (``J_m n^2`` is its reflection at the wheel);
- current ``I_i = tau_i/k_t``, terminal voltage ``V_i = R I_i + k_t w_i``,
  electrical power ``P_i = V_i I_i`` (``= tau_i w_i + R I_i^2``);
- battery power ``sum_i max(P_i, 0) + regeneration * min(P_i, 0)``.

Figures over a duty are time-weighted with quadrature weights ``q_k``
(``int f dt ~ sum_k q_k f_k``): by default the trapezoid rule on the sample
times, or weights the caller gives (e.g. a collocation's, or ones that count a
wait at rest). RMS current ``sqrt(sum q I^2 / sum q)``; energies ``sum q P``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .params import DriveParams

__all__ = ["ELECTRICAL_COLUMNS", "HISTORY_INPUTS", "electrical", "wheel_electrical",
           "battery_power", "quadrature_weights", "Duty", "duty_figures"]

ELECTRICAL_COLUMNS = ("ddalpha1", "ddalpha2", "w1", "w2", "tau1", "tau2", "I1", "I2",
                      "V1", "V2", "P1", "P2", "P_battery")
# What a motion must give (SI units: s, rad/s, rad/s^2, N m at the wheel).
HISTORY_INPUTS = ("t", "dalpha1", "dalpha2", "ddalpha1", "ddalpha2", "M1", "M2")


# A wheel turning slower than this (rad/s) is at rest.
REST_RATE = 1e-9


def wheel_electrical(drive: DriveParams, dalpha, ddalpha, M) -> dict[str, np.ndarray]:
    """One wheel's ``w, tau, I, V, P`` (rad/s, N m, A, V, W), arrays shaped like the inputs.

    Parameters
    ----------
    drive : DriveParams
    dalpha, ddalpha : array_like
        Wheel rate (rad/s) and acceleration (rad/s^2).
    M : array_like
        Torque at the wheel (N m).
    """
    dalpha, ddalpha, M = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (dalpha, ddalpha, M)))
    n, eta, kt = drive.gear_ratio, drive.efficiency, drive.torque_constant
    w = n * dalpha
    # At rest (to rounding: a solver's end speed of 1e-16 m/s) the motor holds, as when driving.
    driving = (M * dalpha >= 0) | (np.abs(dalpha) <= REST_RATE)
    tau = drive.rotor_inertia * n * ddalpha + np.where(driving, M / (n * eta), M * eta / n)
    current = tau / kt
    voltage = drive.resistance * current + kt * w
    return {"w": w, "tau": tau, "I": current, "V": voltage, "P": voltage * current}


def battery_power(drive: DriveParams, P1, P2) -> np.ndarray:
    """``sum_i max(P_i, 0) + regeneration * min(P_i, 0)`` (W)."""
    r = drive.regeneration
    return sum(np.maximum(P, 0.0) + r * np.minimum(P, 0.0) for P in (np.asarray(P1), np.asarray(P2)))


def electrical(drive: DriveParams, t, dalpha1, dalpha2, ddalpha1, ddalpha2, M1, M2) -> dict[str, np.ndarray]:
    """Every column of ``ELECTRICAL_COLUMNS`` at the samples given (module docstring).

    Parameters
    ----------
    drive : DriveParams
    t : array_like, shape (n,)
        Sample times (s), non-decreasing; they fix the length every other input must have.
    dalpha1, dalpha2 : array_like, shape (n,)
        Wheel rates (rad/s).
    ddalpha1, ddalpha2 : array_like, shape (n,)
        Wheel accelerations (rad/s^2).
    M1, M2 : array_like, shape (n,)
        Torques at the wheels (N m).

    Returns
    -------
    dict of str to ndarray, shape (n,)
        ``ddalpha_i`` (copied), ``w_i`` (rad/s), ``tau_i`` (N m at the motor),
        ``I_i`` (A), ``V_i`` (V), ``P_i`` and ``P_battery`` (W).
    """
    inputs = _histories({"t": t, "dalpha1": dalpha1, "dalpha2": dalpha2, "ddalpha1": ddalpha1,
                         "ddalpha2": ddalpha2, "M1": M1, "M2": M2})
    cols: dict[str, np.ndarray] = {}
    for k in (1, 2):
        wheel = wheel_electrical(drive, inputs[f"dalpha{k}"], inputs[f"ddalpha{k}"], inputs[f"M{k}"])
        cols[f"ddalpha{k}"] = inputs[f"ddalpha{k}"].copy()
        for q, v in wheel.items():
            cols[f"{q}{k}"] = v
    cols["P_battery"] = battery_power(drive, cols["P1"], cols["P2"])
    return {k: cols[k] for k in ELECTRICAL_COLUMNS}


def _histories(data: Mapping) -> dict[str, np.ndarray]:
    """``HISTORY_INPUTS`` as 1-D float arrays of one length, checked (ValueError naming the column)."""
    missing = [k for k in HISTORY_INPUTS if k not in data]
    if missing:
        raise ValueError(f"the motion lacks the column(s) {', '.join(missing)} "
                         f"(a drive needs {', '.join(HISTORY_INPUTS)})")
    out = {k: np.atleast_1d(np.asarray(data[k], dtype=float)) for k in HISTORY_INPUTS}
    n = out["t"].size
    for k, v in out.items():
        if v.ndim != 1 or v.size != n:
            raise ValueError(f"{k} must be 1-D with the {n} samples of t, got shape {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"{k} has non-finite values")
    if n and np.any(np.diff(out["t"]) < 0):
        raise ValueError("t must be non-decreasing")
    return out


def quadrature_weights(t) -> np.ndarray:
    """Trapezoid weights ``q`` (s) on the times ``t``: ``sum(q f) = trapezoid(f, t)``, shape (n,)."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"t must be 1-D with at least 2 samples, got shape {t.shape}")
    dt = np.diff(t)
    if np.any(dt < 0):
        raise ValueError("t must be non-decreasing")
    q = np.zeros_like(t)
    q[:-1] += dt / 2
    q[1:] += dt / 2
    return q


@dataclass(frozen=True)
class Duty:
    """What a motion asks of the drive (per wheel: tuples ``(wheel 1, wheel 2)``).

    Integrals and RMS values use the quadrature weights ``q`` the duty was
    computed with (``duty_figures``); peaks are over the samples.

    Attributes
    ----------
    drive : str
        Name of the drive the duty was computed for.
    duration : float
        ``sum q`` (s).
    peak_current, rms_current : tuple of float
        ``max |I_i|`` and ``sqrt(sum q I_i^2 / sum q)`` (A).
    peak_voltage : tuple of float
        ``max |V_i|`` (V).
    peak_motor_speed : tuple of float
        ``max |w_i|`` (rad/s at the motor).
    t_peak_current, t_peak_voltage, t_peak_motor_speed : tuple of float
        Where those peaks are (s).
    battery_energy : float
        ``sum q P_battery`` (J): what the run draws from the battery.
    electrical_energy : float
        ``sum q (P_1 + P_2)`` (J), regeneration aside.
    shaft_energy, copper_loss : float
        ``sum q (tau_i w_i)`` and ``sum q (R I_i^2)`` (J, both wheels): the
        electrical energy is their sum.
    mechanical_energy : float
        ``sum q (M_1 dalpha_1 + M_2 dalpha_2)`` (J): the net work at the wheels.
    columns : dict of str to ndarray
        The ``ELECTRICAL_COLUMNS`` of the motion, shape (n,) each.
    """

    drive: str
    duration: float
    peak_current: tuple[float, float]
    rms_current: tuple[float, float]
    peak_voltage: tuple[float, float]
    peak_motor_speed: tuple[float, float]
    t_peak_current: tuple[float, float]
    t_peak_voltage: tuple[float, float]
    t_peak_motor_speed: tuple[float, float]
    battery_energy: float
    electrical_energy: float
    shaft_energy: float
    copper_loss: float
    mechanical_energy: float
    columns: dict = field(repr=False, compare=False)


def duty_figures(drive: DriveParams, histories: Mapping, weights=None) -> Duty:
    """The drive's columns and duty figures of one motion.

    Parameters
    ----------
    drive : DriveParams
    histories : mapping
        At least ``HISTORY_INPUTS`` (1-D arrays of one length, SI units);
        other keys are ignored (e.g. a whole ``motion_histories`` dict).
    weights : array_like, shape (n,), optional
        Quadrature weights (s, >= 0, positive sum) for the time integrals;
        by default the trapezoid rule on ``t`` (``quadrature_weights``).
    """
    h = _histories(histories)
    cols = electrical(drive, *(h[k] for k in HISTORY_INPUTS))
    if weights is None:
        q = quadrature_weights(h["t"])
    else:
        q = np.asarray(weights, dtype=float)
        if q.shape != h["t"].shape:
            raise ValueError(f"weights must have the shape of t {h['t'].shape}, got {q.shape}")
        if not np.all(np.isfinite(q)) or np.any(q < 0):
            raise ValueError("weights must be finite and >= 0")
    duration = float(q.sum())
    if duration <= 0:
        raise ValueError("the duty has no duration (weights, or the span of t, sum to 0)")
    t = h["t"]

    def peak(name):
        values = [np.abs(cols[f"{name}{k}"]) for k in (1, 2)]
        idx = [int(np.argmax(v)) for v in values]
        return tuple(float(v[i]) for v, i in zip(values, idx, strict=True)), tuple(float(t[i]) for i in idx)

    (I_pk, t_I), (V_pk, t_V), (w_pk, t_w) = peak("I"), peak("V"), peak("w")
    rms = tuple(float(np.sqrt(q @ cols[f"I{k}"] ** 2 / duration)) for k in (1, 2))
    wheels = (1, 2)
    return Duty(
        drive=drive.name, duration=duration, peak_current=I_pk, rms_current=rms, peak_voltage=V_pk,
        peak_motor_speed=w_pk, t_peak_current=t_I, t_peak_voltage=t_V, t_peak_motor_speed=t_w,
        battery_energy=float(q @ cols["P_battery"]),
        electrical_energy=float(sum(q @ cols[f"P{k}"] for k in wheels)),
        shaft_energy=float(sum(q @ (cols[f"tau{k}"] * cols[f"w{k}"]) for k in wheels)),
        copper_loss=float(sum(q @ (drive.resistance * cols[f"I{k}"] ** 2) for k in wheels)),
        mechanical_energy=float(sum(q @ (h[f"M{k}"] * h[f"dalpha{k}"]) for k in wheels)),
        columns=cols)

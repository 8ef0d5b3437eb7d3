"""The paper's motion phases: take-off, steady motion, braking (§6, docs/conventions.md).

The speed ``v_A`` of the axle midpoint rises from rest along a smooth ramp
``sigma(tau) = 3 tau^2 - 2 tau^3`` (acceleration continuous, zero at both
ends), stays at ``speed``, and falls back to rest so that A has travelled
``distance`` when it stops.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["PhaseProfile"]


@dataclass(frozen=True)
class PhaseProfile:
    """Speed profile of the point A over the three phases.

    Parameters
    ----------
    distance : float
        Distance A travels (m), fixed by the path and the tracked point.
    speed : float
        Steady speed (m/s); the paper's 0.3.
    take_off, braking : float
        Durations of the ramps (s); 1 s each by default (docs/conventions.md).
    """

    distance: float
    speed: float = 0.3
    take_off: float = 1.0
    braking: float = 1.0

    def __post_init__(self):
        for name in ("distance", "speed", "take_off", "braking"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        ramps = 0.5 * self.speed * (self.take_off + self.braking)
        if ramps > self.distance:
            raise ValueError(
                f"take-off and braking ({self.take_off:g} s + {self.braking:g} s at {self.speed:g} m/s) "
                f"need {ramps:.4g} m but A travels only {self.distance:.4g} m: the phases are longer "
                "than the run")

    @property
    def steady(self) -> float:
        """Duration of the steady phase (s)."""
        return (self.distance - 0.5 * self.speed * (self.take_off + self.braking)) / self.speed

    @property
    def duration(self) -> float:
        """Total duration (s)."""
        return self.take_off + self.steady + self.braking

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Speed (m/s), acceleration (m/s^2) and distance (m) at times ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        V, t1, t3 = self.speed, self.take_off, self.braking
        t2 = t1 + self.steady
        tau1 = np.clip(t / t1, 0.0, 1.0)
        tau3 = np.clip((t - t2) / t3, 0.0, 1.0)
        v = V * (_sigma(tau1) - _sigma(tau3))
        a = V * (np.where(t < t1, _dsigma(tau1) / t1, 0.0) - np.where(t > t2, _dsigma(tau3) / t3, 0.0))
        s = (V * t1 * _isigma(tau1) + V * np.clip(t - t1, 0.0, self.steady)
             + V * t3 * (tau3 - _isigma(tau3)))
        return v, a, s

    def expressions(self, t) -> tuple[ca.SX, ca.SX]:
        """Speed and acceleration as CasADi expressions of ``t`` (for integrators)."""
        V, t1, t3 = self.speed, self.take_off, self.braking
        t2 = t1 + self.steady
        tau1 = ca.fmin(ca.fmax(t / t1, 0), 1)
        tau3 = ca.fmin(ca.fmax((t - t2) / t3, 0), 1)
        v = V * (_sigma(tau1) - _sigma(tau3))
        a = V * (_dsigma(tau1) / t1 - _dsigma(tau3) / t3)
        return v, a


def _sigma(tau):
    return 3 * tau**2 - 2 * tau**3


def _dsigma(tau):
    return 6 * tau - 6 * tau**2


def _isigma(tau):
    """Integral of sigma from 0 to tau."""
    return tau**3 - 0.5 * tau**4

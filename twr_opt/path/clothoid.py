"""The clothoid (Euler spiral): a path segment whose curvature is linear in arc length.

From ``start`` with heading ``theta0`` the heading is
``theta(u) = theta0 + k0 u + (k1 - k0) u^2 / (2 L)`` for arc length ``u`` in
``[0, L]``, and the point is ``P(s) = start + int_0^s e(theta(u)) du``. The
integral has no elementary closed form (it is a Fresnel integral); here it is
``s * sum_i w_i e(theta(s t_i))`` with Gauss-Legendre nodes ``t_i`` on
``[0, 1]``, a CasADi expression of ``s`` like the other segments, so tangent
and curvature follow by AD. Differentiating under the integral sign is exact,
so the AD derivatives are the same quadrature applied to ``d/ds`` of the
integrand: they agree with ``e(theta(s))`` and ``theta'(s)`` to the
quadrature's accuracy. The node count grows with the phase the integrand
sweeps (``max(|k0|, |k1|) L``) so that the quadrature stays at machine
precision (checked against Fresnel integrals in the tests).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from .geometry import Segment

__all__ = ["Clothoid", "clothoid_nodes", "MAX_CLOTHOID_TURN"]

MAX_CLOTHOID_TURN = 40.0  # rad: bound on max(|k0|, |k1|) * L (about six turns)


@cache
def _legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    t, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (t + 1.0), 0.5 * w


def clothoid_nodes(phase: float) -> int:
    """Gauss-Legendre nodes for machine precision when the heading sweeps ``phase`` rad.

    Measured against Fresnel integrals: 12 nodes reach 1e-16 for a phase of
    1 rad, 20 nodes for 12.5 rad; ``12 + 1.5*phase`` keeps a margin.
    """
    return int(min(96, 12 + math.ceil(1.5 * abs(phase))))


@dataclass(frozen=True)
class Clothoid(Segment):
    """A clothoid from ``start`` (m) with initial ``heading`` (rad), ``length`` m
    of arc, curvature going linearly from ``curvature_start`` to
    ``curvature_end`` (1/m, positive turns left).

    The local parameter is arc length divided by ``speed`` (as for
    ``CircularArc``).
    """

    start: tuple[float, float]
    heading: float
    length: float
    curvature_start: float
    curvature_end: float
    speed: float = 1.0

    def __post_init__(self):
        if not (self.length > 0 and math.isfinite(self.length)):
            raise ValueError(f"clothoid length must be positive, got {self.length!r}")
        for name in ("curvature_start", "curvature_end", "heading"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"clothoid {name} must be finite, got {getattr(self, name)!r}")
        if not (self.speed > 0 and math.isfinite(self.speed)):
            raise ValueError(f"clothoid speed must be positive, got {self.speed!r}")
        if self.phase > MAX_CLOTHOID_TURN:
            raise ValueError(f"clothoid curvature times length is {self.phase:.4g} rad, above "
                             f"{MAX_CLOTHOID_TURN:g}: split it into several segments")

    @property
    def extent(self) -> float:
        return self.length / self.speed

    @property
    def phase(self) -> float:
        """Bound on the heading the integrand sweeps, ``max(|k0|, |k1|) L`` (rad)."""
        return max(abs(self.curvature_start), abs(self.curvature_end)) * self.length

    @property
    def sharpness(self) -> float:
        """``dkappa/du`` (1/m^2)."""
        return (self.curvature_end - self.curvature_start) / self.length

    def heading_at(self, u):
        """Heading (rad) at arc length ``u`` (m; numbers or CasADi)."""
        return self.heading + self.curvature_start * u + 0.5 * self.sharpness * u**2

    @property
    def end_heading(self) -> float:
        """Heading at the end (rad): ``heading + (k0 + k1) L / 2``."""
        return self.heading + 0.5 * (self.curvature_start + self.curvature_end) * self.length

    def position(self, s):
        t, w = _legendre(clothoid_nodes(self.phase))
        u = self.speed * s
        x, y = 0, 0
        for ti, wi in zip(t, w, strict=True):
            theta = self.heading_at(u * float(ti))
            x += float(wi) * ca.cos(theta)
            y += float(wi) * ca.sin(theta)
        return ca.vertcat(self.start[0] + u * x, self.start[1] + u * y)

    def points(self, u) -> np.ndarray:
        """Points (n, 2) at arc lengths ``u`` (n,) in m, by the same quadrature in numpy."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        t, w = _legendre(clothoid_nodes(self.phase))
        theta = self.heading_at(u[:, None] * t[None, :])
        return np.column_stack([self.start[0] + u * (np.cos(theta) @ w),
                                self.start[1] + u * (np.sin(theta) @ w)])

    def describe(self) -> dict:
        return {"type": "clothoid", "start": list(self.start), "heading": self.heading,
                "length": self.length, "curvature_start": self.curvature_start,
                "curvature_end": self.curvature_end}

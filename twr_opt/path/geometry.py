"""Paths for the tracked point H: chains of segments with exact geometry.

A path is ``P(p)``, a point of the motion plane as a CasADi expression of one
path parameter ``p`` in ``[0, p_end]``; tangents, curvature and every
derivative follow by AD. Each segment has its own local parameter; the chain
shifts it so that ``p`` runs on across joints. Joining checks continuity:
a gap or a heading jump is a ``ValueError``; a curvature jump is kept in
``Path.curvature_jumps`` (the torques jump there) and reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

__all__ = ["Segment", "Line", "SineArc", "CircularArc", "Path", "CurvatureJump", "paper_path"]

_GAP_TOL = 1e-9       # m
_HEADING_TOL = 1e-9   # rad
_CURVATURE_TOL = 1e-6  # 1/m


class Segment:
    """One piece of a path: ``position(s)`` for ``s`` in ``[0, extent]``."""

    extent: float

    def position(self, s):
        """Point at local parameter ``s`` (2x1 CasADi expression, m)."""
        raise NotImplementedError

    def describe(self) -> dict:
        raise NotImplementedError


@dataclass(frozen=True)
class Line(Segment):
    """Straight line from ``start`` along ``heading`` (rad), ``length`` m long.

    ``speed`` is |dP/ds| (m per unit of parameter); ``Path`` sets it to match
    the neighbouring segment when left as ``None``, so that the parameter
    rate stays continuous across the joint.
    """

    start: tuple[float, float]
    heading: float
    length: float
    speed: float | None = None

    def __post_init__(self):
        if not (self.length > 0 and math.isfinite(self.length)):
            raise ValueError(f"line length must be positive, got {self.length!r}")
        if self.speed is not None and not self.speed > 0:
            raise ValueError(f"line speed must be positive, got {self.speed!r}")

    @property
    def extent(self) -> float:
        return self.length / (self.speed or 1.0)

    def position(self, s):
        sp = self.speed or 1.0
        return ca.vertcat(self.start[0] + sp * s * math.cos(self.heading),
                          self.start[1] + sp * s * math.sin(self.heading))

    def describe(self) -> dict:
        return {"type": "line", "start": list(self.start), "heading": self.heading,
                "length": self.length}


@dataclass(frozen=True)
class SineArc(Segment):
    """``y = y0 + amplitude*sin(2*pi*(x - x0)/period)`` for ``x - x0`` in ``[0, cycles*period]``.

    The local parameter is ``(x - x0)/scale`` (``scale`` m of ``x`` per unit
    of parameter, default 1: the parameter is ``x - x0`` in m). With ``axis``
    (rad) the sine is turned about ``(x0, y0)``: ``x`` runs along
    ``e(axis)``, ``y`` along ``e(axis + pi/2)``. A negative amplitude mirrors it.
    """

    amplitude: float
    period: float
    cycles: float = 1.0
    x0: float = 0.0
    y0: float = 0.0
    axis: float = 0.0
    scale: float = 1.0

    def __post_init__(self):
        for name in ("period", "cycles", "scale"):
            value = getattr(self, name)
            if not (value > 0 and math.isfinite(value)):
                raise ValueError(f"sine {name} must be positive, got {value!r}")
        if not (self.amplitude != 0 and math.isfinite(self.amplitude)):
            raise ValueError(f"sine amplitude must be non-zero, got {self.amplitude!r}")
        if not math.isfinite(self.axis):
            raise ValueError(f"sine axis must be finite, got {self.axis!r}")

    @property
    def extent(self) -> float:
        return self.cycles * self.period / self.scale

    def position(self, s):
        omega = 2 * math.pi / self.period
        x = self.scale * s if self.scale != 1.0 else s
        y = self.amplitude * ca.sin(omega * x)
        if self.axis == 0.0:
            return ca.vertcat(self.x0 + x, self.y0 + y)
        c, n = math.cos(self.axis), math.sin(self.axis)
        return ca.vertcat(self.x0 + c * x - n * y, self.y0 + n * x + c * y)

    def describe(self) -> dict:
        out = {"type": "sine", "amplitude": self.amplitude, "period": self.period,
               "cycles": self.cycles, "x0": self.x0, "y0": self.y0}
        if self.axis != 0.0 or self.scale != 1.0:
            out |= {"axis": self.axis, "scale": self.scale}
        return out


@dataclass(frozen=True)
class CircularArc(Segment):
    """Arc of ``radius`` from ``start`` with initial ``heading``, turning by
    ``sweep`` (rad, positive to the left). The local parameter is arc length
    divided by ``speed``."""

    start: tuple[float, float]
    heading: float
    radius: float
    sweep: float
    speed: float = 1.0

    def __post_init__(self):
        if not (self.radius > 0 and math.isfinite(self.radius)):
            raise ValueError(f"arc radius must be positive, got {self.radius!r}")
        if not (self.sweep != 0 and math.isfinite(self.sweep)):
            raise ValueError(f"arc sweep must be non-zero, got {self.sweep!r}")
        if not self.speed > 0:
            raise ValueError(f"arc speed must be positive, got {self.speed!r}")

    @property
    def extent(self) -> float:
        return self.radius * abs(self.sweep) / self.speed

    def position(self, s):
        turn = math.copysign(1.0, self.sweep)
        normal = self.heading + turn * math.pi / 2
        cx = self.start[0] + self.radius * math.cos(normal)
        cy = self.start[1] + self.radius * math.sin(normal)
        angle = normal + math.pi + turn * self.speed * s / self.radius
        return ca.vertcat(cx + self.radius * ca.cos(angle), cy + self.radius * ca.sin(angle))

    def describe(self) -> dict:
        return {"type": "arc", "start": list(self.start), "heading": self.heading,
                "radius": self.radius, "sweep": self.sweep}


@dataclass(frozen=True)
class CurvatureJump:
    """A joint where the curvature is discontinuous."""

    p: float
    before: float  # 1/m
    after: float   # 1/m

    def __str__(self) -> str:
        return (f"curvature jumps from {self.before:.4g} to {self.after:.4g} 1/m at p = {self.p:.4g}: "
                "the torques jump there")


def _local_geometry(segment: Segment, s: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Position, first derivative and curvature of a segment at local ``s``."""
    sym = ca.SX.sym("s")
    P = segment.position(sym)
    dP = ca.jacobian(P, sym)
    ddP = ca.jacobian(dP, sym)
    f = ca.Function("local", [sym], [P, dP, ddP])
    Pv, dPv, ddPv = (np.asarray(x).ravel() for x in f(s))
    kappa = (dPv[0] * ddPv[1] - dPv[1] * ddPv[0]) / np.linalg.norm(dPv) ** 3
    return Pv, dPv, float(kappa)


class Path:
    """A chain of segments, ``P(p)`` for ``p`` in ``[0, p_end]``.

    Parameters
    ----------
    segments : sequence of Segment
        Joined end to start. Lines with ``speed=None`` take the parameter
        speed of their neighbour.
    spec : dict, optional
        How the path was made (kept for reports).
    """

    def __init__(self, segments, spec: dict | None = None):
        segments = list(segments)
        if not segments:
            raise ValueError("a path needs at least one segment")
        self.segments = _match_line_speeds(segments)
        self.spec = spec or {"segments": [s.describe() for s in self.segments]}
        self.breakpoints = np.concatenate([[0.0], np.cumsum([s.extent for s in self.segments])])
        self.curvature_jumps: list[CurvatureJump] = []
        self._check_joints()

    @property
    def p_end(self) -> float:
        return float(self.breakpoints[-1])

    def _check_joints(self) -> None:
        for k in range(len(self.segments) - 1):
            a, b = self.segments[k], self.segments[k + 1]
            Pa, dPa, ka = _local_geometry(a, a.extent)
            Pb, dPb, kb = _local_geometry(b, 0.0)
            p = float(self.breakpoints[k + 1])
            gap = float(np.linalg.norm(Pa - Pb))
            if gap > _GAP_TOL:
                raise ValueError(f"segments {k} and {k + 1} do not meet at p = {p:.6g}: gap {gap:.3g} m")
            jump = abs(math.remainder(math.atan2(dPb[1], dPb[0]) - math.atan2(dPa[1], dPa[0]), 2 * math.pi))
            if jump > _HEADING_TOL:
                raise ValueError(f"heading jumps by {math.degrees(jump):.6g} deg at p = {p:.6g} "
                                 f"(segments {k} and {k + 1}): the robot cannot follow a corner")
            if abs(np.linalg.norm(dPa) - np.linalg.norm(dPb)) > 1e-9 * np.linalg.norm(dPa):
                raise ValueError(f"the parameter speed jumps at p = {p:.6g}; give the segments "
                                 "matching parameterisations (or leave Line.speed as None)")
            if abs(ka - kb) > _CURVATURE_TOL:
                self.curvature_jumps.append(CurvatureJump(p, ka, kb))

    # ------------------------------------------------------------ symbolic
    def position(self, p):
        """``P(p)`` as a CasADi expression (piecewise over the segments)."""
        expr = self.segments[-1].position(p - self.breakpoints[-2])
        for k in range(len(self.segments) - 2, -1, -1):
            local = self.segments[k].position(p - self.breakpoints[k])
            expr = ca.if_else(p < self.breakpoints[k + 1], local, expr)
        return expr

    @cached_property
    def function(self) -> ca.Function:
        """``path(p) -> (P, dP, ddP, kappa, theta)``: point (m), first and
        second derivatives w.r.t. ``p``, curvature (1/m) and tangent heading (rad)."""
        p = ca.SX.sym("p")
        P = self.position(p)
        dP = ca.jacobian(P, p)
        ddP = ca.jacobian(dP, p)
        kappa = (dP[0] * ddP[1] - dP[1] * ddP[0]) / ca.norm_2(dP) ** 3
        theta = ca.atan2(dP[1], dP[0])
        return ca.Function("path", [p], [P, dP, ddP, kappa, theta],
                           ["p"], ["P", "dP", "ddP", "kappa", "theta"])

    # ------------------------------------------------------------ numeric
    def sample(self, p) -> dict[str, np.ndarray]:
        """Geometry at the parameters ``p`` (1-D array): ``P`` (n, 2), ``dP``
        (n, 2), ``ddP`` (n, 2), ``kappa`` (n,), ``theta`` (n,)."""
        p = np.atleast_1d(np.asarray(p, dtype=float))
        out = self.function.map(p.size)(p[None, :])
        P, dP, ddP, kappa, theta = (np.asarray(o) for o in out)
        return {"P": P.T, "dP": dP.T, "ddP": ddP.T, "kappa": kappa.ravel(), "theta": theta.ravel()}

    def parameter_speed(self, p) -> np.ndarray:
        """``|P'(p)|`` (m per unit of ``p``) at the parameters ``p``: H's speed is ``dp/dt`` times it."""
        return np.linalg.norm(self.sample(p)["dP"], axis=1)

    def arc_length(self, n: int = 20001) -> float:
        """Length of the path (m), by Simpson's rule on ``n`` (odd) samples."""
        n += 1 - n % 2
        p = np.linspace(0.0, self.p_end, n)
        speed = self.parameter_speed(p)
        h = p[1] - p[0]
        return float(h / 3 * (speed[0] + speed[-1] + 4 * speed[1:-1:2].sum() + 2 * speed[2:-1:2].sum()))

    @property
    def start(self) -> np.ndarray:
        return self.sample(0.0)["P"][0]

    @property
    def end(self) -> np.ndarray:
        return self.sample(self.p_end)["P"][0]

    def __repr__(self) -> str:
        return f"Path({len(self.segments)} segments, p_end={self.p_end:.4g})"


def _match_line_speeds(segments: list[Segment]) -> list[Segment]:
    """Give lines without a speed the parameter speed of a neighbour."""
    out = list(segments)
    for _ in range(2):  # a second sweep reaches lines whose only neighbour is a line
        for k, seg in enumerate(out):
            if not (isinstance(seg, Line) and seg.speed is None):
                continue
            for j in (k - 1, k + 1):
                if 0 <= j < len(out) and not (isinstance(out[j], Line) and out[j].speed is None):
                    s = 0.0 if j > k else out[j].extent
                    speed = float(np.linalg.norm(_local_geometry(out[j], s)[1]))
                    out[k] = Line(seg.start, seg.heading, seg.length, speed)
                    break
    return [Line(s.start, s.heading, s.length, 1.0) if isinstance(s, Line) and s.speed is None else s
            for s in out]


def paper_path(amplitude: float = 1.0, period: float = 2.45, lead_in: float = 0.5,
               lead_out: float = 0.5) -> Path:
    """The paper's path (§6, docs/conventions.md): one period of ``A0*sin(omega*x)``
    between lines tangent to it at its inflection points.

    Parameters
    ----------
    amplitude, period : float
        ``A0`` and ``L`` (m); the paper's 1 and 2.45.
    lead_in, lead_out : float
        Lengths of the straight lines (m); zero leaves a line out.

    Notes
    -----
    The lines have slope ``A0*omega``, so tangent and curvature (zero at the
    inflection points) are continuous. ``p`` is the x coordinate of ``H``
    shifted to start at 0: the lines are parameterised at the sine's speed.
    """
    for name, value in (("amplitude", amplitude), ("period", period)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a positive number of metres, got {value!r}")
    for name, value in (("lead_in", lead_in), ("lead_out", lead_out)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be a non-negative number of metres, got {value!r}")
    heading = math.atan(amplitude * 2 * math.pi / period)
    segments: list[Segment] = []
    if lead_in > 0:
        segments.append(Line((-lead_in * math.cos(heading), -lead_in * math.sin(heading)), heading, lead_in))
    segments.append(SineArc(amplitude, period))
    if lead_out > 0:
        segments.append(Line((period, 0.0), heading, lead_out))
    spec = {"type": "paper", "amplitude": amplitude, "period": period,
            "lead_in": lead_in, "lead_out": lead_out}
    return Path(segments, spec)

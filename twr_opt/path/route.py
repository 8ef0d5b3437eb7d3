"""The designer's route: a path of H built from a route file, segments or waypoints.

A ``Route`` is a ``Path`` (use it wherever a path goes) that also carries, per
segment, the grade ``gamma``, a speed limit for H and a friction limit, and
the speeds of H at both ends. Segments are chained: each starts where the
last ended, with its heading, so a user gives lengths, curvatures and angles
only (the file format: ``route_file.py``).

The path parameter ``p`` is arc length (m) on lines, arcs and clothoids. On a
sine the parameter is the sine's own axis coordinate scaled so that ``|dP/dp|
= 1`` at its inflection points, where it joins its neighbours (``p`` then
runs slower than arc length over the crests: ``|dP/dp|`` falls to
``1/sqrt(1 + (A omega)^2)`` there). On a waypoint spline ``p`` is the chord
length between knots. So ``|dP/dp|`` is continuous everywhere and 1 at every
joint; ``length`` is the arc length, ``p_end`` the parameter range.
"""

from __future__ import annotations

import copy
import csv
import math
from pathlib import Path as FilePath

import casadi as ca
import numpy as np

from ..model.params import RobotParams
from ..util.checks import read_toml
from .clothoid import Clothoid
from .geometry import CircularArc, Line, Path, Segment, SineArc
from .route_file import RouteSpec, SegmentSpec, parse_route
from .smoothing import DEFAULT_TOLERANCE, SplineFit, fit_waypoints
from .tracking import NotTrackableError, Trackability, check_trackable

__all__ = ["Route", "read_csv_points", "DEFAULT_TRACK_OFFSET", "CSV_TOLERANCE", "CSV_COLUMNS",
           "MIN_SEGMENT_LENGTH", "MAX_ROUTE_LENGTH"]

DEFAULT_TRACK_OFFSET = RobotParams.paper().l5  # m, d = l5 of the paper's robot
CSV_TOLERANCE = DEFAULT_TOLERANCE  # m: a planner's export is fitted within 1 cm of its polyline
#: The columns of a waypoint CSV: x, y (m); optionally theta (rad, the path's heading there: the
#: first and last clamp the ends') and kappa (1/m, a planner's curvature: not used, the fit's is its own).
CSV_COLUMNS = ("x", "y", "theta", "kappa")
# A segment's least length (m): the heading's integration steps a quarter of the shortest
# segment at most, and a 5e-7 m arc took it minutes (CVODES), a 1e-9 m line failed in it.
MIN_SEGMENT_LENGTH = 1e-3
# A route's greatest length (m): its profile is sampled every 2 mm (10 km: 1.3 GB, 13 s).
MAX_ROUTE_LENGTH = 5000.0


def _end(segment: Segment) -> np.ndarray:
    return np.asarray(ca.DM(segment.position(segment.extent))).ravel()


def _build(spec: SegmentSpec, start: np.ndarray, heading: float) -> tuple[Segment, float]:
    """The segment of ``spec`` from ``start`` with ``heading``, and its end heading (rad)."""
    v, start = spec.values, (float(start[0]), float(start[1]))
    try:
        if spec.type == "line":
            return Line(start, heading, v["length"], 1.0), heading
        if spec.type == "arc":
            return CircularArc(start, heading, v["radius"], v["angle"]), heading + v["angle"]
        if spec.type == "clothoid":
            seg = Clothoid(start, heading, v["length"], v["curvature_start"], v["curvature_end"])
            return seg, seg.end_heading
        slope = v["amplitude"] * 2 * math.pi / v["period"]  # sine: starts at an inflection
        axis = heading - math.atan(slope)
        seg = SineArc(v["amplitude"], v["period"], v["cycles"], start[0], start[1], axis,
                      1.0 / math.hypot(1.0, slope))
        half_cycles = round(2 * v["cycles"])
        return seg, heading if half_cycles % 2 == 0 else axis - math.atan(slope)
    except ValueError as exc:
        raise ValueError(f"{spec.where}: {exc}") from None


def _segment_length(segment: Segment, panels: int = 64) -> float:
    """Arc length (m) by composite Gauss-Legendre (8 nodes per panel) of ``|P'|``."""
    if isinstance(segment, (Line, Clothoid)):
        return segment.length
    if isinstance(segment, CircularArc):
        return segment.radius * abs(segment.sweep)
    t, w = np.polynomial.legendre.leggauss(8)
    edges = np.linspace(0.0, segment.extent, panels + 1)
    h = np.diff(edges)
    s = (edges[:-1, None] + 0.5 * h[:, None] * (t[None, :] + 1)).ravel()
    sym = ca.SX.sym("s")
    speed = ca.Function("speed", [sym], [ca.norm_2(ca.jacobian(segment.position(sym), sym))])
    values = np.asarray(speed.map(s.size)(s[None, :])).reshape(panels, 8)
    return float(np.sum(0.5 * h[:, None] * w[None, :] * values))


class Route(Path):
    """A path of H with per-segment attributes (see the module docstring for ``p``).

    Build with ``Route.from_toml``, ``Route.from_dict``, ``Route.from_waypoints``
    or ``Route.from_csv``; every one checks trackability with ``track_offset``
    (m, default ``l5`` = 0.27; ``None`` skips the check). ``Route(segments, ...)``
    takes ready segments (attributes per segment, ``None`` where not given).

    Attributes
    ----------
    segments, breakpoints, p_end, curvature_jumps, spec
        As for ``Path``: ``breakpoints`` (n_segments + 1,) are the joints in ``p``.
    kinds : tuple of str
        Each segment's type: ``line``, ``arc``, ``clothoid``, ``sine``, ``cubic``.
    gammas : tuple of (float or None)
        Grade of each segment's plane (rad); ``None``: not given (the command's gamma).
    speed_limits : tuple of (float or None)
        Speed limit of H on each segment (m/s); ``None``: none.
    frictions : tuple of (float or None)
        Friction limit on each segment (-); ``None``: the command's.
    start_speed, end_speed : float
        Speed of H at the ends (m/s); 0 is rest. Neither may exceed the speed limit of
        the segment where it applies (the first, the last).
    segment_lengths : tuple of float
        Arc length of each segment (m).
    length : float
        Arc length of the route (m).
    curvature_max : float
        Peak ``|kappa|`` (1/m), at ``p = curvature_max_p``.
    fit : SplineFit or None
        For a waypoint route: the knots used, each waypoint's deviation and the path's
        (densely measured) from the waypoints' polyline.
    trackability : Trackability or None
        The check's result (largest heading-to-tangent angle and where).
    defaults : tuple of str
        What the route file left to its default (``("start",)``: [0, 0]); the summary's
        route records it, with ``start_position`` and ``start_heading`` as built.
    """

    def __init__(self, segments, *, kinds=None, gammas=None, speed_limits=None, frictions=None,
                 start_speed: float = 0.0, end_speed: float = 0.0, source: dict | None = None,
                 fit: SplineFit | None = None, defaults: tuple[str, ...] = ()):
        super().__init__(segments)
        n = len(self.segments)
        kinds = [s.describe()["type"] for s in self.segments] if kinds is None else kinds
        gammas, speed_limits, frictions = ([None] * n if v is None else v
                                           for v in (gammas, speed_limits, frictions))
        for name, values in (("kinds", kinds), ("gammas", gammas), ("speed_limits", speed_limits),
                             ("frictions", frictions)):
            if len(values) != n:
                raise ValueError(f"route: {name} has {len(values)} entries for {n} segments")
        for name, value in (("start_speed", start_speed), ("end_speed", end_speed)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"route: {name} must be a non-negative speed (m/s), got {value!r}")
        self.kinds, self.gammas = tuple(kinds), tuple(gammas)
        self.speed_limits, self.frictions = tuple(speed_limits), tuple(frictions)
        self.start_speed, self.end_speed = float(start_speed), float(end_speed)
        self._check_end_speeds()
        self.fit, self.defaults = fit, tuple(defaults)
        self.source = copy.deepcopy(source) if source is not None else {}
        self.segment_lengths = tuple(_segment_length(s) for s in self.segments)
        self.length = float(sum(self.segment_lengths))
        for k, length in enumerate(self.segment_lengths):
            if not length >= MIN_SEGMENT_LENGTH:
                raise ValueError(f"route.segment[{k}] ({self.kinds[k]}): {length:.3g} m long, below the "
                                 f"{MIN_SEGMENT_LENGTH:g} m a segment needs (the heading's integration steps "
                                 "a quarter of the shortest segment): join it to a neighbour")
        if not self.length <= MAX_ROUTE_LENGTH:
            raise ValueError(f"route: {self.length:.4g} m long, above the {MAX_ROUTE_LENGTH:g} m one route "
                             "may have (its profile takes about 130 MB a km): cut it into legs "
                             "(start_speed, end_speed)")
        self.curvature_max, self.curvature_max_p = self._peak_curvature()
        self.trackability: Trackability | None = None
        self.spec = {"type": "route", **self.as_dict()}

    def _check_end_speeds(self) -> None:
        """A start or end speed above the speed limit where it applies is a contradiction."""
        for name, speed, k, place in (("start_speed", self.start_speed, 0, "starts"),
                                      ("end_speed", self.end_speed, len(self.segments) - 1, "ends")):
            limit = self.speed_limits[k]
            if limit is not None and speed > limit:
                on = "the route's speed_limit" if len(set(self.speed_limits)) == 1 else \
                    f"the speed_limit of route.segment[{k}] ({self.kinds[k]}), where the route {place},"
                raise ValueError(f"route: {name} {speed:g} m/s is above {on} {limit:g} m/s: H cannot "
                                 f"move at both; lower {name} or raise that speed_limit")

    # ------------------------------------------------------------ queries
    def segment_at(self, p) -> np.ndarray:
        """Index of the segment holding each ``p`` (a joint belongs to the segment after it)."""
        k = np.searchsorted(self.breakpoints, np.asarray(p, dtype=float), side="right") - 1
        return np.clip(k, 0, len(self.segments) - 1)

    def _peak_curvature(self, per_segment: int = 801) -> tuple[float, float]:
        best, where = 0.0, 0.0
        for k in range(len(self.segments)):
            a, b = self.breakpoints[k], self.breakpoints[k + 1]
            p = np.linspace(a, b - 1e-12 * max(1.0, b), per_segment)
            kappa = np.abs(self.sample(p)["kappa"])
            j = int(np.argmax(kappa))
            if 0 < j < per_segment - 1:  # a parabola through the peak and its neighbours
                y0, y1, y2 = kappa[j - 1:j + 2]
                denom = y0 - 2 * y1 + y2
                if denom < 0:
                    shift = 0.5 * (y0 - y2) / denom
                    p_peak = p[j] + shift * (p[1] - p[0])
                    value = float(np.abs(self.sample(p_peak)["kappa"][0]))
                    if value > kappa[j]:
                        kappa[j], p[j] = value, p_peak
            if kappa[j] > best:
                best, where = float(kappa[j]), float(p[j])
        return best, where

    def check_trackable(self, d: float = DEFAULT_TRACK_OFFSET, margin_deg: float = 10.0) -> Trackability:
        """``tracking.check_trackable`` on this route; keeps the result in ``trackability``.

        A refusal (``NotTrackableError``) names the segment, as ``route.segment[3] (arc): ...``.
        """
        try:
            self.trackability = check_trackable(self, d, margin_deg)
        except NotTrackableError as exc:
            k = int(self.segment_at(exc.p))
            raise NotTrackableError(f"route.segment[{k}] ({self.kinds[k]}): {exc}", exc.p, exc.x, exc.y,
                                    exc.angle_deg) from None
        self.spec["trackability"] = self.trackability.as_dict()
        return self.trackability

    def as_dict(self) -> dict:
        """The route as read, with ``length`` (m), ``curvature_max`` (1/m) and
        what was made of it (for a summary.json under the key ``route``)."""
        out = copy.deepcopy(self.source)
        out |= {"length": self.length, "curvature_max": self.curvature_max,
                "curvature_max_p": self.curvature_max_p, "p_end": self.p_end,
                "breakpoints": [float(b) for b in self.breakpoints], "kinds": list(self.kinds),
                "segment_lengths": list(self.segment_lengths),
                "curvature_jumps": [{"p": j.p, "before": j.before, "after": j.after}
                                    for j in self.curvature_jumps]}
        start = self.sample([0.0])
        out |= {"start_position": [float(v) for v in start["P"][0]],
                "start_heading": float(start["theta"][0])}
        if self.defaults:
            out["defaults"] = {key: out["start_position"] for key in self.defaults}
        if self.fit is not None:
            out |= {"knots": len(self.fit.knots), "max_deviation": self.fit.max_deviation,
                    "max_deviation_at": list(self.fit.path_deviation_at), "tolerance": self.fit.tolerance}
        if self.trackability is not None:
            out["trackability"] = self.trackability.as_dict()
        return out

    def __repr__(self) -> str:
        return (f"Route({len(self.segments)} segments, length {self.length:.4g} m, "
                f"curvature_max {self.curvature_max:.4g} 1/m)")

    # ------------------------------------------------------------ constructors
    @classmethod
    def from_toml(cls, path, track_offset: float | None = DEFAULT_TRACK_OFFSET,
                  margin_deg: float = 10.0) -> Route:
        """Read a route file (its ``[route]`` table); messages start with the file name."""
        path = FilePath(path)
        data = read_toml(path, "route file")
        extra = sorted(set(data) - {"route"})
        if "route" not in data or extra:
            raise ValueError(f"{path}: a route file has one table, [route]"
                             + (f"; unknown key {extra[0]!r}" if extra else ""))
        try:
            return cls.from_dict(data["route"], track_offset, margin_deg)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None

    @classmethod
    def from_dict(cls, data, track_offset: float | None = DEFAULT_TRACK_OFFSET,
                  margin_deg: float = 10.0) -> Route:
        """A route from the ``[route]`` table as a mapping (as TOML or JSON gives it)."""
        spec = parse_route(data)
        if spec.waypoints is not None:
            return cls._from_points(spec, spec.waypoints, spec.tolerance, dict(data), track_offset,
                                    margin_deg, "route.waypoints")
        return cls._from_segments(spec, dict(data), track_offset, margin_deg)

    @classmethod
    def _from_segments(cls, spec: RouteSpec, source: dict, track_offset, margin_deg) -> Route:
        position, heading = np.array(spec.start), 0.0 if spec.heading is None else spec.heading
        segments = []
        for s in spec.segments:
            seg, heading = _build(s, position, heading)
            segments.append(seg)
            position = _end(seg)
        route = cls(segments, kinds=[s.type for s in spec.segments],
                    gammas=[spec.gamma if s.gamma is None else s.gamma for s in spec.segments],
                    speed_limits=[spec.speed_limit if s.speed_limit is None else s.speed_limit
                                  for s in spec.segments],
                    frictions=[spec.friction if s.friction is None else s.friction for s in spec.segments],
                    start_speed=spec.start_speed, end_speed=spec.end_speed, source=source,
                    defaults=spec.defaults)
        if track_offset is not None:
            route.check_trackable(track_offset, margin_deg)
        return route

    @classmethod
    def _from_points(cls, spec: RouteSpec, points, tolerance: float, source: dict, track_offset,
                     margin_deg, where: str) -> Route:
        fit = fit_waypoints(points, spec.heading, spec.heading_end, tolerance, where)
        n = len(fit.segments)
        route = cls(fit.segments, kinds=["cubic"] * n, gammas=[spec.gamma] * n,
                    speed_limits=[spec.speed_limit] * n, frictions=[spec.friction] * n,
                    start_speed=spec.start_speed, end_speed=spec.end_speed, source=source, fit=fit)
        if track_offset is not None:
            try:
                route.check_trackable(track_offset, margin_deg)
            except NotTrackableError as exc:
                P = np.asarray(points, dtype=float)
                k = int(np.argmin(np.linalg.norm(P - [exc.x, exc.y], axis=1)))
                detail = str(exc).split(": ", 1)[1]  # without the spline piece's name
                raise NotTrackableError(f"{where}[{k}]: the curvature near this waypoint (peak "
                                        f"{route.curvature_max:.3g} 1/m on the route) is beyond what the "
                                        f"robot can track: {detail}", exc.p, exc.x, exc.y,
                                        exc.angle_deg) from None
        return route

    @classmethod
    def from_waypoints(cls, points, heading_start: float | None = None, heading_end: float | None = None,
                       tolerance: float = CSV_TOLERANCE, *, gamma: float | None = None,
                       start_speed: float = 0.0, end_speed: float = 0.0,
                       track_offset: float | None = DEFAULT_TRACK_OFFSET,
                       margin_deg: float = 10.0) -> Route:
        """A G2 route within ``tolerance`` (m, default 1 cm) of the straight lines between
        ``points`` (n, 2) in m, measured densely both ways (``smoothing.fit_waypoints``;
        refused where it cannot keep within it). ``heading_start``/``heading_end``
        (rad) clamp the end tangents, else the ends are natural (zero curvature).
        """
        data = {"waypoints": np.asarray(points, dtype=float).tolist(), "tolerance": tolerance,
                "start_speed": start_speed, "end_speed": end_speed}
        for key, value in (("heading", heading_start), ("heading_end", heading_end), ("gamma", gamma)):
            if value is not None:
                data[key] = value
        spec = parse_route(data)
        return cls._from_points(spec, spec.waypoints, tolerance, data, track_offset, margin_deg, "waypoints")

    @classmethod
    def from_csv(cls, path, tolerance: float = CSV_TOLERANCE, heading_start: float | None = None,
                 heading_end: float | None = None, **options) -> Route:
        """A route fitted within ``tolerance`` (m, default 1 cm) to a planner's CSV export.

        Columns by header name: ``x`` and ``y`` (m), and optionally ``theta`` (rad), the
        path's heading at each waypoint: the first and last clamp the ends' headings (where
        ``heading_start``/``heading_end`` do not), the inner ones are not used (the fit
        follows the positions); ``kappa`` (1/m), a planner's curvature, is not used. Any other
        column is refused (``CSV_COLUMNS``).
        Further keywords as for ``from_waypoints``.
        """
        points, theta = read_csv_points(path)
        if theta is not None:
            heading_start = theta[0] if heading_start is None else heading_start
            heading_end = theta[-1] if heading_end is None else heading_end
        try:
            route = cls.from_waypoints(points, heading_start, heading_end, tolerance, **options)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None
        route.source = {"csv": str(path), "waypoints": len(points)} | {
            k: v for k, v in route.source.items() if k != "waypoints"}
        route.spec = {"type": "route", **route.as_dict()}
        return route


def read_csv_points(path) -> tuple[np.ndarray, np.ndarray | None]:
    """The ``x, y`` columns (m) of a CSV file with a header, as (n, 2), and its ``theta``
    column (rad, (n,)) or None; a column other than ``CSV_COLUMNS`` is refused."""
    path = FilePath(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ValueError(f"waypoint file not found: {path}") from None
    rows = [r for r in csv.reader(line for line in text.splitlines() if not line.lstrip().startswith("#"))
            if any(cell.strip() for cell in r)]
    if not rows:
        raise ValueError(f"{path}: empty; expected a header with columns x and y (m)")
    header = [h.strip().lower() for h in rows[0]]
    if "x" not in header or "y" not in header:
        raise ValueError(f"{path}: the header must name columns x and y (m), got {rows[0]!r}")
    unknown = [rows[0][k].strip() for k, h in enumerate(header) if h not in CSV_COLUMNS]
    if unknown or len(set(header)) < len(header):
        what = f"unknown column {unknown[0]!r}" if unknown else "a column named twice"
        raise ValueError(f"{path}: {what}: a waypoint CSV takes columns x, y (m), and optionally "
                         "theta (rad, the path's heading at each waypoint) and kappa (1/m, not used)")
    columns = [header.index(name) for name in CSV_COLUMNS[:3] if name in header]
    values = []
    for k, row in enumerate(rows[1:], start=1):
        try:
            values.append([float(row[i]) for i in columns])
        except (IndexError, ValueError):
            names = " and ".join(name for name in CSV_COLUMNS[:3] if name in header)
            raise ValueError(f"{path}: waypoints[{k - 1}] (data row {k}): {names} must be numbers, "
                             f"got {row!r}") from None
    table = np.asarray(values, dtype=float).reshape(-1, len(columns))
    theta = table[:, 2] if len(columns) == 3 else None
    if theta is not None and not np.all(np.isfinite(theta)):
        raise ValueError(f"{path}: theta must be finite (rad)")
    return table[:, :2], theta

"""The route file: the ``[route]`` table of a TOML file, read and checked.

Everything wrong is a one-line ``ValueError`` that names the place, as
``route.segment[2] (arc): radius must be positive (m), got -0.8`` (indices
from 0, in the order of the ``[[route.segment]]`` blocks) or
``route.waypoints[3]: ...``. Angles are numbers (rad) or strings of numbers,
``pi``, ``+ - * /`` and brackets, such as ``"pi/3"``, ``"-pi/24"``,
``"0.5"``, optionally ending in ``deg`` (``"30 deg"``); they are parsed, never
evaluated. A segment route must give ``heading`` (on a grade 0 is straight up
the slope: never assumed); its ``start`` defaults to [0, 0], listed in
``RouteSpec.defaults``. Nothing here builds geometry (see ``route.py``).
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Mapping
from dataclasses import dataclass

from .smoothing import DEFAULT_TOLERANCE

__all__ = ["SegmentSpec", "RouteSpec", "parse_route", "parse_angle", "SEGMENT_FIELDS", "ROUTE_KEYS"]

# type -> (required fields, optional fields); every type also takes SEGMENT_COMMON.
SEGMENT_FIELDS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "line": (("length",), ()),
    "clothoid": (("length", "curvature_start", "curvature_end"), ()),
    "arc": (("radius", "angle"), ()),
    "sine": (("amplitude", "period"), ("cycles",)),
}
SEGMENT_COMMON = ("gamma", "speed_limit", "friction")
ROUTE_KEYS = ("start", "heading", "gamma", "speed_limit", "friction", "start_speed", "end_speed",
              "segment", "waypoints", "heading_end", "tolerance")

_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}


@dataclass(frozen=True)
class SegmentSpec:
    """One ``[[route.segment]]`` as read: ``values`` in m, 1/m and rad;
    ``gamma`` (rad), ``speed_limit`` (m/s of H), ``friction`` (-); ``None`` where not given."""

    index: int
    type: str
    values: dict
    gamma: float | None
    speed_limit: float | None
    friction: float | None

    @property
    def where(self) -> str:
        return f"route.segment[{self.index}] ({self.type})"


@dataclass(frozen=True)
class RouteSpec:
    """The ``[route]`` table as read: either ``segments`` or ``waypoints`` ((n, 2) list, m).

    ``start`` (m; [0, 0] when a segment route gives none, listed in ``defaults``),
    ``heading``/``heading_end`` (rad or None; a segment route must give ``heading``),
    ``gamma`` (rad), ``speed_limit`` (m/s), ``friction`` (-): route-wide defaults or None;
    ``start_speed``, ``end_speed`` (m/s of H); ``tolerance`` (m) of a waypoint fit (how far
    the path may run from the straight lines between the waypoints, default 1 cm).
    """

    start: tuple[float, float]
    heading: float | None
    heading_end: float | None
    segments: tuple[SegmentSpec, ...]
    waypoints: list | None
    tolerance: float
    gamma: float | None
    speed_limit: float | None
    friction: float | None
    start_speed: float
    end_speed: float
    defaults: tuple[str, ...] = ()


def _angle_node(node, text: str, where: str) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
            and not isinstance(node.value, bool):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id == "pi":
        return math.pi
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = _angle_node(node.operand, text, where)
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
        left, right = _angle_node(node.left, text, where), _angle_node(node.right, text, where)
        if isinstance(node.op, ast.Div) and right == 0:
            raise ValueError(f"{where} divides by zero: {text!r}")
        return _OPS[type(node.op)](left, right)
    raise ValueError(f"{where} must be an angle such as 0.5, \"pi/3\" or \"30 deg\", got {text!r}")


def parse_angle(value, where: str = "angle") -> float:
    """An angle in rad from a number or a string such as ``"pi/3"``, ``"-pi/24"``, ``"30 deg"``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"{where} must be an angle (a number in rad or a string like \"pi/3\"), "
                         f"got {value!r}")
    if isinstance(value, str):
        text = value.strip()
        scale = 1.0
        if text.endswith("deg"):
            text, scale = text[:-3].strip(), math.pi / 180
        if not text or len(text) > 100:
            raise ValueError(f"{where} must be an angle such as \"pi/3\", got {value!r}")
        try:
            tree = ast.parse(text, mode="eval")
        except SyntaxError:
            raise ValueError(f"{where} must be an angle such as 0.5, \"pi/3\" or \"30 deg\", "
                             f"got {value!r}") from None
        value_f = scale * _angle_node(tree.body, value, where)
    else:
        value_f = float(value)
    if not math.isfinite(value_f):
        raise ValueError(f"{where} must be finite, got {value!r}")
    return value_f


def _turn(value, where: str) -> float:
    """A heading or an arc's angle (rad, ``parse_angle``): a bare whole number beyond a full turn
    is refused, since it reads as degrees (``angle = 90``: 14.3 turns); in words, or a number a
    program computed (``5 * math.pi``), it is taken."""
    angle = parse_angle(value, where)
    if not isinstance(value, str) and float(value).is_integer() and abs(angle) > 2 * math.pi:
        turns = abs(angle) / (2 * math.pi)
        raise ValueError(f"{where} is {value!r} rad, {turns:.3g} full turns: for degrees write "
                         f"\"{value:g} deg\" (more than a full turn in words: \"720 deg\" or \"4*pi\")")
    return angle


def _number(value, where: str, unit: str, rule: str = "finite") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where} must be a number ({unit}), got {value!r}")
    x = float(value)
    ok = {"finite": math.isfinite(x), "positive": math.isfinite(x) and x > 0,
          "non-negative": math.isfinite(x) and x >= 0, "non-zero": math.isfinite(x) and x != 0}[rule]
    if not ok:
        raise ValueError(f"{where} must be {rule} ({unit}), got {value!r}")
    return x


def _gamma(value, where: str) -> float:
    g = parse_angle(value, where)
    if not abs(g) < math.pi / 2:
        raise ValueError(f"{where} must lie in (-pi/2, pi/2) rad, got {value!r}")
    return g


def _common(table: Mapping, where: str) -> tuple:
    g = _gamma(table["gamma"], f"{where}: gamma") if "gamma" in table else None
    v = _number(table["speed_limit"], f"{where}: speed_limit", "m/s", "positive") \
        if "speed_limit" in table else None
    mu = _number(table["friction"], f"{where}: friction", "-", "positive") if "friction" in table else None
    return g, v, mu


def _segment(index: int, table) -> SegmentSpec:
    if not isinstance(table, Mapping):
        raise ValueError(f"route.segment[{index}]: must be a table ([[route.segment]]), got {table!r}")
    kind = table.get("type")
    if kind is None:
        raise ValueError(f"route.segment[{index}]: missing field 'type' "
                         f"(one of {', '.join(sorted(SEGMENT_FIELDS))})")
    if kind not in SEGMENT_FIELDS:
        raise ValueError(f"route.segment[{index}] ({kind}): unknown type; "
                         f"expected one of {', '.join(sorted(SEGMENT_FIELDS))}")
    where = f"route.segment[{index}] ({kind})"
    required, optional = SEGMENT_FIELDS[kind]
    for key in table:
        if key != "type" and key not in required + optional + SEGMENT_COMMON:
            raise ValueError(f"{where}: unknown key {key!r}; "
                             f"a {kind} takes {', '.join(required + optional + SEGMENT_COMMON)}")
    for key in required:
        if key not in table:
            raise ValueError(f"{where}: missing field {key!r}")
    values: dict[str, float] = {}
    if kind in ("line", "clothoid"):
        values["length"] = _number(table["length"], f"{where}: length", "m", "positive")
    if kind == "clothoid":
        for key in ("curvature_start", "curvature_end"):
            values[key] = _number(table[key], f"{where}: {key}", "1/m")
    if kind == "arc":
        values["radius"] = _number(table["radius"], f"{where}: radius", "m", "positive")
        values["angle"] = _turn(table["angle"], f"{where}: angle")
        if values["angle"] == 0:
            raise ValueError(f"{where}: angle must be non-zero (rad), got {table['angle']!r}")
    if kind == "sine":
        values["amplitude"] = _number(table["amplitude"], f"{where}: amplitude", "m", "non-zero")
        values["period"] = _number(table["period"], f"{where}: period", "m", "positive")
        cycles = _number(table.get("cycles", 1.0), f"{where}: cycles", "-", "positive")
        if abs(2 * cycles - round(2 * cycles)) > 1e-9:
            raise ValueError(f"{where}: cycles must be a multiple of 1/2, got {cycles!r}: a sine is "
                             "joined at its inflection points only")
        values["cycles"] = cycles
    return SegmentSpec(index, kind, values, *_common(table, where))


def parse_route(data: Mapping) -> RouteSpec:
    """Check the ``[route]`` table (a mapping as TOML gives it) and read it."""
    if not isinstance(data, Mapping):
        raise ValueError(f"route: must be a table ([route]), got {data!r}")
    for key in data:
        if key not in ROUTE_KEYS:
            raise ValueError(f"route: unknown key {key!r}; [route] takes {', '.join(ROUTE_KEYS)}")
    has_segments, has_waypoints = "segment" in data, "waypoints" in data
    if has_segments and has_waypoints:
        raise ValueError("route: give segments ([[route.segment]]) or waypoints, not both")
    if not (has_segments or has_waypoints):
        raise ValueError("route: a zero-length route: give [[route.segment]] blocks or waypoints")
    start = data.get("start", [0.0, 0.0])
    if has_waypoints and "start" in data:
        raise ValueError("route: start: a waypoint route starts at its first waypoint; leave start out")
    if not (isinstance(start, (list, tuple)) and len(start) == 2):
        raise ValueError(f"route: start must be [x, y] in m, got {start!r}")
    start = tuple(_number(v, f"route: start[{i}]", "m") for i, v in enumerate(start))
    heading = _turn(data["heading"], "route: heading") if "heading" in data else None
    heading_end = _turn(data["heading_end"], "route: heading_end") if "heading_end" in data else None
    if has_segments and "heading_end" in data:
        raise ValueError("route: heading_end is for waypoints; a segment route ends where its segments do")
    if has_segments and "tolerance" in data:
        raise ValueError("route: tolerance is for waypoints")
    tolerance = _number(data.get("tolerance", DEFAULT_TOLERANCE), "route: tolerance", "m")
    if not tolerance > 0:
        raise ValueError(f"route: tolerance must be positive (m: how far the path may run from the straight "
                         f"lines between the waypoints; a smooth path cannot follow their corners "
                         f"exactly), got {data['tolerance']!r}")
    segments: tuple[SegmentSpec, ...] = ()
    waypoints = None
    if has_segments:
        blocks = data["segment"]
        if not isinstance(blocks, list):
            raise ValueError("route: segment must be an array of tables ([[route.segment]])")
        if not blocks:
            raise ValueError("route: a zero-length route: no [[route.segment]] blocks")
        segments = tuple(_segment(i, table) for i, table in enumerate(blocks))
    else:
        waypoints = data["waypoints"]
        if not isinstance(waypoints, list):
            raise ValueError(f"route: waypoints must be a list of [x, y] points in m, got {waypoints!r}")
        for i, point in enumerate(waypoints):
            if not (isinstance(point, (list, tuple)) and len(point) == 2):
                raise ValueError(f"route.waypoints[{i}]: must be [x, y] in m, got {point!r}")
            for j, v in enumerate(point):
                _number(v, f"route.waypoints[{i}][{j}]", "m")
    speeds = [_number(data.get(k, 0.0), f"route: {k}", "m/s", "non-negative")
              for k in ("start_speed", "end_speed")]
    g, v, mu = _common(data, "route")
    if has_segments and heading is None:  # last: every other fault is named first
        raise ValueError("route: missing heading: give the direction of the first segment (rad, or a string "
                         "such as \"30 deg\"; 0 is along +x, which on a grade is straight up the slope)")
    defaults = ("start",) if has_segments and "start" not in data else ()
    return RouteSpec(start, heading, heading_end, segments, waypoints, tolerance, g, v, mu, *speeds,
                     defaults=defaults)

"""Route files: the schema, the per-segment attributes, the examples, and every
bad input refused with a one-line ValueError naming the segment and the field."""

import json
import math
from pathlib import Path as FilePath

import numpy as np
import pytest

from twr_opt import RobotParams
from twr_opt.ocp import PathDynamics
from twr_opt.ocp.path_model import path_nodes
from twr_opt.path import PathTracking, Route
from twr_opt.path.route_file import parse_angle

ROUTES = FilePath(__file__).resolve().parents[1] / "examples" / "routes"

SCHEMA = """
[route]
start = [0.0, 0.0]
heading = "0"
gamma = "pi/24"

[[route.segment]]
type = "line"
length = 1.0

[[route.segment]]
type = "clothoid"
length = 0.6
curvature_start = 0.0
curvature_end = 1.25

[[route.segment]]
type = "arc"
radius = 0.8
angle = "pi/3"

[[route.segment]]
type = "sine"
amplitude = 1.0
period = 2.45
cycles = 1
"""


def write(tmp_path, text: str) -> FilePath:
    path = tmp_path / "route.toml"
    path.write_text(text)
    return path


def test_the_brief_schema_reads_and_chains(tmp_path):
    route = Route.from_toml(write(tmp_path, SCHEMA), track_offset=None)
    assert route.kinds == ("line", "clothoid", "arc", "sine")
    assert route.gammas == pytest.approx((math.pi / 24,) * 4)
    assert route.speed_limits == (None,) * 4 and route.frictions == (None,) * 4
    assert (route.start_speed, route.end_speed) == (0.0, 0.0)
    # Each segment starts with the heading the last ended with: clothoid 0.6 * 1.25 / 2,
    # then the arc's pi/3; the sine starts tangent at its inflection.
    turn = 0.6 * 1.25 / 2
    theta = route.sample(route.breakpoints)["theta"]
    assert theta[:4] == pytest.approx([0.0, 0.0, turn, turn + math.pi / 3], abs=1e-13)
    assert theta[4] == pytest.approx(turn + math.pi / 3, abs=1e-13)  # a whole cycle ends as it began
    # p is arc length on line, clothoid and arc; the joints of a clothoid and an arc of the same
    # curvature are no jump, the arc (1/0.8) after the clothoid's 1.25 is none either.
    assert route.breakpoints[:4] == pytest.approx([0.0, 1.0, 1.6, 1.6 + 0.8 * math.pi / 3])
    assert [j.p for j in route.curvature_jumps] == pytest.approx([route.breakpoints[3]])  # arc -> sine
    assert route.curvature_max == pytest.approx(1.0 * (2 * math.pi / 2.45) ** 2, rel=1e-9)


def test_a_route_is_a_path_for_tracking_and_the_optimiser():
    route = Route.from_toml(ROUTES / "corridor_corner.toml")
    dyn = PathDynamics(PathTracking(route, RobotParams.paper(), "dragging"), samples=2001)
    nodes = path_nodes(route.breakpoints, 20)
    assert set(route.breakpoints) <= set(nodes)
    out = dyn.evaluate(nodes, np.full(nodes.size, 0.3), np.zeros(nodes.size), 0.0,
                       RobotParams.paper().vector())
    assert np.all(np.isfinite(out["M1"])) and np.all(out["v_A"] > 0)


def test_per_segment_grade_speed_friction_and_boundary_speeds(tmp_path):
    route = Route.from_toml(ROUTES / "ramp.toml")
    assert route.gammas == pytest.approx((math.radians(5.0), 0.0, 0.0, 0.0, 0.0))
    assert route.speed_limits == (0.5, None, None, None, None)
    assert route.frictions == (0.6, None, None, None, None)
    assert route.segment_at(route.breakpoints).tolist() == [0, 1, 2, 3, 4, 4]
    text = SCHEMA.replace('gamma = "pi/24"', 'gamma = 0.1\nspeed_limit = 0.8\nstart_speed = 0.2\n'
                          'end_speed = 0.3').replace('type = "arc"', 'type = "arc"\ngamma = "-pi/48"\n'
                                                     'speed_limit = 0.25\nfriction = 0.4')
    route = Route.from_toml(write(tmp_path, text), track_offset=None)
    assert route.gammas == pytest.approx((0.1, 0.1, -math.pi / 48, 0.1))
    assert route.speed_limits == (0.8, 0.8, 0.25, 0.8)
    assert route.frictions == (None, None, 0.4, None)
    assert (route.start_speed, route.end_speed) == (0.2, 0.3)


def test_as_dict_is_the_route_as_read_with_length_and_peak_curvature():
    route = Route.from_toml(ROUTES / "corridor_corner.toml")
    d = json.loads(json.dumps(route.as_dict()))
    assert d["segment"][2] == {"type": "arc", "radius": 0.6, "angle": "pi/2 - 2/3", "speed_limit": 0.4}
    length = 1.5 + 0.4 + 0.6 * (math.pi / 2 - 2 / 3) + 0.4 + 1.5
    assert d["length"] == pytest.approx(length, rel=1e-14)
    assert d["curvature_max"] == pytest.approx(1 / 0.6, rel=1e-12)
    assert d["trackability"]["d"] == 0.27 and d["curvature_jumps"] == []
    assert route.spec["type"] == "route"


@pytest.mark.parametrize("name", ["paper", "corridor_corner", "s_bend", "ramp"])
def test_examples_pass_the_trackability_check_and_are_g2(name):
    route = Route.from_toml(ROUTES / f"{name}.toml", track_offset=0.27)
    assert route.trackability.angle_deg < route.trackability.limit_deg
    assert not route.curvature_jumps


def test_corridor_corner_and_s_bend_end_where_their_geometry_says():
    corner = Route.from_toml(ROUTES / "corridor_corner.toml")
    g = corner.sample(corner.p_end)
    assert g["theta"][0] == pytest.approx(math.pi / 2, abs=1e-13)
    assert g["P"][0, 0] == pytest.approx(g["P"][0, 1], abs=1e-13)  # symmetric about the diagonal
    bend = Route.from_toml(ROUTES / "s_bend.toml")
    assert bend.sample(bend.p_end)["theta"][0] == pytest.approx(0.0, abs=1e-13)
    assert bend.end[1] > 0.8  # the aisle shifts sideways


@pytest.mark.parametrize("text, expected", [
    ("0.5", 0.5), ("pi/3", math.pi / 3), ("-pi/24", -math.pi / 24), ("2*pi/3", 2 * math.pi / 3),
    (" -(pi/4 - 0.3/0.7) ", -(math.pi / 4 - 0.3 / 0.7)), ("30 deg", math.pi / 6), (1, 1.0)])
def test_angles_parse(text, expected):
    assert parse_angle(text) == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize("text", ["__import__('os')", "pi/0", "pi**2", "abs(1)", "1e999", "", "pi pi", True])
def test_angles_refused_never_evaluated(text):
    with pytest.raises(ValueError, match="heading"):
        parse_angle(text, "heading")


LINE = {"type": "line", "length": 1.0}
SINE = {"type": "sine", "amplitude": 1.0, "period": 2.0}
BAD = [  # (route table, the substrings the message must hold)
    ({"segment": [LINE, {"type": "spiral", "length": 1.0}]}, ["route.segment[1] (spiral)", "type"]),
    ({"segment": [{"length": 1.0}]}, ["route.segment[0]", "'type'"]),
    ({"segment": [{"type": "line", "lenght": 1.0}]}, ["route.segment[0] (line)", "'lenght'"]),
    ({"segment": [{"type": "line"}]}, ["route.segment[0] (line)", "missing", "'length'"]),
    ({"segment": [LINE, {"type": "line", "length": 0.0}]}, ["route.segment[1] (line)", "length"]),
    ({"segment": [{"type": "clothoid", "length": -0.5, "curvature_start": 0, "curvature_end": 1}]},
     ["route.segment[0] (clothoid)", "length"]),
    ({"segment": [{"type": "clothoid", "length": 0.5, "curvature_start": 0, "curvature_end": math.nan}]},
     ["route.segment[0] (clothoid)", "curvature_end"]),
    ({"segment": [LINE, {"type": "arc", "radius": -0.8, "angle": 1}]}, ["route.segment[1] (arc)", "radius"]),
    ({"segment": [{"type": "arc", "radius": 0.8, "angle": 0}]}, ["route.segment[0] (arc)", "angle"]),
    ({"segment": [{"type": "arc", "radius": 0.8}]}, ["route.segment[0] (arc)", "'angle'"]),
    ({"segment": [{"type": "arc", "radius": 0.8, "angle": "pi/x"}]}, ["route.segment[0] (arc)", "angle"]),
    ({"segment": [{"type": "arc", "radius": "0.8", "angle": 1}]}, ["route.segment[0] (arc)", "radius"]),
    ({"segment": [{"type": "sine", "amplitude": 1.0, "period": 2.0, "cycles": 0.75}]},
     ["route.segment[0] (sine)", "cycles", "inflection"]),
    ({"segment": [SINE | {"amplitude": 0.0}]}, ["route.segment[0] (sine)", "amplitude"]),
    ({"segment": [SINE | {"period": math.inf}]}, ["route.segment[0] (sine)", "period"]),
    ({"segment": [LINE, LINE | {"gamma": "pi/2"}]}, ["route.segment[1] (line)", "gamma"]),
    ({"segment": [LINE | {"speed_limit": 0}]}, ["route.segment[0] (line)", "speed_limit"]),
    ({"segment": [LINE | {"friction": -0.2}]}, ["route.segment[0] (line)", "friction"]),
    ({"segment": [LINE], "end_speed": -1.0}, ["route", "end_speed"]),
    ({"segment": [LINE], "heding": 0.0}, ["route", "'heding'"]),
    ({"segment": [LINE], "start": [0.0]}, ["route", "start"]),
    ({"segment": [LINE], "heading": math.nan}, ["route", "heading"]),
    ({"segment": []}, ["route", "zero-length"]),
    ({"start": [0.0, 0.0]}, ["route", "zero-length"]),
    ({"segment": [LINE], "waypoints": [[0, 0], [1, 0]]}, ["route", "not both"]),
    ({"waypoints": [[0.0, 0.0]]}, ["waypoints", "at least two"]),
    ({"waypoints": [[0.0, 0.0], [1.0]]}, ["route.waypoints[1]"]),
    ({"waypoints": [[0.0, 0.0], [1.0, math.nan]]}, ["route.waypoints[1][1]"]),
]


@pytest.mark.parametrize("table, parts", BAD)
def test_bad_input_is_one_line_naming_segment_and_field(table, parts):
    with pytest.raises(ValueError) as info:
        Route.from_dict(table, track_offset=None)
    message = str(info.value)
    assert "\n" not in message
    for part in parts:
        assert part in message, (part, message)



ARC90 = {"type": "arc", "radius": 0.6, "angle": 90}


@pytest.mark.parametrize("table, where, hint", [
    ({"heading": 90, "segment": [LINE]}, "route: heading", '"90 deg"'),
    ({"heading": 0.0, "segment": [LINE, ARC90]}, "route.segment[1] (arc): angle", '"90 deg"'),
    ({"heading": 0.0, "segment": [ARC90 | {"angle": -135.0}]}, "route.segment[0] (arc): angle", '"-135 deg"'),
    ({"waypoints": [[0, 0], [1, 0]], "heading_end": 45}, "route: heading_end", '"45 deg"')])
def test_a_bare_angle_beyond_a_full_turn_is_refused_as_degrees(table, where, hint):
    """An arc's angle = 90 was built as 90 rad: 14.3 turns of a 0.6 m circle, 54 m of route and
    a 163 s run of the paper's motion; heading = 90 as 116.6 deg."""
    with pytest.raises(ValueError) as info:
        Route.from_dict(table, track_offset=None)
    message = str(info.value)
    assert where in message and hint in message and "\n" not in message, message


def test_an_angle_beyond_a_full_turn_in_words_or_computed_is_taken():
    twice = Route.from_dict({"heading": "450 deg", "segment": [ARC90 | {"angle": "4*pi"}]}, track_offset=None)
    assert twice.length == pytest.approx(0.6 * 4 * math.pi, rel=1e-9)
    assert Route.from_dict({"heading": 6.0, "segment": [ARC90 | {"angle": -6.0}]}, track_offset=None).length \
        == pytest.approx(3.6, rel=1e-9)
    computed = Route.from_dict({"heading": 0.0, "segment": [ARC90 | {"angle": 5 * math.pi}]},
                               track_offset=None)
    assert computed.length == pytest.approx(0.6 * 5 * math.pi, rel=1e-9)

def test_bad_files_name_the_file(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        Route.from_toml(tmp_path / "missing.toml")
    path = write(tmp_path, "[route\n")
    with pytest.raises(ValueError, match="not valid TOML"):
        Route.from_toml(path)
    path = write(tmp_path, SCHEMA + "\n[extra]\nx = 1\n")
    with pytest.raises(ValueError, match="'extra'"):
        Route.from_toml(path)
    path = write(tmp_path, SCHEMA.replace("radius = 0.8", "radius = -0.8"))
    with pytest.raises(ValueError, match=r"route\.toml: route\.segment\[2\] \(arc\): radius"):
        Route.from_toml(path, track_offset=None)
    path = write(tmp_path, SCHEMA.replace("curvature_end = 1.25", "curvature_end = nan"))
    with pytest.raises(ValueError, match=r"route\.segment\[1\] \(clothoid\): curvature_end"):
        Route.from_toml(path, track_offset=None)


def test_a_route_from_ready_segments():
    from twr_opt.path import Clothoid, Line
    segments = [Line((0.0, 0.0), 0.0, 1.0, 1.0), Clothoid((1.0, 0.0), 0.0, 0.5, 0.0, 1.0)]
    route = Route(segments, gammas=[0.1, None])
    assert route.kinds == ("line", "clothoid") and route.gammas == (0.1, None)
    assert route.speed_limits == (None, None) and route.length == pytest.approx(1.5, rel=1e-15)
    with pytest.raises(ValueError, match="gammas has 1 entries for 2 segments"):
        Route(segments, gammas=[0.1])
    with pytest.raises(ValueError, match="end_speed"):
        Route(segments, end_speed=-0.1)


@pytest.mark.parametrize("segments,message", [
    ([{"type": "line", "length": 1.0}, {"type": "arc", "radius": 0.5, "angle": 1e-6}],
     r"route.segment\[1\] \(arc\): 5e-07 m long, below the 0.001 m"),  # it took CVODES minutes
    ([{"type": "line", "length": 1e-9}], r"route.segment\[0\] \(line\): 1e-09 m long"),
    ([{"type": "line", "length": 1e9}], r"route: 1e\+09 m long, above the 5000 m"),  # 3.6 TiB asked
])
def test_a_segment_too_short_or_a_route_too_long_is_refused_at_once(segments, message):
    with pytest.raises(ValueError, match=message):
        Route.from_dict({"start": [0.0, 0.0], "heading": "0", "segment": segments})

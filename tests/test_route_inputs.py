"""What a designer's route input promises and what it refuses: a start or end speed above
the speed limit where it applies is refused before any solve; a segment route names its
heading, and a start left to its default is recorded."""

import contextlib
import io
import json
import math

import pytest

from twr_opt.cli import main
from twr_opt.output.records import route_record
from twr_opt.path import Route

LINE = {"type": "line", "length": 1.0}


def cli(args):
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(args)
    return code, stdout.getvalue(), stderr.getvalue()


# ---------------------------------------------------------------- end speeds and speed limits
@pytest.mark.parametrize("table, parts", [
    ({"start_speed": 1.0, "segment": [LINE | {"speed_limit": 0.5}, LINE]},
     ["route: start_speed 1 m/s is above the speed_limit of route.segment[0] (line), where the route starts,",
      "0.5 m/s", "lower start_speed or raise that speed_limit"]),
    ({"end_speed": 0.8,
      "segment": [LINE, {"type": "arc", "radius": 1.0, "angle": "pi/4", "speed_limit": 0.3}]},
     ["route: end_speed 0.8 m/s is above the speed_limit of route.segment[1] (arc), where the route ends,",
      "0.3 m/s"]),
    ({"start_speed": 1.0, "speed_limit": 0.5, "segment": [LINE, LINE]},
     ["route: start_speed 1 m/s is above the route's speed_limit 0.5 m/s"]),
])
def test_an_end_speed_above_the_speed_limit_where_it_applies_is_refused(table, parts):
    with pytest.raises(ValueError) as info:
        Route.from_dict({"start": [0.0, 0.0], "heading": 0.0} | table)
    message = str(info.value)
    assert "\n" not in message
    for part in parts:
        assert part in message, (part, message)


def test_end_speeds_at_or_apart_from_a_speed_limit_are_taken():
    at = Route.from_dict({"start": [0.0, 0.0], "heading": 0.0, "start_speed": 0.5, "end_speed": 0.5,
                          "speed_limit": 0.5, "segment": [LINE, LINE]})
    assert (at.start_speed, at.end_speed) == (0.5, 0.5)
    # A slow middle segment: the motion can brake for it.
    middle = Route.from_dict({"start": [0.0, 0.0], "heading": 0.0, "start_speed": 1.0, "end_speed": 1.0,
                              "segment": [LINE, LINE | {"speed_limit": 0.3}, LINE]})
    assert middle.speed_limits == (None, 0.3, None)
    with pytest.raises(ValueError, match=r"end_speed 0\.6 m/s is above the route's speed_limit 0\.5"):
        Route.from_dict({"waypoints": [[0, 0], [1, 0], [2, 0]], "end_speed": 0.6, "speed_limit": 0.5})


def test_the_cli_refuses_a_start_speed_above_the_limit_before_solving(tmp_path):
    path = tmp_path / "fast.toml"
    path.write_text('[route]\nstart = [0.0, 0.0]\nheading = 0.0\ngamma = 0.0\nstart_speed = 1.0\n'
                    '[[route.segment]]\ntype = "line"\nlength = 3.0\nspeed_limit = 0.5\n')
    out = tmp_path / "o"
    code, _, stderr = cli(["optimize", "--objective", "min-time", "--layout", "dragging",
                           "--route", str(path), "--no-figures", "--out", str(out)])
    assert code == 2 and stderr.count("\n") == 1 and not (out / "summary.json").exists()
    assert "start_speed 1 m/s is above the route's speed_limit 0.5 m/s" in stderr
    assert "IPOPT" not in stderr


# ---------------------------------------------------------------- heading and start
def test_a_segment_route_without_a_heading_is_refused(tmp_path):
    with pytest.raises(ValueError) as info:
        Route.from_dict({"start": [0.0, 0.0], "gamma": "5 deg", "segment": [LINE]})
    message = str(info.value)
    assert message.startswith("route: missing heading:") and "straight up the slope" in message
    assert "\n" not in message
    path = tmp_path / "r.toml"
    path.write_text('[route]\ngamma = "5 deg"\n[[route.segment]]\ntype = "line"\nlength = 2.0\n')
    code, _, stderr = cli(["optimize", "--objective", "min-time", "--layout", "dragging",
                           "--route", str(path), "--no-figures", "--out", str(tmp_path / "o")])
    assert code == 2 and stderr.count("\n") == 1 and "missing heading" in stderr


def test_other_faults_are_named_before_a_missing_heading():
    with pytest.raises(ValueError, match=r"route\.segment\[0\] \(line\): length"):
        Route.from_dict({"segment": [{"type": "line", "length": -1.0}]})


def test_a_start_left_out_is_the_origin_and_recorded_as_a_default():
    route = Route.from_dict({"heading": "30 deg", "segment": [LINE]})
    record = route_record(route)
    assert record["defaults"] == {"start": [0.0, 0.0]} and record["start_position"] == [0.0, 0.0]
    assert record["start_heading"] == pytest.approx(math.pi / 6, abs=1e-14)
    assert route.end == pytest.approx([math.cos(math.pi / 6), 0.5], abs=1e-12)
    given = route_record(Route.from_dict({"start": [1.0, -2.0], "heading": -1.0, "segment": [LINE]}))
    assert "defaults" not in given and given["start_position"] == pytest.approx([1.0, -2.0], abs=1e-15)
    assert given["start_heading"] == pytest.approx(-1.0, abs=1e-14)
    json.dumps(record)  # it goes into summary.json


def test_a_waypoint_route_without_a_heading_starts_along_its_spline():
    # No default there: the natural end's tangent, recorded as built.
    route = Route.from_dict({"waypoints": [[0, 0], [1, 1], [2, 2.0]]})
    record = route_record(route)
    assert "defaults" not in record and record["start_position"] == [0.0, 0.0]
    assert record["start_heading"] == pytest.approx(math.pi / 4, abs=1e-12)

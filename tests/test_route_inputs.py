"""What a designer's route input promises and what it refuses: a start or end speed above
the speed limit where it applies is refused before any solve."""

import contextlib
import io

import pytest

from twr_opt.cli import main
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

"""What a designer's route input promises and what it refuses: a waypoint fit keeps within
its tolerance of the straight lines between the waypoints (measured densely, not at the
waypoints only) or is refused with the place; a start or end speed above the speed limit
where it applies is refused before any solve; a segment route names its heading, and a
start left to its default is recorded."""

import contextlib
import io
import json
import math
from pathlib import Path as FilePath

import numpy as np
import pytest
from scipy.spatial import cKDTree

from twr_opt.cli import main
from twr_opt.output.records import route_record
from twr_opt.path import Route
from twr_opt.path.smoothing import fit_waypoints

ROUTES = FilePath(__file__).resolve().parents[1] / "examples" / "routes"
L_POINTS = [[0, 0], [1, 0], [2, 0], [2, 1], [2, 2]]  # a straight aisle, a 90 deg turn, an aisle
LINE = {"type": "line", "length": 1.0}


def cli(args):
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(args)
    return code, stdout.getvalue(), stderr.getvalue()


def write_csv(path, points):
    path.write_text("x,y\n" + "".join(f"{float(x)!r},{float(y)!r}\n" for x, y in points))
    return path


def polyline_distance(X, P):
    """Exact distance of the points X (m, 2) from the polyline through P (n, 2)."""
    best = np.full(len(X), np.inf)
    for a, b in zip(P[:-1], P[1:], strict=True):
        ab = b - a
        t = np.clip((X - a) @ ab / (ab @ ab), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(X - (a + t[:, None] * ab), axis=1))
    return best


def true_deviation(route, P, step=5e-5):
    """The two-sided distance between the route and the polyline through P, by brute force:
    the route sampled every ``step`` in p against the exact polyline, and the polyline sampled
    every ``step`` against the nearest of the route's samples."""
    P = np.asarray(P, dtype=float)
    curve = route.sample(np.linspace(0.0, route.p_end, int(route.p_end / step) + 1))["P"]
    out = polyline_distance(curve, P).max()
    for a, b in zip(P[:-1], P[1:], strict=True):
        t = np.linspace(0.0, 1.0, int(np.linalg.norm(b - a) / step) + 1)[:, None]
        out = max(out, cKDTree(curve).query(a + t * (b - a))[0].max())
    return float(out)


# ---------------------------------------------------------------- waypoint fits
def test_the_sparse_l_is_refused_with_the_place_the_amount_and_what_to_do(tmp_path):
    path = write_csv(tmp_path / "L.csv", L_POINTS)
    with pytest.raises(ValueError) as info:
        Route.from_csv(path)
    message = str(info.value)
    assert "\n" not in message
    for part in ("L.csv: waypoints:", "between waypoints[1] and waypoints[2]", "runs 8.6 cm",
                 "y = -0.086 m", "tolerance of 1 cm", "90 deg turn at waypoints[2]", "more waypoints",
                 "segments (line, clothoid, arc)", "larger tolerance", "--route-tolerance for a CSV"):
        assert part in message, (part, message)


def test_route_tolerance_sets_a_csv_fit_s_tolerance_on_the_command_line(tmp_path):
    """The sparse L runs 8.6 cm off its aisle: refused at the default 1 cm, fitted under
    --route-tolerance 0.1 (its dense deviation, brute force, within 10 cm), and the route in
    summary.json records the tolerance; on a route file the option is refused."""
    path = write_csv(tmp_path / "L.csv", L_POINTS)
    base = ["paper", "--layout", "dragging", "--gamma", "0", "--samples", "101", "--no-figures"]
    code, _, stderr = cli([*base, "--route", str(path), "--out", str(tmp_path / "a")])
    assert code == 2 and "runs 8.6 cm" in stderr and not (tmp_path / "a").exists()
    code, _, stderr = cli([*base, "--route", str(path), "--route-tolerance", "0.1",
                           "--out", str(tmp_path / "b")])
    assert code in (0, 1), stderr
    route = json.loads((tmp_path / "b" / "summary.json").read_text())["route"]
    assert route["tolerance"] == 0.1 and 0.08 < route["max_deviation"] <= 0.1
    reference = true_deviation(Route.from_csv(path, tolerance=0.1), np.array(L_POINTS, dtype=float))
    assert route["max_deviation"] == pytest.approx(reference, abs=2e-5)
    code, _, stderr = cli([*base, "--route", str(path), "--route-tolerance", "0",
                           "--out", str(tmp_path / "c")])
    assert code == 2 and stderr.count("\n") == 1 and "--route-tolerance" in stderr, stderr
    corner = str(ROUTES / "corridor_corner.toml")
    for bad in (["--route-tolerance", "0.1", "--route", corner], ["--route-tolerance", "0.1"]):
        code, _, stderr = cli([*base, *bad, "--out", str(tmp_path / "c")])
        assert code == 2 and stderr.count("\n") == 1 and "--route-tolerance applies to" in stderr, stderr


def test_a_csv_theta_clamps_the_ends_and_an_unknown_column_is_refused(tmp_path):
    """theta of the first and last waypoint is the path's heading at the ends (the same fit as
    from_waypoints with those headings, not the natural ends); a column the reader does not know
    is refused in one line naming the ones it takes."""
    points = [[0, 0], [0.5, 0.1], [1.0, 0.3], [1.5, 0.6], [2.0, 1.0]]
    theta = [0.3, 0.4, 0.5, 0.6, 0.75]
    path = tmp_path / "poses.csv"
    rows = "".join(f"{x},{y},{t}\n" for (x, y), t in zip(points, theta, strict=True))
    path.write_text("x,y,theta\n" + rows)
    route = Route.from_csv(path, tolerance=0.05)
    assert route.sample([0.0, route.p_end])["theta"] == pytest.approx([0.3, 0.75], abs=1e-12)
    same = Route.from_waypoints(points, 0.3, 0.75, tolerance=0.05)
    assert np.max(np.abs(route.sample(route.breakpoints)["P"] - same.sample(same.breakpoints)["P"])) < 1e-14
    natural = Route.from_csv(write_csv(tmp_path / "xy.csv", points), tolerance=0.05)
    assert abs(natural.sample([0.0])["theta"][0] - 0.3) > 0.01  # without theta: the natural end
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,heading\n0,0,0\n1,0,0\n2,0,0\n")
    with pytest.raises(ValueError, match=r"bad.csv: unknown column 'heading': a waypoint CSV takes "
                                         r"columns x, y \(m\), and optionally theta"):
        Route.from_csv(bad)


def test_the_cli_refuses_the_sparse_l_in_one_line_and_writes_nothing(tmp_path):
    path = write_csv(tmp_path / "L.csv", L_POINTS)
    out = tmp_path / "o"
    code, _, stderr = cli(["optimize", "--objective", "min-time", "--layout", "dragging", "--gamma", "0",
                           "--route", str(path), "--no-figures", "--out", str(out)])
    assert code == 2 and stderr.count("\n") == 1 and "Traceback" not in stderr
    assert stderr.startswith("twr-opt optimize: error: ") and "8.6 cm" in stderr
    assert not (out / "summary.json").exists()


def test_an_accepted_fit_reports_its_true_deviation_between_the_waypoints():
    # With a tolerance of 10 cm the L is taken, knots at every waypoint: the spline passes
    # through all five (its deviation at the waypoints is 0), yet swings 8.58 cm below the
    # straight aisle before the turn. That is what the route reports, and where.
    route = Route.from_dict({"waypoints": L_POINTS, "tolerance": 0.1})
    assert route.fit.knots == (0, 1, 2, 3, 4) and np.max(route.fit.deviation) < 1e-12
    reference = true_deviation(route, L_POINTS)
    assert reference == pytest.approx(0.08583, abs=1e-5)
    assert route.fit.max_deviation == pytest.approx(reference, abs=2e-6)
    record = route_record(route)
    assert record["max_deviation"] == route.fit.max_deviation and record["tolerance"] == 0.1
    x, y = record["max_deviation_at"]
    assert 1.0 < x < 2.0 and y == pytest.approx(-0.0858, abs=2e-4)  # on the aisle, below it


def test_a_corner_cut_counts_from_the_corner():
    # Knots at the ends and the corner of an L with longer legs: the spline passes the corner
    # but runs off the straight legs; a thinned fit that skips the corner would cut it by far
    # more. Whatever the fit, the reported deviation is the brute-force two-sided distance.
    points = [[0, 0], [0.5, 0], [1.0, 0], [1.5, 0], [2.0, 0], [2.0, 0.5], [2.0, 1.0], [2.0, 1.5], [2.0, 2.0]]
    route = Route.from_waypoints(points, tolerance=0.3, track_offset=None)
    assert route.fit.max_deviation <= 0.3
    assert route.fit.max_deviation == pytest.approx(true_deviation(route, points), abs=2e-6)


def test_a_planner_export_is_within_a_centimetre_everywhere_not_only_at_its_points(tmp_path):
    original = Route.from_toml(ROUTES / "corridor_corner.toml")
    samples = original.sample(np.linspace(0.0, original.p_end, 101))["P"]  # about 5 cm apart
    route = Route.from_csv(write_csv(tmp_path / "corner.csv", samples))
    assert len(route.fit.knots) < len(samples)  # thinned
    reference = true_deviation(route, samples)
    assert 0.001 < reference <= 0.01
    assert route.fit.max_deviation == pytest.approx(reference, abs=2e-6)


def test_the_example_export_reports_its_dense_deviation():
    rows = np.loadtxt(ROUTES / "waypoints.csv", delimiter=",", comments="#", skiprows=3)[:, :2]
    route = Route.from_csv(ROUTES / "waypoints.csv")
    reference = true_deviation(route, rows)
    assert route.fit.max_deviation == pytest.approx(reference, abs=2e-6) and reference <= 0.01
    assert route.fit.max_deviation >= np.max(route.fit.deviation)


def test_waypoints_in_a_route_file_are_held_to_a_centimetre_by_default(tmp_path):
    path = tmp_path / "lane.toml"
    path.write_text('[route]\nwaypoints = [[0, 0], [1, 0], [2, 0.5], [3, 0.5]]\nheading = 0\n'
                    'heading_end = 0\n')
    with pytest.raises(ValueError) as info:
        Route.from_toml(path)
    message = str(info.value)
    assert message.startswith(f"{path}: route.waypoints: between route.waypoints[")
    assert "tolerance of 1 cm" in message and "\n" not in message
    path.write_text(path.read_text() + "tolerance = 0.05\n")
    assert Route.from_toml(path).fit.max_deviation == pytest.approx(0.03796, abs=1e-4)


@pytest.mark.parametrize("tolerance", [0, 0.0, -0.01, math.inf])
def test_a_tolerance_that_is_not_positive_is_refused(tolerance):
    with pytest.raises(ValueError, match=r"^route: tolerance must be") as info:
        Route.from_dict({"waypoints": L_POINTS, "tolerance": tolerance})
    assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match=r"^route: tolerance must be"):
        Route.from_waypoints(L_POINTS, tolerance=tolerance)
    with pytest.raises(ValueError, match=r"^waypoints: tolerance must be a positive number of metres"):
        fit_waypoints(L_POINTS, tolerance=tolerance)


def test_a_tolerance_finer_than_a_millimetre_is_refused():
    # Measured every fifth of the tolerance, a micrometre would take 10^7 samples a metre.
    with pytest.raises(ValueError, match=r"^waypoints: tolerance 1e-06 m is below the 0.001 m"):
        fit_waypoints(L_POINTS, tolerance=1e-6)
    assert fit_waypoints([[0, 0], [1, 0], [3, 0]], tolerance=1e-3).max_deviation < 1e-12


def test_collinear_waypoints_are_their_line():
    route = Route.from_waypoints([[0, 0], [0.7, 0.35], [2.0, 1.0], [3.0, 1.5]])
    assert route.fit.max_deviation < 1e-12 and route.fit.knots == (0, 3)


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

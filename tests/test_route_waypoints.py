"""Waypoints smoothed into a G2 path: continuity at the joints, the pass through
the waypoints, a route rebuilt from its own samples, CSV exports, refusals."""

import math
from pathlib import Path as FilePath

import numpy as np
import pytest

from twr_opt.path import Route
from twr_opt.path.spline import cubic_spline

ROUTES = FilePath(__file__).resolve().parents[1] / "examples" / "routes"
POINTS = np.array([[0.0, 0.0], [1.0, 0.1], [1.8, 0.7], [2.2, 1.6], [3.1, 2.0], [4.0, 1.7]])


def local(seg, t):
    """Position, heading, curvature of a cubic piece at local t, from its coefficients by hand."""
    c = np.array([seg.x, seg.y])
    pos = c @ [1, t, t**2, t**3]
    d1 = c @ [0, 1, 2 * t, 3 * t**2]
    d2 = c @ [0, 0, 2, 6 * t]
    return pos, math.atan2(d1[1], d1[0]), (d1[0] * d2[1] - d1[1] * d2[0]) / np.linalg.norm(d1) ** 3


@pytest.mark.parametrize("heads", [(None, None), (0.0, -0.4), (0.3, None)])
def test_spline_is_g2_at_every_joint_and_passes_through_the_waypoints(heads):
    # The spline itself (these sparse points are too far apart for a fit within 1 cm of
    # their polyline: a knot at every waypoint leaves it 11 cm off, tests/test_route_inputs.py).
    route = Route(cubic_spline(POINTS, *heads))
    segs = route.segments
    assert len(segs) == len(POINTS) - 1 and route.kinds == ("cubic",) * 5
    for k in range(len(segs) - 1):
        a, b = local(segs[k], segs[k].extent), local(segs[k + 1], 0.0)
        assert np.max(np.abs(a[0] - b[0])) < 1e-14
        assert abs(a[1] - b[1]) < 1e-12
        assert abs(a[2] - b[2]) < 1e-10
    assert np.max(np.abs(route.sample(route.breakpoints)["P"] - POINTS)) < 1e-14
    ends = [local(segs[0], 0.0), local(segs[-1], segs[-1].extent)]
    for (_, theta, kappa), head in zip(ends, heads, strict=True):
        if head is None:
            assert abs(kappa) < 1e-12  # a natural end: no curvature
        else:
            assert theta == pytest.approx(head, abs=1e-14)
    assert not route.curvature_jumps
    grid = np.union1d(np.linspace(0.0, route.p_end, 20001), route.breakpoints)  # peaks sit at knots too
    kappa = np.abs(route.sample(grid)["kappa"])
    assert route.curvature_max == pytest.approx(kappa.max(), rel=1e-5)
    assert route.curvature_max >= kappa.max() * (1 - 1e-12)


def test_two_points_are_a_straight_line():
    route = Route.from_waypoints([[0.0, 0.0], [2.0, 1.0]])
    P = route.sample(np.linspace(0.0, route.p_end, 11))["P"]
    assert np.max(np.abs(P[:, 1] - 0.5 * P[:, 0])) < 1e-15
    assert route.length == pytest.approx(math.hypot(2.0, 1.0), rel=1e-14)


def _distance(points: np.ndarray, route: Route, n: int = 20001) -> np.ndarray:
    """Distance (m) of each point to a dense sampling of the route (an upper bound, ~1e-5 m tight)."""
    curve = route.sample(np.linspace(0.0, route.p_end, n))["P"]
    out = np.empty(len(points))
    for i in range(0, len(points), 200):
        block = points[i:i + 200]
        out[i:i + 200] = np.min(np.linalg.norm(block[:, None] - curve[None], axis=2), axis=1)
    return out


@pytest.mark.parametrize("name", ["corridor_corner", "s_bend"])
def test_route_rebuilt_from_its_own_samples_is_the_route_within_tolerance(name):
    original = Route.from_toml(ROUTES / f"{name}.toml")
    samples = original.sample(np.linspace(0.0, original.p_end, 121))["P"]  # 3-4 cm apart
    heads = original.sample([0.0, original.p_end])["theta"]
    rebuilt = Route.from_waypoints(samples, heads[0], heads[1], tolerance=0.01)
    assert len(rebuilt.segments) < len(samples) - 1  # thinned
    assert rebuilt.fit.max_deviation <= 0.01
    dense_original = original.sample(np.linspace(0.0, original.p_end, 801))["P"]
    dense_rebuilt = rebuilt.sample(np.linspace(0.0, rebuilt.p_end, 801))["P"]
    # Both ways (a Hausdorff distance): each curve within the tolerance of the other.
    assert np.max(_distance(dense_original, rebuilt)) <= 0.01
    assert np.max(_distance(dense_rebuilt, original)) <= 0.01
    assert rebuilt.length == pytest.approx(original.length, rel=2e-3)


def test_csv_export_is_fitted_within_a_centimetre():
    route = Route.from_csv(ROUTES / "waypoints.csv")
    rows = np.loadtxt(ROUTES / "waypoints.csv", delimiter=",", comments="#", skiprows=3)
    dist = _distance(rows[:, :2], route)
    assert np.max(dist) <= 0.01 + 1e-5
    # The fit's own measure (closest points by Newton) agrees, and is never the larger.
    assert np.all(route.fit.deviation <= dist + 1e-12) and np.max(dist - route.fit.deviation) < 2e-4
    assert np.max(np.abs(route.sample(route.breakpoints)["P"] - rows[list(route.fit.knots), :2])) < 1e-14
    # The planner's own curvature column against ours (its path is G2, peak 1.2 1/m).
    assert route.curvature_max == pytest.approx(np.max(np.abs(rows[:, 3])), rel=0.1)
    assert route.trackability is not None and route.as_dict()["waypoints"] == len(rows)


def test_waypoints_in_the_route_file(tmp_path):
    path = tmp_path / "w.toml"
    path.write_text('[route]\nwaypoints = [[0, 0], [1, 0], [2, 0.5], [3, 0.5]]\nheading = 0\n'
                    'heading_end = "0"\ngamma = "pi/48"\nend_speed = 0.2\ntolerance = 0.05\n')
    route = Route.from_toml(path)
    knots = np.array([[0, 0], [1, 0], [2, 0.5], [3, 0.5]])
    assert route.fit.knots == (0, 1, 2, 3) and route.fit.tolerance == 0.05
    assert np.max(np.abs(route.sample(route.breakpoints)["P"] - knots)) < 1e-14
    # The spline swings 3.8 cm above the last straight between the waypoints: within 5 cm.
    assert route.fit.max_deviation == pytest.approx(0.03796, abs=1e-4)
    assert route.sample([0.0, route.p_end])["theta"] == pytest.approx([0.0, 0.0], abs=1e-14)
    assert route.gammas == pytest.approx((math.pi / 48,) * 3) and route.end_speed == 0.2


@pytest.mark.parametrize("points, parts", [
    ([[0, 0], [1, 0], [2, 0], [2, 0], [3, 1]], ["waypoints[3]", "repeats waypoints[2]"]),
    ([[0, 0], [1, 0], [2, 0.0], [1.0, 0.05], [0, 1]], ["waypoints[2]", "reversal"]),
    ([[0.0, 0.0]], ["waypoints", "at least two"]),
    ([[0, 0], [1, math.inf]], ["waypoints[1]", "finite"]),
    # A 135 deg turn within 5 cm: far beyond what H at 0.27 m ahead of the axle can follow.
    ([[0, 0], [1, 0], [1.05, 0.05], [1.0, 0.1], [0.5, 0.6]],
     ["waypoints[", "beyond what the robot can track"]),
])
def test_waypoints_refused_with_the_place(points, parts):
    with pytest.raises(ValueError) as info:
        Route.from_waypoints(points, tolerance=0.1)
    for part in parts:
        assert part in str(info.value), (part, str(info.value))


def test_untrackable_waypoint_names_the_nearest_waypoint():
    points = [[0, 0], [1, 0], [1.05, 0.05], [1.0, 0.1], [0.5, 0.6]]
    with pytest.raises(ValueError, match=r"waypoints\[[123]\]"):
        Route.from_waypoints(points, tolerance=0.1)
    assert Route.from_waypoints(points, tolerance=0.1, track_offset=None).curvature_max > 10  # the curvature


def test_csv_refusals(tmp_path):
    path = tmp_path / "w.csv"
    path.write_text("a,b\n0,0\n1,0\n")
    with pytest.raises(ValueError, match="columns x and y"):
        Route.from_csv(path)
    path.write_text("x,y\n0,0\n1,zero\n")
    with pytest.raises(ValueError, match=r"waypoints\[1\]"):
        Route.from_csv(path)
    with pytest.raises(ValueError, match="not found"):
        Route.from_csv(tmp_path / "none.csv")


def test_collinear_points_give_the_line_at_unit_speed():
    # Unevenly spaced points on a line: the chord-length spline is the line itself, run at
    # |P'| = 1 (all slopes equal the unit chord solve the system, natural ends included).
    x = np.array([0.0, 0.3, 1.1, 1.5, 2.6])
    route = Route.from_waypoints(np.column_stack([x, 2 * x + 1]))
    g = route.sample(np.linspace(0.0, route.p_end, 101))
    assert np.max(np.abs(g["P"][:, 1] - (2 * g["P"][:, 0] + 1))) < 1e-14
    assert np.max(np.abs(np.linalg.norm(g["dP"], axis=1) - 1.0)) < 1e-14
    assert route.p_end == pytest.approx(route.length, rel=1e-14)


def test_a_dense_planner_export_fits_in_linear_memory(tmp_path):
    """2000 waypoints every 6 mm round two smooth turns: the distances of the waypoints from
    the first round's spline were a table of 64 m^2 of them (m waypoints; 4 GB here, and a
    3000-point export was killed at 24 GB); the nearest sample is now found by a k-d tree."""
    import tracemalloc

    u = np.linspace(0.0, 1.0, 2000)
    s = u * (8.0 + math.pi)  # 4 m straight, a quarter circle of 2 m radius, 4 m straight
    arc = np.clip(s - 4.0, 0.0, math.pi) / 2
    x = np.minimum(s, 4.0) + 2 * np.sin(arc)
    y = 2 * (1 - np.cos(arc)) + np.clip(s - 4.0 - math.pi, 0.0, None)
    csv = tmp_path / "dense.csv"
    csv.write_text("x,y\n" + "\n".join(f"{a:.6f},{b:.6f}" for a, b in zip(x, y, strict=True)) + "\n")
    tracemalloc.start()
    try:
        route = Route.from_csv(csv, track_offset=0.27)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 300e6, f"{peak / 1e6:.0f} MB"
    assert route.length == pytest.approx(8.0 + math.pi, rel=1e-3)  # its arc (p is chord length)
    assert route.fit.max_deviation <= 0.01

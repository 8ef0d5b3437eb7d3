"""Trackability: the angle from the path tangent at H to the heading, against the
heading law solved by hand; refusal with the place; the route figure.

Along the arc length ``u`` the angle ``phi = theta - beta`` obeys
``dphi/du = kappa - sin(phi)/d`` (from ``dbeta/du = sin(phi)/d``). On an arc
of radius ``R > d`` it settles at ``asin(d/R)``; for ``R < d`` it reaches 90
deg after ``u = int_0^phi dphi / (1/R - sin(phi)/d)``; on a line
``tan(phi/2)`` decays as ``exp(-u/d)``.
"""

import math

import numpy as np
import pytest

from twr_opt import RobotParams
from twr_opt.path import NotTrackableError, PathTracking, Route, check_trackable, paper_path, route_profile
from twr_opt.path.tracking import heading_along
from twr_opt.plots.route import route_figure

D = 0.27


def arc_route(lead: float, radius: float, angle: float, tail: float = 0.5) -> Route:
    return Route.from_dict({"start": [0.0, 0.0], "heading": 0.0, "segment": [
        {"type": "line", "length": lead}, {"type": "arc", "radius": radius, "angle": angle},
        {"type": "line", "length": tail}]}, track_offset=None)


def phi_on_arc(radius: float, u, d: float = D, h: float = 1e-4) -> np.ndarray:
    """phi (rad) on an arc entered aligned, by RK4 at step h (error ~h^4)."""
    def f(phi):
        return 1 / radius - math.sin(phi) / d
    u = np.atleast_1d(u)
    out, phi, at = [], 0.0, 0.0
    for target in u:
        while at < target - 1e-15:
            step = min(h, target - at)
            k1 = f(phi)
            k2 = f(phi + 0.5 * step * k1)
            k3 = f(phi + 0.5 * step * k2)
            k4 = f(phi + step * k3)
            phi += step * (k1 + 2 * k2 + 2 * k3 + k4) / 6
            at += step
        out.append(phi)
    return np.array(out)


def test_long_arc_settles_at_asin_d_over_r():
    radius = 0.5
    result = check_trackable(arc_route(0.5, radius, 5 * math.pi), D)  # 24 relaxation lengths
    assert result.angle_deg == pytest.approx(math.degrees(math.asin(D / radius)), abs=1e-5)


def test_tight_arc_after_a_long_turn_is_refused_at_the_place():
    radius, lead, margin = 0.2, 1.0, 10.0
    limit = math.radians(90 - margin)
    phi = np.linspace(0.0, limit, 200001)
    g = 1 / (1 / radius - np.sin(phi) / D)
    u_star = float(np.sum(0.5 * (g[1:] + g[:-1]) * np.diff(phi)))  # where phi reaches the limit
    with pytest.raises(NotTrackableError) as info:
        check_trackable(arc_route(lead, radius, math.pi), D, margin_deg=margin)
    exc = info.value
    assert exc.p == pytest.approx(lead + u_star, abs=2.5e-3)  # the check's grid is 2 mm
    assert math.hypot(exc.x - lead, exc.y - radius) == pytest.approx(radius, abs=1e-12)  # on the arc
    assert limit <= math.radians(exc.angle_deg) < limit + math.radians(1.0)
    message = str(exc)
    for part in ("p = ", "x = ", "y = ", "deg", "d = 0.27"):
        assert part in message
    with pytest.raises(NotTrackableError, match=r"^route\.segment\[1\] \(arc\): path not trackable"):
        arc_route(lead, radius, math.pi).check_trackable(D, margin_deg=margin)


def test_short_tight_arc_is_fine_radius_below_d_alone_is_not_refused():
    radius, angle = 0.2, math.radians(40)
    result = check_trackable(arc_route(1.0, radius, angle), D)
    expected = math.degrees(phi_on_arc(radius, radius * angle)[0])  # the peak: at the end of the arc
    assert result.angle_deg == pytest.approx(expected, abs=2e-3)
    assert result.p == pytest.approx(1.0 + radius * angle, abs=2.5e-3)


def test_paper_sine_crests_below_d_are_fine_and_the_angle_matches_the_full_tracking():
    path = paper_path()
    result = check_trackable(path, D)
    geo = PathTracking(path, RobotParams.paper(), "dragging").geometry(n=8001)
    speed = np.linalg.norm(path.sample(geo.p)["dP"], axis=1)
    worst = math.degrees(math.acos(np.min(geo.c / speed)))  # v_A / (|P'| dp/dt) = cos(phi)
    assert result.angle_deg == pytest.approx(worst, abs=0.01)
    assert 55 < result.angle_deg < 60  # measured 57.9 deg


def test_a_long_line_before_a_turn_is_not_leapt_over():
    # On a line the heading law's right-hand side is exactly zero; an integrator left to
    # grow its step would pass the turn unseen. Reference: RK4 on the arc, tan(phi/2)
    # decaying as exp(-u/d) on the line after it.
    lead, radius, angle, tail = 2.0, 0.5, 1.0, 1.0
    route = arc_route(lead, radius, angle, tail)
    p = np.array([lead + 0.25 * radius * angle, lead + radius * angle, lead + radius * angle + 0.4])
    phi_end = phi_on_arc(radius, radius * angle)[0]
    phi = np.concatenate([phi_on_arc(radius, p[:2] - lead),
                          [2 * math.atan(math.tan(phi_end / 2) * math.exp(-0.4 / D))]])
    beta = route.sample(p)["theta"] - phi
    grid = np.concatenate([[0.0], p])
    assert heading_along(route, D, grid)[1:] == pytest.approx(beta, abs=1e-8)
    geo = PathTracking(route, RobotParams.paper(), "propelling").geometry(n=4001)
    assert np.interp(p, geo.p, geo.beta) == pytest.approx(beta, abs=1e-6)
    profile = route_profile(route, D, n=4001)
    assert np.interp(p, profile.p, profile.beta) == pytest.approx(beta, abs=1e-6)


def test_a_leg_may_start_off_the_path_heading():
    route = arc_route(0.5, 0.6, 1.0)
    grid = np.linspace(0.0, route.p_end, 201)
    geo = PathTracking(route, RobotParams.paper(), "dragging", heading0=0.3).geometry(n=201)
    assert geo.beta[0] == 0.3
    assert geo.beta == pytest.approx(heading_along(route, D, grid, beta0=0.3), abs=1e-8)
    # On the first line, tan(phi/2) decays as exp(-u/d) from phi = -0.3.
    assert geo.beta[20] == pytest.approx(2 * math.atan(math.tan(0.15) * math.exp(-grid[20] / D)), abs=1e-9)
    with pytest.raises(ValueError, match="heading0"):
        PathTracking(route, RobotParams.paper(), "dragging", heading0=math.nan)


def test_check_refuses_bad_arguments():
    with pytest.raises(ValueError, match="d must be positive"):
        check_trackable(paper_path(), -0.1)
    with pytest.raises(ValueError, match="margin_deg"):
        check_trackable(paper_path(), D, margin_deg=95)


def test_route_figure():
    route = Route.from_dict({"start": [0.0, 0.0], "heading": 0.0, "segment": [
        {"type": "line", "length": 1.0},
        {"type": "clothoid", "length": 0.5, "curvature_start": 0.0, "curvature_end": 2.0},
        {"type": "clothoid", "length": 0.5, "curvature_start": 2.0, "curvature_end": 0.0},
        {"type": "line", "length": 0.5}]})
    profile = route_profile(route, D)
    fig = route_figure(profile, spacing=0.5)
    ax, ax_k = fig.axes
    assert ax.get_aspect() == 1.0
    assert "(m" in ax.get_xlabel() and "(m)" in ax.get_ylabel() and "1/m" in ax_k.get_ylabel()
    H = ax.lines[0].get_xydata()
    assert np.max(np.abs(H - route.sample(profile.p)["P"])) < 1e-14
    A = ax.lines[1].get_xydata()
    assert np.linalg.norm(A - H, axis=1) == pytest.approx(np.full(len(H), D), abs=1e-14)
    robots = int(profile.s[-1] / 0.5) + 1
    assert len(ax.patches) == 3 * robots  # chassis and two wheels each
    assert ax_k.lines[0].get_ydata() == pytest.approx(profile.kappa)
    assert profile.s[-1] == pytest.approx(route.length, rel=1e-6)
    fig.canvas.draw()
    with pytest.raises(ValueError, match="spacing"):
        route_figure(profile, spacing=0.0)

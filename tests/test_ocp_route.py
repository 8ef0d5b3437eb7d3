"""Routes in the optimiser: per-segment grades, speed limits and friction, moving ends, TOPP-RA."""

import re
from functools import cache
from pathlib import Path as FilePath

import numpy as np
import pytest

from twr_opt import RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.topp_reference import topp_min_time
from twr_opt.path.geometry import Path
from twr_opt.path.route import Route
from twr_opt.path.tracking import PathTracking, heading_along

PARAMS = RobotParams.paper()
ROUTES = FilePath(__file__).parents[1] / "examples" / "routes"


@cache
def route(name: str) -> Route:
    return Route.from_toml(ROUTES / f"{name}.toml")


@cache
def dynamics(name: str, layout: str = "dragging") -> PathDynamics:
    return PathDynamics(PathTracking(route(name), PARAMS, layout))


@cache
def ramp_min_torque():
    problem = VelocityProfileProblem(dynamics("ramp"), "min-torque", scheme="radau-3", intervals=80)
    return problem.solve(duration=20.0)  # the route sets every grade


def test_each_segment_has_its_own_grade():
    """The ramp's 5 deg and the landing's 0: the histories are the inverse dynamics on each
    segment's own plane (a plain path of the same segments, evaluated at each grade), and the
    NLP saw them too (its torques equal the full model's, also at the joint where the grade jumps)."""
    result = ramp_min_torque()
    assert result.success
    h = result.histories
    plain = PathDynamics(PathTracking(Path(route("ramp").segments), PARAMS, "dragging"))
    on_ramp = h["p"] < 2.0
    for grade, where in ((np.radians(5.0), on_ramp), (0.0, ~on_ramp)):
        ref = plain.evaluate(h["p"][where], h["dp"][where], h["ddp"][where], grade, PARAMS.vector())
        np.testing.assert_allclose(h["M1"][where], ref["M1"], rtol=0, atol=1e-9)
    assert result.model_error < 1e-6


def test_segment_speed_and_friction_limits_hold():
    result = ramp_min_torque()
    assert result.valid, result.verdict.reasons
    h = result.histories
    ramp = h["p"] < 2.0
    v_H = h["dp"] * np.linalg.norm(route("ramp").sample(h["p"])["dP"], axis=1)
    assert np.max(v_H[ramp]) <= 0.5 * (1 + 1e-6)
    assert np.max(v_H[ramp]) > 0.49  # it binds: the optimum would go faster
    assert np.max(np.maximum(h["mu1"], h["mu2"])[ramp]) <= 0.6 * (1 + 1e-6)
    assert result.overshoot.speed < 1e-3


@pytest.mark.parametrize("scheme", ["radau-3", "legendre-2", "hermite-simpson", "trapezoidal"])
def test_a_segment_speed_limit_holds_at_the_joints_it_starts_and_ends_at(scheme):
    """The corner's arc limits H to 0.4 m/s: at every node of the arc, its two joints
    included, on one fixed grid. The speed is continuous, so the limit of the segment
    after a joint holds at the joint too; a Radau grid's point at the joint closes the
    interval before it, so the joint gets the arc's limit on its own."""
    problem = VelocityProfileProblem(dynamics("corridor_corner"), "min-time", scheme=scheme, intervals=100)
    result = problem.solve(torque_limit=2.0, wheel_speed_limit=15.0)
    assert result.success, result.message
    h = result.sample(result.node_times)
    start, end = route("corridor_corner").breakpoints[[2, 3]]  # the arc's joints
    arc = (h["p"] >= start - 1e-12) & (h["p"] <= end + 1e-12)
    assert np.count_nonzero(np.isclose(h["p"], start) | np.isclose(h["p"], end)) == 2  # the joints are nodes
    v_H = h["dp"] * np.linalg.norm(route("corridor_corner").sample(h["p"])["dP"], axis=1)
    assert np.max(v_H[arc]) <= 0.4 * (1 + 1e-7)


def test_a_leg_that_starts_and_ends_moving():
    moving = Route(route("corridor_corner").segments, start_speed=0.3, end_speed=0.2)
    dyn = PathDynamics(PathTracking(moving, PARAMS, "dragging"))
    result = VelocityProfileProblem(dyn, "min-torque", intervals=80).solve(gamma=0.0, duration=15.0)
    assert result.success
    h = result.histories
    speed = np.linalg.norm(moving.sample(h["p"][[0, -1]])["dP"], axis=1) * h["dp"][[0, -1]]
    np.testing.assert_allclose(speed, [0.3, 0.2], rtol=1e-9)
    assert result.dwell == (0.0, 0.0)  # no wait at rest where the leg is moving


@pytest.mark.parametrize("name", ["s_bend", "corridor_corner"])
def test_min_time_on_a_route_agrees_with_toppra(name):
    """A route without grades or speed limits of its own (s_bend), and one with a speed limit
    on its corner left out (the segments alone): TOPP-RA on the same model, 0.5 %."""
    path = route(name) if name == "s_bend" else Route(route(name).segments)
    dyn = PathDynamics(PathTracking(path, PARAMS, "dragging"))
    ours = VelocityProfileProblem(dyn, "min-time", intervals=100).solve(gamma=0.0, torque_limit=2.0,
                                                                         wheel_speed_limit=15.0)
    ref = topp_min_time(dyn, 0.0, 2.0, 15.0, gridpoints=101)
    assert ours.success and ref.success
    assert ours.duration == pytest.approx(ref.duration, rel=5e-3)


def test_a_route_that_grades_every_segment_refuses_a_gamma():
    problem = VelocityProfileProblem(dynamics("ramp"), "min-torque", intervals=20)
    with pytest.raises(ValueError, match="every segment"):
        problem.solve(gamma=0.1, duration=20.0)


@cache
def three_grades() -> PathDynamics:
    segments = [{"type": "line", "length": 2.0, "gamma": grade} for grade in ("10 deg", 0.0, "-10 deg")]
    return PathDynamics(PathTracking(Route.from_dict({"start": [0.0, 0.0], "heading": "0",
                                                      "segment": segments}), PARAMS, "dragging"))


@pytest.mark.parametrize("scheme", ["trapezoidal", "radau-3"])
def test_min_torque_reports_the_cost_its_motion_has_where_the_grade_changes(scheme):
    """Up 10 deg, level, down 10 deg in 25 s: the optimum crawls where holding costs least.
    A node at a joint is evaluated on the grade after it; the interval before it must weigh
    it on its own grade (the trapezoidal rule did not: it reported 6.40 for a motion whose
    torques, sampled, give 10.8). Here the reported int M^2 is the sampled one's."""
    problem = VelocityProfileProblem(three_grades(), "min-torque", scheme=scheme, intervals=100)
    result = problem.solve(duration=25.0)
    assert result.success and result.valid, result.message
    t = np.linspace(0.0, result.duration, 200_001)
    h = result.sample(t)
    sampled = np.trapezoid(h["M1"] ** 2 + h["M2"] ** 2, t)
    assert result.objective == pytest.approx(sampled, rel=1e-2)
    assert result.objective == pytest.approx(8.27, rel=1e-2)  # radau-3 at N = 400: 8.25, sampled 8.28


def _corner(radius: float) -> Route:
    """1 m straight, a 90 deg arc of ``radius`` (m), 1 m straight."""
    return Route.from_dict({"heading": 0, "segment": [
        {"type": "line", "length": 1.0}, {"type": "arc", "radius": radius, "angle": "90 deg"},
        {"type": "line", "length": 1.0}]})


def test_a_wheel_turning_backwards_is_refused_before_solving():
    """H around a 5 cm arc, 0.27 m ahead of the axle: the heading lags the path by up to 80 deg,
    A turns on 4.8 cm (d / tan(phi)), inside the half track, and the inner wheel (2, on the left of
    the dragging robot turning left) turns backwards. Under the loads from the dynamics its rolling
    resistance flips within 0.04 mm of p, which min-time met with 4 refinements (226 s) to an
    invalid result 0.058 N m off the full model; it is refused at build, naming the segment."""
    path = _corner(0.05)
    d = PARAMS.l5
    p = np.linspace(0.0, path.p_end, 200001)
    phi = path.sample(p)["theta"] - heading_along(path, d, p)
    radius = d / np.tan(phi.max())  # A's least turning radius, from the tracking law alone
    assert 0.045 < radius < PARAMS.l1
    with pytest.raises(ValueError, match=r"route.segment\[1\] \(arc\): drive wheel 2 turns backwards "
                                         r"from p = 1.05\d to 1.18\d") as exc:
        VelocityProfileProblem(PathDynamics(PathTracking(path, PARAMS, "dragging")), "min-time")
    said = float(re.search(r"radius down to ([0-9.]+) m", str(exc.value)).group(1))
    assert said == pytest.approx(radius, rel=1e-2) and "0.315 m" in str(exc.value)  # on the 0.5 mm grid
    # The same wheel, wheel 1 of the propelling robot (wheel 1 on the left).
    with pytest.raises(ValueError, match="drive wheel 1 turns backwards"):
        VelocityProfileProblem(PathDynamics(PathTracking(path, PARAMS, "propelling")), "min-torque")
    # The paper's loads (rolling resistance against forward rolling, always) are not refused.
    VelocityProfileProblem(PathDynamics(PathTracking(path, PARAMS, "dragging"), wheel_loads="paper"),
                           "min-torque", intervals=20)


def test_an_arc_of_the_steady_radius_keeps_both_wheels_forward():
    """On an arc of radius R entered straight A's radius falls towards sqrt(R^2 - d^2) and never
    below: R = hypot(d, l1) + 1 cm keeps it above l1, both wheels rolling forward, and builds."""
    radius = float(np.hypot(PARAMS.l5, PARAMS.l1)) + 0.01
    dyn = PathDynamics(PathTracking(_corner(radius), PARAMS, "dragging"))
    p = np.linspace(0.0, dyn.p_end, 4001)
    out = dyn.evaluate(p, np.ones_like(p), np.zeros_like(p), 0.0, PARAMS.vector())
    assert min(out["dalpha1"].min(), out["dalpha2"].min()) > 0
    VelocityProfileProblem(dyn, "min-torque", intervals=20)

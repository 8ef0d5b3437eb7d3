"""The pre-check at the path's ends (``ocp/at_rest.py``): only what setting off from rest and
stopping at rest need refuses a problem. A steep stretch between the ends that holding the
robot still could not manage is crossed with speed (solved and valid); on a downhill route the
start is no limit (the robot sets off downhill, which eases the brake) but the stop is."""

from functools import cache

import numpy as np
import pytest

from twr_opt import PathDynamics, PathTracking, RobotParams, Route, VelocityProfileProblem
from twr_opt.ocp.at_rest import RestLoads, end_refusal

PARAMS = RobotParams.paper()
AT_REST = {"gamma": 0.0, "params": PARAMS.vector()}  # the routes grade every segment themselves


@cache
def route_dynamics(*grades: float) -> PathDynamics:
    segments = [{"type": "line", "length": length, "gamma": grade}
                for length, grade in zip((2.0, 0.3, 2.0), grades, strict=True)]
    route = Route.from_dict({"start": [0.0, 0.0], "heading": "0", "segment": segments})
    return PathDynamics(PathTracking(route, PARAMS, "dragging"))


def holding_torque(dyn: PathDynamics, p: float) -> float:
    zero = np.zeros(1)
    out = dyn.evaluate(np.array([p]), zero, zero, 0.0, PARAMS.vector())
    return float(max(abs(out["M1"][0]), abs(out["M2"][0])))


@pytest.mark.parametrize("objective,given", [("min-time", {}), ("min-torque", {"duration": 6.0})])
def test_a_steep_stretch_between_the_ends_is_crossed_with_speed(objective, given):
    dyn = route_dynamics(0.0, 0.3, 0.0)
    steep = holding_torque(dyn, 2.15)
    assert steep > 0.8 > holding_torque(dyn, 0.0)  # held still on the ramp, 0.8 N m would not do
    limits = ["torque_limit", "wheel_speed_limit"]
    problem = VelocityProfileProblem(dyn, objective, intervals=150, limits=limits)
    result = problem.solve(torque_limit=0.8, wheel_speed_limit=40.0, **given)
    assert result.success and result.valid, result.message
    assert np.max(np.abs(result.dense["M1"])) <= 0.8 * (1 + 1e-3)
    on_ramp = (result.dense["p"] > 2.0) & (result.dense["p"] < 2.3)
    assert np.min(result.dense["v_A"][on_ramp]) > 0.5  # it never comes near rest there


def test_downhill_the_stop_refuses_not_the_start():
    dyn = route_dynamics(-0.3, -0.3, -0.3)
    brake = holding_torque(dyn, 0.0)
    rest = RestLoads(dyn)
    refusal = end_refusal(rest, AT_REST | {"torque_limit": 0.8 * brake})
    assert refusal is not None and refusal[0] == "infeasible_torque_limit"
    assert "the end of the path" in refusal[1] and f"{brake:.4g} N m" in refusal[1]
    # Without the stop at rest (an end speed of the route's own), nothing is refused.
    route = Route.from_dict({"start": [0.0, 0.0], "heading": "0", "end_speed": 0.5, "segment": [
        {"type": "line", "length": 4.3, "gamma": -0.3}]})
    moving = RestLoads(PathDynamics(PathTracking(route, PARAMS, "dragging")))
    assert [end.where for end in moving.ends] == ["the start of the path (p = 0)"]
    assert end_refusal(moving, AT_REST | {"torque_limit": 0.8 * brake}) is None


def test_uphill_the_start_refuses_at_the_holding_torque():
    dyn = route_dynamics(0.2, 0.2, 0.2)
    need = holding_torque(dyn, 0.0)
    rest = RestLoads(dyn)
    assert end_refusal(rest, AT_REST | {"torque_limit": need * (1 + 1e-6)}) is None
    refusal = end_refusal(rest, AT_REST | {"torque_limit": need * (1 - 1e-6)})
    assert refusal is not None and "the start of the path (p = 0)" in refusal[1]


def test_an_end_speed_beyond_the_wheel_speed_limit_is_refused_naming_it():
    """A leg that starts at 5 m/s of H needs 60.6 rad/s at the wheels: IPOPT found it locally
    infeasible and named the wheel speed of its last iterate; the check at the ends names the
    route's start_speed. A start speed the wheels can take solves."""
    limits = {"torque_limit": 2.0, "wheel_speed_limit": 15.0}
    for speed, refused in ((5.0, True), (0.5, False)):
        route = Route.from_dict({"start": [0.0, 0.0], "heading": 0.0, "start_speed": speed,
                                 "segment": [{"type": "line", "length": 1.0}]})
        dyn = PathDynamics(PathTracking(route, RobotParams.paper(), "dragging"))
        result = VelocityProfileProblem(dyn, "min-time", intervals=20, limits=list(limits)).solve(gamma=0.0,
                                                                                                **limits)
        assert (result.status == "infeasible_wheel_speed") is refused, result.message
        if refused:
            assert "start_speed 5 m/s" in result.message and "15 rad/s" in result.message
        else:
            assert result.success

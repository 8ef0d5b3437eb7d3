"""The paper's motion on a route, judged against the route's own conditions: a segment's
speed limit of H (as the optimised profiles hold it), besides the model's assumptions."""

import numpy as np

from twr_opt import RobotParams
from twr_opt.paper.case import PaperSettings, run_case, run_layout
from twr_opt.paper.round_trip import RoundTrip
from twr_opt.path.route import Route
from twr_opt.path.tracking import PathTracking


def _route(limit: float) -> Route:
    return Route.from_dict({"start": [0.0, 0.0], "heading": 0.0,
                            "segment": [{"type": "line", "length": 1.0},
                                        {"type": "line", "length": 1.0, "speed_limit": limit}]})


def test_the_paper_motion_over_a_segment_speed_limit_is_invalid_where_it_exceeds_it():
    """Its steady 0.3 m/s ran through a 0.25 m/s segment and the case was valid (only lift-off
    and friction were checked)."""
    settings = PaperSettings(samples=401, gammas=(0.0,))
    case = run_case(RobotParams.paper(), "dragging", 0.0, settings, round_trip=False, path=_route(0.25))
    speed = [f for f in case.verdict.findings if f.check == "speed limit"]
    assert "speed limit" in case.verdict.checks and len(speed) == 1, case.verdict.reasons
    tr = case.trajectory
    v_H = tr.dp * np.linalg.norm(case.path.sample(tr.p)["dP"], axis=1)
    on = tr.p >= 1.0
    assert speed[0].amount == np.max(v_H[on]) and speed[0].limit == 0.25 and speed[0].p >= 1.0
    fine = run_case(RobotParams.paper(), "dragging", 0.0, settings, round_trip=False, path=_route(0.5))
    assert not [f for f in fine.verdict.findings if f.check == "speed limit"]


def _circles(turns: float) -> Route:
    return Route.from_dict({"start": [0.0, 0.0], "heading": 0.0,
                            "segment": [{"type": "arc", "radius": 1.5, "angle": 2 * np.pi * turns}]})


def test_a_long_curved_route_keeps_its_round_trip_and_the_check_its_teeth():
    """Open loop, the dragging robot's heading is unstable on a curve (its centre of mass behind
    the axle; the growth rate proportional to the speed): over two turns of 1.5 m radius at
    0.6 m/s (32 s) the simulated H was carried 3.8 mm off the path on the level and 2.5 m on the
    slope from an integration error of 1e-11 m, and correct torques were judged invalid. A robot
    10 % heavier than the torques were computed for still leaves the path by centimetres."""
    params = RobotParams.paper()
    settings = PaperSettings(samples=501, speed=0.6, gammas=(np.pi / 24, 0.0), layouts=("dragging",))
    cases = run_layout(params, "dragging", settings, path=_circles(2))
    assert cases[0].duration > 30.0
    for case in cases:
        assert case.round_trip.max_path_distance < 1e-5, (case.gamma, case.round_trip.max_path_distance)
        assert case.valid, case.verdict.reasons
    case = cases[1]
    tracking = PathTracking(case.path, params, "dragging")
    heavy = params.replace(m4=1.1 * params.m4)
    check = RoundTrip(tracking, case.profile, case.trajectory.t, plant=heavy).run(0.0)
    assert check.max_path_distance > 1e-2

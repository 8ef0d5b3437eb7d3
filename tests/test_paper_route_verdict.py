"""The paper's motion on a route, judged against the route's own conditions: a segment's
speed limit of H (as the optimised profiles hold it), besides the model's assumptions."""

import numpy as np

from twr_opt import RobotParams
from twr_opt.paper.case import PaperSettings, run_case
from twr_opt.path.route import Route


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

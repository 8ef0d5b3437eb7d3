"""Mesh refinement (ocp/refine.py): the grid grows where the limits fail between the nodes, until they hold.

The per-interval check is compared with the result's own dense check
(``OptimalProfile.overshoot``, the same samples), the splitting with a
count by hand, and a refined solution is checked again independently by
sampling it far more densely than the refinement did.
"""

import math
from functools import cache

import numpy as np
import pytest

from twr_opt import RobotParams
from twr_opt.ocp import PathDynamics
from twr_opt.ocp.conic_min_time import ConicMinTime
from twr_opt.ocp.refine import RefinedProfile, interval_excess, refine_nodes, solve_refined
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

PARAMS = RobotParams.paper()
LIMITS = {"torque_limit": 2.0, "wheel_speed_limit": 15.0}
GAMMA = math.pi / 24


@cache
def dynamics() -> PathDynamics:
    return PathDynamics(PathTracking(paper_path(), PARAMS, "dragging"))


def test_refine_nodes_splits_in_proportion_to_the_excess_and_keeps_every_node():
    nodes = np.array([0.0, 1.0, 2.0, 3.0, 5.0, 6.0, 7.0])
    new = refine_nodes(nodes, [0.0, 1.5e-3, 0.0, 0.0, 0.0, 2.5e-3], 1e-3)
    # interval 1: 1.5 -> 2 parts (the least), its neighbours 0 and 2 in two; interval 5:
    # 2.5 -> 3 parts, its neighbour 4 in two; interval 3 kept
    assert np.allclose(new, [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 5.0, 5.5, 6.0, 6 + 1 / 3, 6 + 2 / 3, 7.0])
    assert np.allclose(refine_nodes(nodes[:3], [0.05, 0.0], 1e-3), [0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0])  # 4
    assert set(nodes) <= set(new)
    assert np.array_equal(refine_nodes(nodes, [-1.0, 0.0, 1e-3, 0.0, 0.0, 0.0], 1e-3), nodes)  # at it: kept


def test_interval_excess_matches_the_results_dense_check():
    r = ConicMinTime(dynamics(), intervals=100).solve(gamma=GAMMA, **LIMITS)
    excess, where = interval_excess(r, LIMITS)
    assert excess.shape == (100,)
    torque = [e for e, w in zip(excess, where, strict=True) if w[0] == "torque_limit"]
    speed = [e for e, w in zip(excess, where, strict=True) if w[0] == "wheel_speed_limit"]
    assert max(torque) * LIMITS["torque_limit"] == pytest.approx(r.overshoot.torque, rel=1e-6, abs=1e-12)
    if r.overshoot.wheel_speed > 0:
        assert max(speed) * LIMITS["wheel_speed_limit"] == pytest.approx(r.overshoot.wheel_speed, rel=1e-6)
    # the place reported lies in its interval
    k = int(np.argmax(excess))
    assert r.node_times[k] <= where[k][1] <= r.node_times[k + 1]
    assert r.p_nodes[k] - 1e-9 <= where[k][2] <= r.p_nodes[k + 1] + 1e-9


def _dense_worst(r, samples=200_001):
    h = r.sample(np.linspace(0.0, r.duration, samples))
    return (np.max(np.abs(np.r_[h["M1"], h["M2"]])) / LIMITS["torque_limit"] - 1,
            np.max(np.abs(np.r_[h["dalpha1"], h["dalpha2"]])) / LIMITS["wheel_speed_limit"] - 1)


def test_refined_min_time_holds_the_limits_between_the_nodes():
    first = ConicMinTime(dynamics(), intervals=100).solve(gamma=GAMMA, **LIMITS)
    assert max(first.overshoot.torque / 2.0, first.overshoot.wheel_speed / 15.0) > 2e-3  # refining is needed
    r = solve_refined(dynamics(), "min-time", tolerance=1e-3, intervals=100, gamma=GAMMA, **LIMITS)
    assert isinstance(r, RefinedProfile) and r.success, r.message
    assert len(r.rounds) >= 2 and r.rounds[0].intervals == 100 and r.rounds[-1].intervals == r.intervals
    assert r.intervals == r.p_nodes.size - 1 > 100
    assert set(first.p_nodes) <= set(r.p_nodes)  # the joints with them
    assert r.rounds[-1].excess <= 1e-3
    # checked again, 200 000 samples over the motion (the refinement looked at 21 per interval)
    torque, speed = _dense_worst(r)
    assert torque <= 1.5e-3 and speed <= 1.5e-3
    # the refinement moves the least time by the discretisation only
    assert r.duration == pytest.approx(first.duration, rel=2e-3)
    assert r.final is not None and r.final.p_nodes is r.p_nodes


def test_a_spent_budget_is_a_failure_with_the_place_and_the_amount():
    r = solve_refined(dynamics(), "min-time", tolerance=1e-4, max_rounds=0, intervals=60, gamma=GAMMA,
                      **LIMITS)
    assert not r.success and r.status == "limits_exceeded_between_nodes"
    assert "exceeded between the nodes by" in r.message and "p = " in r.message and "t = " in r.message
    assert not r.histories and math.isnan(r.duration)
    assert r.final.success and r.rounds[-1].excess > 1e-4
    with pytest.raises(ValueError):
        r.sample([0.0])


def test_the_nlp_is_refined_warm_from_the_previous_round():
    r = solve_refined(dynamics(), "min-time", scheme="radau-3", tolerance=1e-3, intervals=30, gamma=GAMMA,
                      **LIMITS)
    assert r.success, r.message
    assert r.scheme == "radau-3" and r.rounds[-1].excess <= 1e-3
    torque, speed = _dense_worst(r)
    assert torque <= 1.5e-3 and speed <= 1.5e-3


def test_an_infeasible_first_solve_is_returned_as_it_is():
    r = solve_refined(dynamics(), "min-time", gamma=GAMMA, torque_limit=0.3, wheel_speed_limit=15.0)
    assert not r.success and r.status == "infeasible_torque_limit" and "torque limit" in r.message
    assert len(r.rounds) == 1


@pytest.mark.parametrize("kwargs", [{"tolerance": 0.0}, {"tolerance": 0.9}, {"max_rounds": -1},
                                    {"solver": "simplex"}, {"solver": "conic", "scheme": "radau-3"}],
                         ids=lambda k: "-".join(map(str, k.values())))
def test_invalid_arguments(kwargs):
    with pytest.raises(ValueError):
        solve_refined(dynamics(), "min-time", gamma=GAMMA, **LIMITS, **kwargs)


def test_friction_excess_per_interval_matches_the_dense_check():
    limits = ("torque_limit", "wheel_speed_limit", "friction")
    values = LIMITS | {"friction": 0.5}
    r = ConicMinTime(dynamics(), intervals=60, limits=limits).solve(gamma=GAMMA, **values)
    assert r.success, r.message
    excess, where = interval_excess(r, values)
    friction = max(e for e, w in zip(excess, where, strict=True) if w[0] == "friction")
    if "mu1" in r.histories:  # per wheel: the overshoot is in units of the coefficient
        assert friction * 0.5 == pytest.approx(r.overshoot.friction, rel=1e-6, abs=1e-12)
    refined = solve_refined(dynamics(), "min-time", intervals=60, limits=limits, gamma=GAMMA, **values)
    assert refined.success and refined.rounds[-1].excess <= 1e-3, refined.message


def test_a_finer_grid_that_does_not_solve_is_named_beside_the_solved_profile(monkeypatch):
    """When a finer grid did not solve, the commands report the last solved profile; its message
    went on with the failed grid's own, unlabelled: "min-time: objective 2.27208, T = 2.272 s,
    ...; the solver did not converge (T = 5.688 s at the last iterate)", as if of that profile."""
    from twr_opt.ocp.problem import VelocityProfileProblem
    from twr_opt.studies.refined_mesh import refine_case

    solve, calls = VelocityProfileProblem.solve, []

    def second_grid_stops(self, *args, **kwargs):  # every grid after the first: one iteration
        calls.append(self.intervals)
        if len(calls) > 1:
            kwargs["ipopt"] = (kwargs.get("ipopt") or {}) | {"max_iter": 1}
        return solve(self, *args, **kwargs)

    monkeypatch.setattr(VelocityProfileProblem, "solve", second_grid_stops)
    result, records = refine_case(dynamics(), "min-time", ("torque_limit", "wheel_speed_limit"),
                                  {"gamma": GAMMA, **LIMITS}, scheme="radau-3", intervals=20)
    assert [r["success"] for r in records] == [True, False] and calls[0] == 20 < calls[1]
    assert result.success and result.intervals == 20 and not result.valid
    first, rest = result.message.split("; ", 1)
    assert f"T = {result.duration:.4g} s" in first
    failed = f"the finer grid N = {calls[1]} did not solve (Maximum_Iterations_Exceeded): "
    assert rest.startswith(failed + "the solver did not converge"), rest


def test_a_motion_running_back_along_the_path_is_refined_until_it_does_not():
    """Min-torque stops for seconds after an arc; Radau-3's polynomial over that one long
    interval ran 26 mm on and 25 mm back at N = 40 (tests/test_ocp_curvature_jumps.py). The
    refinement splits where the samples run back (in units of judge.PATH_TOL) until the result
    keeps to 0.1 mm of going forward: valid, each round's worst excess on the path, falling."""
    from twr_opt.ocp.judge import PATH_TOL
    from twr_opt.path.route import Route

    legs = {"start": [0.0, 0.0], "heading": 0.0, "start_speed": 0.5, "end_speed": 0.3,
            "segment": [{"type": "line", "length": 1.5, "gamma": "3 deg"},
                        {"type": "arc", "radius": 0.8, "angle": "pi/3", "friction": 0.4, "speed_limit": 0.6},
                        {"type": "line", "length": 1.0, "gamma": "-4 deg"}]}
    dynamics = PathDynamics(PathTracking(Route.from_dict(legs), RobotParams.paper(), "dragging"))
    refined = solve_refined(dynamics, "min-torque", scheme="radau-3", intervals=40, gamma=0.1309,
                            duration=12.01)
    assert refined.success and refined.valid, (refined.message, refined.verdict.reasons)
    assert refined.rounds[0].limit == "path" and refined.rounds[0].excess > 0.2
    assert all(b.excess < a.excess for a, b in zip(refined.rounds, refined.rounds[1:], strict=False))
    p = refined.dense["p"]
    assert float(np.max(np.maximum.accumulate(p) - p)) <= PATH_TOL

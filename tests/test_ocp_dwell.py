"""Min-torque may wait at rest at the ends of the path (``VelocityProfileProblem.dwell``).

On the slope the paper's min-torque optimum waits seconds at the start, where
holding the robot is cheap. The identity checked here is physical: once the
optimum waits, one more second of ``T`` is best spent waiting, so
``dJ*/dT`` equals the effort of holding the robot at the start,
``M1^2 + M2^2`` at rest at ``p = 0`` (from the full model), and the wait grows
by (nearly) all of the added time.
"""

import math
from functools import cache

import numpy as np
import pytest

from twr_opt import RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.path.geometry import Line, Path, paper_path
from twr_opt.path.tracking import PathTracking

PARAMS = RobotParams.paper()
GAMMA = math.pi / 24


@cache
def dynamics(layout: str) -> PathDynamics:
    return PathDynamics(PathTracking(paper_path(), PARAMS, layout))


def holding_effort(dyn: PathDynamics, p: float, gamma: float) -> dict:
    rest = dyn.evaluate(np.array([p]), np.zeros(1), np.zeros(1), gamma, PARAMS.vector())
    return {"M1": float(rest["M1"][0]), "M2": float(rest["M2"][0]),
            "effort": float(rest["M1"][0] ** 2 + rest["M2"][0] ** 2)}


@pytest.mark.parametrize("layout", ["dragging", "propelling"])
@pytest.mark.parametrize("scheme", ["trapezoidal", "radau-3"])
def test_more_time_is_spent_waiting_at_the_holding_cost(layout, scheme):
    problem = VelocityProfileProblem(dynamics(layout), "min-torque", scheme=scheme, intervals=60)
    a = problem.solve(gamma=GAMMA, duration=20.0)
    b = problem.solve(gamma=GAMMA, duration=20.2)
    assert a.success and b.success
    assert a.dwell[0] > 1.0 and a.dwell[1] == 0.0  # measured 4.4 s (radau-3), 5.1-5.6 s (trapezoidal)
    assert b.dwell[0] - a.dwell[0] == pytest.approx(0.2, abs=1e-3)  # the motion hardly changes
    hold = holding_effort(dynamics(layout), 0.0, GAMMA)["effort"]
    assert (b.objective - a.objective) / 0.2 == pytest.approx(hold, rel=1e-7)


def test_the_wait_is_in_the_histories():
    dyn = dynamics("propelling")
    result = VelocityProfileProblem(dyn, "min-torque", intervals=60).solve(gamma=GAMMA, duration=20.0)
    start = result.dwell[0]
    t = np.linspace(0.0, 0.99 * start, 7)
    during = result.sample(t)
    hold = holding_effort(dyn, 0.0, GAMMA)
    np.testing.assert_array_equal(during["p"], 0.0)
    np.testing.assert_array_equal(during["v_A"], 0.0)
    np.testing.assert_allclose(during["M1"], hold["M1"], rtol=1e-12)
    np.testing.assert_allclose(during["M2"], hold["M2"], rtol=1e-12)
    assert result.histories["t"][0] == 0.0 and result.node_times[0] == pytest.approx(start, rel=1e-12)
    assert result.histories["M1"][0] == pytest.approx(hold["M1"], rel=1e-12)
    # The effort the solver reports includes the wait: against a fine quadrature of the samples.
    fine = np.linspace(0.0, result.duration, 200001)
    s = result.sample(fine)
    dense = np.trapezoid(s["M1"] ** 2 + s["M2"] ** 2, fine)
    assert dense == pytest.approx(result.effort, rel=2e-3)  # trapezoidal scheme at N = 60


def test_no_wait_where_moving_all_along_is_cheaper():
    """A straight line on level ground: waiting costs the rolling resistance, the
    same as moving does, while a shorter motion needs more acceleration (the closed
    form of test_ocp_known_answer.py), so the optimum moves all the time."""
    path = Path([Line((0.0, 0.0), 0.0, 2.0)])
    dyn = PathDynamics(PathTracking(path, PARAMS, "dragging"))
    result = VelocityProfileProblem(dyn, "min-torque", scheme="radau-3", intervals=20).solve(
        gamma=0.0, duration=3.0)
    assert result.success and result.dwell == (0.0, 0.0)


def test_the_time_objectives_never_wait():
    problem = VelocityProfileProblem(dynamics("dragging"), "min-time", intervals=40)
    result = problem.solve(gamma=GAMMA, torque_limit=2.0, wheel_speed_limit=15.0)
    assert result.success and result.dwell == (0.0, 0.0) and problem.nlp.dwell is None

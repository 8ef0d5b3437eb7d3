"""A warm re-solve after a small change (gamma by 0.01 rad) starts from the last
optimum and takes fewer iterations than a cold solve, to the same optimum: every
objective family, the default scheme and two others (the iteration counts are
IPOPT's, deterministic; the times are in benchmarks/bench_ocp.py).

Min-torque's optimum is flat along the wait at the start (a slower wait costs
almost nothing): a cold solve stops up to ~4e-6 above the optimum there, and
the warm one may end below it, never above."""

import math
from functools import cache

import pytest

from twr_opt import Layout, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

GAMMA, STEP = math.pi / 24, 0.01
VALUES = {"min-torque": {"duration": 20.0},
          "min-time": {"torque_limit": 2.0, "wheel_speed_limit": 15.0},
          "time-energy": {"torque_limit": 2.0, "wheel_speed_limit": 15.0, "weight": 0.1}}
CASES = [(o, s) for o in VALUES for s in ("trapezoidal", "hermite-simpson", "radau-3")]


@cache
def dynamics() -> PathDynamics:
    return PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))


@pytest.mark.parametrize("objective,scheme", CASES)
def test_a_warm_re_solve_takes_fewer_iterations_to_the_same_optimum(objective, scheme):
    problem = VelocityProfileProblem(dynamics(), objective, scheme=scheme, intervals=100)
    cold = problem.solve(gamma=GAMMA + STEP, **VALUES[objective])
    assert problem.solve(gamma=GAMMA, **VALUES[objective]).success and cold.success
    warm = problem.solve(gamma=GAMMA + STEP, **VALUES[objective], warm=True)
    assert warm.start == "warm" and warm.success, warm.message
    assert warm.objective == pytest.approx(cold.objective, rel=1e-5)
    assert warm.objective <= cold.objective * (1 + 1e-9)
    assert warm.iterations < cold.iterations, (warm.iterations, cold.iterations)

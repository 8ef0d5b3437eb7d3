"""Design studies (``studies.design_sweep``, ``studies.pareto``): the parametric sweep against
fixed-design solves, and the shape a weighted-sum front must have."""

import math

import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking
from twr_opt.studies.design_sweep import l2_gamma_sweep
from twr_opt.studies.pareto import pareto_front

N = 20  # intervals: coarse, the comparison is at equal discretisation


@pytest.fixture(scope="module")
def sweep():
    return l2_gamma_sweep([0.0, 0.1], [math.pi / 24, 0.0], objective="min-torque", layouts=["propelling"],
                          intervals=N)


def test_sweep_visits_every_point(sweep):
    assert sorted((p.gamma, p.l2) for p in sweep.points) == sorted(
        (g, l2) for g in (math.pi / 24, 0.0) for l2 in (0.0, 0.1))
    assert not sweep.failures
    l2, effort = sweep.curve("propelling", 0.0, "effort")
    assert l2.tolist() == [0.0, 0.1] and np.all(np.isfinite(effort))


def test_parametric_warm_solves_equal_fixed_design_solves(sweep):
    """Each point, solved warm with the design as an NLP parameter, equals a cold
    solve of a problem built for that design alone."""
    for point in sweep.points:
        params = RobotParams.paper().replace(l2=point.l2)
        problem = VelocityProfileProblem(PathDynamics(PathTracking(paper_path(), params, Layout.PROPELLING)),
                                         "min-torque", intervals=N)
        fixed = problem.solve(gamma=point.gamma, duration=problem.paper_guess[0])
        assert fixed.success
        assert point.objective == pytest.approx(fixed.objective, rel=1e-6)
        assert point.duration == pytest.approx(fixed.duration, rel=1e-9)


def test_bad_design_refused_before_any_solve():
    with pytest.raises(ValueError, match="l2"):
        l2_gamma_sweep([-0.1], [0.0], intervals=N)


def test_pareto_front_is_monotone():
    """On a weighted-sum front, more weight on the effort never shortens the time
    nor raises the effort (up to the solver tolerance)."""
    front = pareto_front("dragging", math.pi / 24, np.logspace(-1, 1.5, 4), intervals=N)
    assert front.success.all()
    assert np.all(np.diff(front.duration) >= -1e-6)
    assert np.all(np.diff(front.effort) <= 1e-6)
    assert front.duration[-1] > front.duration[0] and front.effort[-1] < front.effort[0]
    with pytest.raises(ValueError, match="weights"):
        pareto_front("dragging", 0.0, [0.0])

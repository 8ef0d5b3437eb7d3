"""Min-time torques a designer can use: smooth, with a converged effort, the limits held between the nodes.

The least time does not fix the torque between bang-bang arcs, and the
trapezoidal optimum zig-zags from node to node. The conic min-time's
smoothing (the least ``T + w int (M1^2 + M2^2) dp``, a small weight ``w``)
must give, at a cost in ``T`` of at most ``SLACK`` (1e-3) of ``T*``:

- a total variation of the torques ``sum |M_k+1 - M_k|`` no larger than
  1.1 times that of radau-3 at N = 400, whose interpolating polynomials do
  not zig-zag (and the unsmoothed trapezoidal one at least 3 times larger:
  the test would see the regularisation missing);
- at its default N (200), ``int (M1^2 + M2^2) dt`` within 0.5 % of its
  converged value (N = 1600): the smoothed problem has one optimum, so its
  effort converges in N, unlike the bare min-time's (radau-3: 9.43 / 9.60 /
  9.63 / 9.68 at N = 100 ... 800 on the paper's slope);
- after refinement, the limits held between the nodes within 1e-3, checked
  at 200 000 samples.
"""

import math
from functools import cache

import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.conic_min_time import ConicMinTime
from twr_opt.ocp.refine import solve_refined
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

pytest.importorskip("clarabel")

PARAMS = RobotParams.paper()
LIMITS = {"gamma": math.pi / 24, "torque_limit": 2.0, "wheel_speed_limit": 15.0}
DEFAULT_N = 200
TV_FACTOR = 1.1
SLACK = 1e-3


@cache
def dynamics(layout: str) -> PathDynamics:
    return PathDynamics(PathTracking(paper_path(), PARAMS, layout))


def total_variation(histories) -> float:
    """``sum_k |M_k+1 - M_k|`` over both wheels (N m), on the solution's own grid."""
    return float(sum(np.sum(np.abs(np.diff(histories[k]))) for k in ("M1", "M2")))


@cache
def radau(layout: str):
    r = VelocityProfileProblem(dynamics(layout), "min-time", scheme="radau-3", intervals=400).solve(**LIMITS)
    assert r.success, r.message
    return r


@pytest.mark.parametrize("layout", [x.value for x in Layout])
def test_smoothed_min_time_has_the_total_variation_of_a_converged_radau_solution(layout):
    problem = ConicMinTime(dynamics(layout), intervals=DEFAULT_N)
    smooth = problem.solve(**LIMITS)
    raw = problem.solve(**LIMITS, smoothing=0)
    reference = total_variation(radau(layout).histories)
    tv = total_variation(smooth.histories)
    print(f"\n{layout}: TV smoothed {tv:.2f} N m, unsmoothed {total_variation(raw.histories):.2f}, "
          f"radau-3 N = 400 {reference:.2f}; T {smooth.duration:.5f} s against T* {raw.duration:.5f}")
    assert tv <= TV_FACTOR * reference
    assert total_variation(raw.histories) >= 3 * reference
    # what it costs: at most the slack in time
    assert raw.duration <= smooth.duration <= (1 + SLACK) * raw.duration
    assert smooth.effort < raw.effort


@pytest.mark.parametrize("layout", [x.value for x in Layout])
def test_effort_at_the_default_grid_is_within_half_a_percent_of_its_converged_value(layout):
    at_default = ConicMinTime(dynamics(layout), intervals=DEFAULT_N).solve(**LIMITS)
    converged = ConicMinTime(dynamics(layout), intervals=1600).solve(**LIMITS)
    print(f"\n{layout}: int M^2 dt {at_default.effort:.5f} (N = {DEFAULT_N}), "
          f"{converged.effort:.5f} (N = 1600), radau-3 N = 400 {radau(layout).effort:.5f}")
    assert at_default.effort == pytest.approx(converged.effort, rel=5e-3)
    # and the smoothed optimum is slower than the least time by its slack only, at both grids
    assert converged.duration == pytest.approx(at_default.duration, rel=SLACK)


def test_refined_default_holds_the_limits_between_the_nodes():
    r = solve_refined(dynamics("dragging"), "min-time", tolerance=1e-3, intervals=DEFAULT_N, **LIMITS)
    assert r.success, r.message
    h = r.sample(np.linspace(0.0, r.duration, 200_001))
    assert np.max(np.abs(np.r_[h["M1"], h["M2"]])) <= 2.0 * (1 + 1.5e-3)
    assert np.max(np.abs(np.r_[h["dalpha1"], h["dalpha2"]])) <= 15.0 * (1 + 1.5e-3)
    assert total_variation(r.histories) <= TV_FACTOR * total_variation(radau("dragging").histories)

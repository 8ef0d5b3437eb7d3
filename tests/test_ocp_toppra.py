"""Paper min-time (issue 4) against TOPP-RA: the same path, inverse dynamics and limits.

TOPP-RA (``toppra``, a test-only dependency) discretises differently: the path
acceleration constant between grid points, the constraints at the grid
points. "Comparable grids": TOPP-RA gets as many grid points as our scheme
imposes the limits at: N + 1 for the trapezoidal scheme (the default), whose
points are the nodes, and 3 N + 1 for radau-3 (three points per interval).
Both converge to the same T as the grids are refined (0.01-0.05 % apart at
N = 200; benchmarks/bench_ocp.py), so 0.5 % leaves no room for either to be
wrong by more than the discretisation.
"""

import builtins
import math
from functools import cache

import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.topp_reference import TOPP_INSTALL_HINT, topp_min_time
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

pytest.importorskip("toppra")

PARAMS = RobotParams.paper()
TORQUE, WHEEL_SPEED = 2.0, 15.0
GAMMAS = (math.pi / 24, 0.0)
N = 100
GRIDPOINTS = {"trapezoidal": N + 1, "radau-3": 3 * N + 1}


@cache
def dynamics(layout: str) -> PathDynamics:
    return PathDynamics(PathTracking(paper_path(), PARAMS, layout))


@cache
def ours(layout: str, scheme: str) -> dict:
    problem = VelocityProfileProblem(dynamics(layout), "min-time", scheme=scheme, intervals=N)
    out, warm = {}, False
    for gamma in GAMMAS:
        out[gamma] = problem.solve(gamma=gamma, torque_limit=TORQUE, wheel_speed_limit=WHEEL_SPEED,
                                   warm=warm)
        assert out[gamma].success, out[gamma].message
        warm = True
    return out


@pytest.mark.parametrize("scheme", list(GRIDPOINTS))
@pytest.mark.parametrize("layout", [x.value for x in Layout])
@pytest.mark.parametrize("gamma", GAMMAS, ids=["pi_24", "0"])
def test_min_time_agrees_with_toppra(layout, gamma, scheme):
    points = GRIDPOINTS[scheme]
    ref = topp_min_time(dynamics(layout), gamma, TORQUE, WHEEL_SPEED, gridpoints=points)
    assert ref.success, ref.status
    assert ref.gridpoints == points and ref.p.size == points
    T = ours(layout, scheme)[gamma].duration
    print(f"\n{layout}, gamma = {gamma:.4f}: T = {T:.5f} s ({scheme}, N = {N}), "
          f"TOPP-RA {ref.duration:.5f} s ({points} points); ratio {T / ref.duration:.5f}")
    assert T == pytest.approx(ref.duration, rel=5e-3)


def test_toppra_profile_meets_the_limits_at_its_grid_points():
    """TOPP-RA's own answer, checked with our inverse dynamics: torques within the
    limit at the grid points (its constraints), wheel speeds too, rest to rest."""
    dyn = dynamics("dragging")
    ref = topp_min_time(dyn, math.pi / 24, TORQUE, WHEEL_SPEED, gridpoints=201)
    assert ref.success
    assert ref.dp[0] == 0 and ref.dp[-1] < 1e-6
    out = dyn.evaluate(ref.p[:-1], ref.dp[:-1], ref.ddp, math.pi / 24, PARAMS.vector())
    assert np.max(np.abs(np.r_[out["M1"], out["M2"]])) <= TORQUE * (1 + 1e-6)
    assert np.max(np.abs(np.r_[out["dalpha1"], out["dalpha2"]])) <= WHEEL_SPEED * (1 + 1e-6)
    assert np.all(np.diff(ref.t) > 0) and ref.t[-1] == pytest.approx(ref.duration)


def test_toppra_refuses_what_gravity_forbids():
    """A torque limit below the holding torque on a slope: no parameterisation."""
    ref = topp_min_time(dynamics("dragging"), math.pi / 12, 0.1, WHEEL_SPEED, gridpoints=101)
    assert not ref.success and math.isnan(ref.duration)


@pytest.mark.parametrize("kwargs", [
    {"gamma": 2.0}, {"torque_limit": 0.0}, {"torque_limit": -1.0}, {"wheel_speed_limit": math.inf},
    {"gridpoints": 2}, {"gridpoints": 10.5}, {"discretization": "spline"},
], ids=lambda k: next(iter(k.items())).__repr__())
def test_invalid_arguments(kwargs):
    args = {"gamma": 0.0, "torque_limit": TORQUE, "wheel_speed_limit": WHEEL_SPEED} | kwargs
    with pytest.raises(ValueError):
        topp_min_time(dynamics("dragging"), **args)


def test_missing_toppra_gives_the_install_hint(monkeypatch):
    real_import = builtins.__import__

    def no_toppra(name, *args, **kwargs):
        if name == "toppra" or name.startswith("toppra."):
            raise ImportError("No module named 'toppra'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_toppra)
    with pytest.raises(ValueError, match="pip install") as info:
        topp_min_time(dynamics("dragging"), 0.0, TORQUE, WHEEL_SPEED)
    assert TOPP_INSTALL_HINT in str(info.value)

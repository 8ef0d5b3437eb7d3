"""The conic min-time (ocp/conic_min_time.py) against the IPOPT trapezoidal NLP and TOPP-RA.

The cone program is the trapezoidal NLP rewritten in ``b = dp^2``: on the
same grid both must find the same least time (to the solvers' tolerances,
1e-6 relative). TOPP-RA discretises differently (constant acceleration per
step), so it agrees to the discretisation, 0.5 % as in test_ocp_toppra.py.
The smoothed program (least time plus a small weight on the effort) may cost
at most 1.5e-3 of the least time at this coarse grid (``SLACK``: on flat
ground the zig-zag itself buys 1e-3 of T at N = 100; 1e-3 from N = 200 on,
tests/test_ocp_smoothness.py), and its torques must still meet every limit
at the nodes.
"""

import math
from functools import cache

import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.conic_min_time import DEFAULT_SMOOTHING, ConicMinTime, MinTimeProfile
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

pytest.importorskip("clarabel")

PARAMS = RobotParams.paper()
TORQUE, WHEEL_SPEED = 2.0, 15.0
N = 100
LIMITS = {"torque_limit": TORQUE, "wheel_speed_limit": WHEEL_SPEED}
FRICTION = ("torque_limit", "wheel_speed_limit", "friction")
SLACK = 1.5e-3  # what the default smoothing may cost in T at N = 100, relative


@cache
def dynamics(layout: str) -> PathDynamics:
    return PathDynamics(PathTracking(paper_path(), PARAMS, layout))


@cache
def conic(layout: str, friction: bool = False) -> ConicMinTime:
    return ConicMinTime(dynamics(layout), intervals=N, limits=FRICTION if friction else None)


@pytest.mark.parametrize("layout", [x.value for x in Layout])
@pytest.mark.parametrize("gamma", [math.pi / 24, 0.0], ids=["pi_24", "0"])
def test_least_time_equals_the_ipopt_trapezoidal_one(layout, gamma):
    ipopt = VelocityProfileProblem(dynamics(layout), "min-time", scheme="trapezoidal", intervals=N)
    ref = ipopt.solve(gamma=gamma, **LIMITS)
    assert ref.success, ref.message
    raw = conic(layout).solve(gamma=gamma, **LIMITS, smoothing=0)
    assert raw.success and raw.smoothing == 0, raw.message
    assert raw.duration == pytest.approx(ref.duration, rel=1e-6)
    assert raw.time_optimal == raw.duration
    smooth = conic(layout).solve(gamma=gamma, **LIMITS)
    assert smooth.smoothing == DEFAULT_SMOOTHING and math.isnan(smooth.time_optimal)
    # the smoothing costs at most its slack, and T* is the least
    assert ref.duration * (1 - 1e-6) <= smooth.duration <= ref.duration * (1 + SLACK)


@pytest.mark.parametrize("layout", [x.value for x in Layout])
def test_agrees_with_toppra(layout):
    from twr_opt.ocp.topp_reference import topp_min_time

    pytest.importorskip("toppra")
    ref = topp_min_time(dynamics(layout), math.pi / 24, TORQUE, WHEEL_SPEED, gridpoints=N + 1)
    assert ref.success
    r = conic(layout).solve(gamma=math.pi / 24, **LIMITS)
    assert r.duration == pytest.approx(ref.duration, rel=5e-3)


def _node_outputs(r):
    """The full model's loads at the nodes of the result (the histories' grid is the nodes)."""
    h = r.histories
    assert np.allclose(h["t"], r.node_times)
    return h


@pytest.mark.parametrize("smoothing", [0.0, DEFAULT_SMOOTHING])
def test_limits_hold_at_the_nodes_by_the_full_model(smoothing):
    r = conic("dragging").solve(gamma=math.pi / 24, **LIMITS, smoothing=smoothing)
    h = _node_outputs(r)
    assert np.max(np.abs(np.r_[h["M1"], h["M2"]])) <= TORQUE * (1 + 1e-6)
    assert np.max(np.abs(np.r_[h["dalpha1"], h["dalpha2"]])) <= WHEEL_SPEED * (1 + 1e-6)
    # the torque limit binds somewhere (a min-time motion is bang-bang)
    assert np.max(np.abs(np.r_[h["M1"], h["M2"]])) == pytest.approx(TORQUE, rel=1e-5)
    # rest to rest, forwards, and the duration is the trapezoidal one of the node speeds
    dp = h["dp"]
    assert abs(dp[0]) < 1e-9 and abs(dp[-1]) < 1e-9 and np.all(dp[1:-1] > 0)
    assert r.duration == pytest.approx(np.sum(2 * np.diff(r.p_nodes) / (dp[:-1] + dp[1:])), rel=1e-9)
    # the trapezoidal rule for dp: (u_k + u_k+1)/2 = (dp_k+1 - dp_k)/h_k
    hk = np.diff(r.node_times)
    assert np.allclose((h["ddp"][:-1] + h["ddp"][1:]) / 2, np.diff(dp) / hk, rtol=1e-6, atol=1e-6)


def test_friction_cone_on_the_slope():
    """friction 0.5 on gamma = pi/24 (where the IPOPT trapezoidal NLP stopped at its
    iteration limit): solved, slower than without the friction limit, the cone held at the nodes."""
    free = conic("dragging").solve(gamma=math.pi / 24, **LIMITS)
    r = conic("dragging", True).solve(gamma=math.pi / 24, **LIMITS, friction=0.5)
    assert r.success, r.message
    assert r.duration > free.duration * 1.01
    h = _node_outputs(r)
    if "mu1" in h:  # per wheel: the friction each drive wheel needs
        need = np.maximum(h["mu1"], h["mu2"])
        assert np.max(need) <= 0.5 * (1 + 2e-5)  # the load shares settle to 1e-5
        assert np.max(need) > 0.5 * (1 - 1e-4)  # and it binds
    else:  # the axle's cone
        grip = np.hypot(h["lam1"], h["lam2"]) - 0.5 * (h["N1"] + h["N2"])
        assert np.max(grip) <= 1e-6 * np.max(h["N1"] + h["N2"])
        assert np.max(grip) > -1e-3  # and it binds


def test_refusals_name_the_limit():
    r = conic("dragging").solve(gamma=math.pi / 24, torque_limit=0.3, wheel_speed_limit=WHEEL_SPEED)
    assert not r.success and r.status == "infeasible_torque_limit" and "torque limit 0.3" in r.message
    assert math.isnan(r.duration) and isinstance(r, MinTimeProfile)
    r = conic("dragging", True).solve(gamma=math.pi / 24, **LIMITS, friction=0.1)
    assert not r.success and r.status == "infeasible_friction" and "friction 0.1" in r.message
    # the holding friction by hand at the end named: |lambda| / (N1 + N2) at rest
    p = float(r.message.split("(p = ")[1].split(")")[0])
    zero = np.zeros(1)
    out = dynamics("dragging").evaluate(np.array([p]), zero, zero, math.pi / 24, PARAMS.vector())
    if "mu1" in out:  # per wheel
        need = float(max(out["mu1"][0], out["mu2"][0]))
    else:
        need = float(np.hypot(out["lam1"], out["lam2"])[0] / (out["N1"] + out["N2"])[0])
    assert float(r.message.split("below the ")[1].split()[0]) == pytest.approx(need, rel=1e-3)
    assert need > 0.1


def test_an_infeasible_program_is_a_failure_with_the_solver_status(monkeypatch):
    """Past the pre-check (switched off here) the solver itself must say infeasible."""
    problem = ConicMinTime(dynamics("dragging"), intervals=40)
    monkeypatch.setattr(problem, "_precheck", lambda values: None)
    r = problem.solve(gamma=math.pi / 24, torque_limit=0.3, wheel_speed_limit=WHEEL_SPEED)
    assert not r.success
    assert "Infeasible" in r.status and "clarabel" in r.message
    assert "points at the torque limit" in r.message
    assert not r.histories


def test_parametric_re_solve_equals_a_fresh_build():
    """Re-solves update the numbers only: the same answers as a new problem each time."""
    problem = conic("propelling")
    for gamma, tau in ((0.0, 2.0), (math.pi / 36, 1.6), (-math.pi / 30, 2.5)):
        again = problem.solve(gamma=gamma, torque_limit=tau, wheel_speed_limit=12.0)
        fresh = ConicMinTime(dynamics("propelling"), intervals=N).solve(gamma=gamma, torque_limit=tau,
                                                                       wheel_speed_limit=12.0)
        assert again.success and fresh.success
        assert again.duration == pytest.approx(fresh.duration, rel=1e-7)
        assert again.effort == pytest.approx(fresh.effort, rel=1e-6)


def test_tighter_limits_cost_time():
    base = conic("dragging").solve(gamma=0.0, **LIMITS, smoothing=0)
    slower = conic("dragging").solve(gamma=0.0, torque_limit=1.0, wheel_speed_limit=WHEEL_SPEED, smoothing=0)
    capped = conic("dragging").solve(gamma=0.0, torque_limit=TORQUE, wheel_speed_limit=8.0, smoothing=0)
    assert slower.duration > base.duration and capped.duration > base.duration


def test_sampler_reproduces_the_histories():
    r = conic("dragging").solve(gamma=math.pi / 24, **LIMITS)
    s = r.sample(r.node_times)
    for k in ("p", "dp", "M1", "M2", "dalpha1"):
        assert np.allclose(s[k], r.histories[k], atol=1e-9)


@pytest.mark.parametrize("kwargs", [{"smoothing": -1e-3}, {"smoothing": 1.5}, {"gamma": 2.0},
                                    {"torque_limit": -1.0}, {"friction": 0.5}, {"params": PARAMS}],
                         ids=lambda k: next(iter(k)))
def test_invalid_values(kwargs):
    with pytest.raises(ValueError):
        conic("dragging").solve(**(LIMITS | {"gamma": 0.0} | kwargs))


@pytest.mark.parametrize("limits", [["torque_limit"], ["torque_limit", "wheel_speed_limit", "drive"],
                                    ["torque_limit", "wheel_speed_limit", "grip"]])
def test_unsupported_limits_are_refused(limits):
    with pytest.raises(ValueError):
        ConicMinTime(dynamics("dragging"), intervals=20, limits=limits)


def test_route_conditions_are_refused_until_modelled():
    """A route with per-segment speed limits or grades is the NLP's (ocp/conditions.py); the
    refinement then picks the NLP by itself, and a route without conditions stays conic."""
    from pathlib import Path

    from twr_opt.path.route import Route

    routes = Path(__file__).resolve().parent.parent / "examples" / "routes"
    corner = PathDynamics(PathTracking(Route.from_toml(routes / "corridor_corner.toml"), PARAMS, "dragging"))
    with pytest.raises(ValueError, match="speed limits"):
        ConicMinTime(corner, intervals=40)
    bend = PathDynamics(PathTracking(Route.from_toml(routes / "s_bend.toml"), PARAMS, "dragging"))
    r = ConicMinTime(bend, intervals=60).solve(gamma=0.0, **LIMITS)
    assert r.success, r.message


def test_conic_matrices_are_independent_of_gamma_and_the_limit_values():
    """A re-solve of gamma or the limits reuses the solver's matrix and assembles only
    the right-hand side: the matrix must not change with them, and the right-hand side
    alone must be the full assembly's; a re-solve gives a fresh problem's answer."""
    from twr_opt.ocp.conic_program import constraints, objective

    limits = ("torque_limit", "wheel_speed_limit", "friction", "lift_off")
    problem = ConicMinTime(dynamics("dragging"), intervals=60, limits=limits)
    V = problem._node_values(RobotParams.paper().vector())
    shares = np.full((2, 61), 0.5)
    base = {"gamma": 0.0, "torque_limit": 2.0, "wheel_speed_limit": 15.0, "friction": 0.8, "lift_off": 1.0}
    A0 = constraints(V, problem.model.columns, problem.widths, base, shares)[0]
    for change in ({"gamma": math.pi / 24}, {"gamma": -0.2, "torque_limit": 3.0, "wheel_speed_limit": 9.0},
                   {"lift_off": 0.2}):
        A, b, cones, groups = constraints(V, problem.model.columns, problem.widths, base | change, shares)
        assert (A != A0).nnz == 0
        none, b_only, cones_only, groups_only = constraints(V, problem.model.columns, problem.widths,
                                                            base | change, shares, matrix=False)
        assert none is None and np.array_equal(b_only, b) and (cones_only, groups_only) == (cones, groups)
    weights = np.linspace(1.0, 2.0, 61)  # the effort's matrix P, likewise
    P0 = objective(V, problem.model.columns, 60, 0.0, weights)[0]
    for gamma in (math.pi / 24, -0.2):
        P, q = objective(V, problem.model.columns, 60, gamma, weights)
        assert (P != P0).nnz == 0
        none, q_only = objective(V, problem.model.columns, 60, gamma, weights, matrix=False)
        assert none is None and np.array_equal(q_only, q)
    problem.solve(gamma=0.0, **LIMITS, friction=0.8, lift_off=1.0)
    again = problem.solve(gamma=math.pi / 24, **LIMITS, friction=0.8, lift_off=1.0)
    fresh = ConicMinTime(dynamics("dragging"), intervals=60, limits=limits).solve(
        gamma=math.pi / 24, **LIMITS, friction=0.8, lift_off=1.0)
    assert again.success and again.duration == pytest.approx(fresh.duration, rel=1e-9)

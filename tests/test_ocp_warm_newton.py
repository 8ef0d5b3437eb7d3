"""The warm re-solve by Newton's method on the last active set (``ocp/warm_newton.py``):
on small NLPs whose optima are known by hand, a bound that lets go is dropped, one
reached is held, and a root that is a maximum is refused; on the paper's path its
optimum is IPOPT's, a longer duration only lengthens the wait, and a limit that starts
to bind is taken into the set (or left to IPOPT) to a cold solve's optimum."""

import dataclasses
import math
from functools import cache

import casadi as ca
import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.warm_newton import NEWTON_STATUS, TOLERANCE, WarmNewton
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

GAMMA, T = math.pi / 24, 20.0


def one_variable(f) -> WarmNewton:
    """``min f(x, p)`` over one ``x`` with one constraint row ``g = x`` (its bounds open)."""
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    return WarmNewton(ca.Function("nlp", [x, p], [f(x, p), x], ["x", "p"], ["f", "g"]))


def point(x, lam_x, p, lbx=-np.inf) -> dict:
    inf = np.array([np.inf])
    return {"x": np.array([x]), "lam_g": np.zeros(1), "lam_x": np.array([lam_x]), "g": np.array([x]),
            "p": np.array([p]), "lbx": np.array([lbx]), "ubx": inf, "lbg": -inf, "ubg": inf}


def at(p, lbx=-np.inf) -> dict:
    inf = np.array([np.inf])
    return {"p": np.array([p]), "lbx": np.array([lbx]), "ubx": inf, "lbg": -inf, "ubg": inf}


def test_a_held_bound_stays_held_while_its_multiplier_keeps_its_sign_and_lets_go_after():
    """min (x - p)^2, x >= 0: for p < 0 the optimum is x = 0, lam_x = 2 p (CasADi's sign:
    negative at a lower bound); at p > 0 the bound lets go (the held root's multiplier
    would be 2 p > 0), and the set without it gives x = p."""
    newton = one_variable(lambda x, p: (x - p) ** 2)
    last = point(0.0, -2.0, -1.0, lbx=0.0)
    held = newton.solve(last, at(-0.5, lbx=0.0))
    assert held.optimum["x"][0] == 0.0 and held.optimum["lam_x"][0] == pytest.approx(-1.0, abs=1e-12)
    let_go = newton.solve(last, at(0.5, lbx=0.0))
    assert let_go.optimum["x"][0] == pytest.approx(0.5, abs=TOLERANCE) and let_go.optimum["lam_x"][0] == 0.0


def test_a_free_variable_that_would_cross_its_bound_is_held_there():
    newton = one_variable(lambda x, p: (x - p) ** 2)
    last = point(2.0, 0.0, 2.0, lbx=0.0)
    moved = newton.solve(last, at(1.0, lbx=0.0))
    assert moved.optimum["x"][0] == pytest.approx(1.0, abs=TOLERANCE) and moved.optimum["lam_x"][0] == 0.0
    reached = newton.solve(last, at(-1.0, lbx=0.0))  # x = -1 would be below the bound
    assert reached.optimum["x"][0] == 0.0 and reached.optimum["lam_x"][0] == pytest.approx(-2.0, abs=1e-12)


def test_a_root_that_is_a_maximum_is_refused():
    """min p x^2 / 2 + x^4 / 4: x = 0 is the minimum for p > 0 and a maximum for p < 0,
    where the minima are +-sqrt(-p). From x = 0 the stationarity holds at once: only the
    curvature (the KKT matrix's inertia) tells the maximum."""
    newton = one_variable(lambda x, p: p * x**2 / 2 + x**4 / 4)
    last = point(0.0, 0.0, 1.0)
    assert newton.solve(last, at(0.5)).optimum is not None
    assert newton.solve(last, at(-1.0)).optimum is None
    off_centre = newton.solve(point(1.0, 0.0, -1.0), at(-1.21))
    assert off_centre.optimum["x"][0] == pytest.approx(1.1, abs=1e-9)


def test_a_root_with_two_negative_curvatures_is_refused():
    """min p |x|^2 / 2 + (x_1^4 + x_2^4) / 4 over two variables: at p < 0, x = 0 is a maximum,
    whose KKT matrix (the Hessian p I) has a positive determinant, as a minimum's would;
    the inertia counted (``util.second_order``) refuses it."""
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p")
    f = p * ca.sumsqr(x) / 2 + ca.sum1(x**4) / 4
    newton = WarmNewton(ca.Function("nlp", [x, p], [f, x], ["x", "p"], ["f", "g"]))
    inf = np.full(2, np.inf)
    bounds = {"lbx": -inf, "ubx": inf, "lbg": -inf, "ubg": inf}
    last = {"x": np.zeros(2), "lam_g": np.zeros(2), "lam_x": np.zeros(2), "g": np.zeros(2),
            "p": np.array([1.0])} | bounds
    assert newton.solve(last, {"p": np.array([0.5])} | bounds).optimum is not None
    assert newton.solve(last, {"p": np.array([-1.0])} | bounds).optimum is None
    start = last | {"x": np.array([1.0, -1.0]), "g": np.array([1.0, -1.0]), "p": np.array([-1.0])}
    found = newton.solve(start, {"p": np.array([-1.21])} | bounds).optimum
    np.testing.assert_allclose(found["x"], [1.1, -1.1], atol=1e-9)


@cache
def dynamics() -> PathDynamics:
    return PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))


def test_its_optimum_is_ipopts_after_a_change_of_gamma():
    problem = VelocityProfileProblem(dynamics(), "min-torque", intervals=60)
    assert problem.solve(gamma=GAMMA, duration=T).success
    warm = problem.solve(gamma=GAMMA + 0.01, duration=T, warm=True)
    ipopt = problem.solve(gamma=GAMMA + 0.01, duration=T, warm=True, ipopt={"tol": 1e-9})
    assert warm.status == NEWTON_STATUS and warm.success and warm.start == "warm"
    assert ipopt.status == "Solve_Succeeded"
    assert warm.objective == pytest.approx(ipopt.objective, rel=1e-10)
    assert warm.dwell[0] == pytest.approx(ipopt.dwell[0], rel=1e-6)
    assert warm.iterations <= 8


def test_a_longer_duration_only_lengthens_the_wait():
    """With a wait at rest in the optimum, its holding cost is linear in its length: a longer
    duration goes all to the wait, the motion unchanged. The KKT conditions are linear in the
    duration there, and one Newton step finds that exactly."""
    problem = VelocityProfileProblem(dynamics(), "min-torque", intervals=60)
    short = problem.solve(gamma=GAMMA, duration=T)
    long = problem.solve(gamma=GAMMA, duration=T + 3.0, warm=True)
    assert long.status == NEWTON_STATUS and long.iterations == 1
    assert short.dwell[0] > 1.0
    assert long.dwell[0] == pytest.approx(short.dwell[0] + 3.0, abs=1e-8)
    moving = (short.histories["t"] >= short.dwell[0]) & (short.histories["t"] <= T - short.dwell[1])
    np.testing.assert_allclose(np.interp(short.histories["t"][moving] + 3.0, long.histories["t"],
                                         long.histories["M1"]), short.histories["M1"][moving], atol=1e-6)


def test_a_limit_that_starts_to_bind_ends_at_a_cold_solves_optimum():
    problem = VelocityProfileProblem(dynamics(), "min-torque", intervals=60, limits=["torque_limit"])
    loose = problem.solve(gamma=GAMMA, duration=T, torque_limit=10.0)
    peak = max(np.abs(loose.histories["M1"]).max(), np.abs(loose.histories["M2"]).max())
    tight = problem.solve(gamma=GAMMA, duration=T, torque_limit=0.9 * peak, warm=True)
    cold = VelocityProfileProblem(dynamics(), "min-torque", intervals=60, limits=["torque_limit"]).solve(
        gamma=GAMMA, duration=T, torque_limit=0.9 * peak)
    assert tight.success and tight.start == "warm"
    assert tight.objective == pytest.approx(cold.objective, rel=1e-9)
    # The same verdict (on this coarse grid the limit slips between the nodes, warm and cold).
    assert tight.valid == cold.valid
    assert tight.overshoot.torque == pytest.approx(cold.overshoot.torque, abs=1e-6)
    # ...and from that optimum, with the limit binding, a small change stays Newton's.
    again = problem.solve(gamma=GAMMA, duration=T, torque_limit=0.89 * peak, warm=True)
    assert again.status == NEWTON_STATUS and again.success
    assert again.objective > tight.objective


def test_the_time_objectives_and_a_callers_options_go_to_ipopt():
    limits = {"torque_limit": 2.0, "wheel_speed_limit": 15.0}
    min_time = VelocityProfileProblem(dynamics(), "min-time", intervals=40)
    assert min_time.solve(gamma=GAMMA, **limits).success
    assert min_time.solve(gamma=GAMMA + 0.01, **limits, warm=True).status == "Solve_Succeeded"
    min_torque = VelocityProfileProblem(dynamics(), "min-torque", intervals=40)
    assert min_torque.solve(gamma=GAMMA, duration=T).success
    chosen = min_torque.solve(gamma=GAMMA + 0.01, duration=T, warm=True, ipopt={"max_iter": 100})
    assert chosen.status == "Solve_Succeeded"


def test_another_design_re_solved_by_newton_has_ipopts_optimum():
    """A design sweep's step (the centre of mass 5 mm further back): the same optimum as a
    cold IPOPT solve of that design, whichever solver the warm re-solve ends with."""
    problem = VelocityProfileProblem(dynamics(), "min-torque", intervals=60, vary_design=True)
    assert problem.solve(gamma=GAMMA, duration=T).success
    moved = dataclasses.replace(RobotParams.paper(), l2=RobotParams.paper().l2 + 0.005)
    warm = problem.solve(gamma=GAMMA, duration=T, params=moved, warm=True)
    cold = VelocityProfileProblem(dynamics(), "min-torque", intervals=60, vary_design=True).solve(
        gamma=GAMMA, duration=T, params=moved)
    assert warm.status == NEWTON_STATUS and warm.valid and cold.valid
    assert warm.objective == pytest.approx(cold.objective, rel=1e-9)


@pytest.mark.parametrize("layout", list(Layout), ids=lambda lay: lay.value)
def test_a_sweep_of_slopes_never_ends_above_a_cold_solve(layout):
    """Each step of a sweep re-solved warm from the one before: never above a cold solve of
    the same values (a cold solve stops up to ~4e-6 above the optimum along the wait, where
    it is flat: test_ocp_warm.py), and Newton's method takes all the steps but the first."""
    dyn = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), layout))
    warm = VelocityProfileProblem(dyn, "min-torque", intervals=60)
    cold = VelocityProfileProblem(dyn, "min-torque", intervals=60)
    statuses = []
    for k, gamma in enumerate(np.linspace(0.05, 0.2, 6)):
        w, c = warm.solve(gamma=gamma, duration=T, warm=k > 0), cold.solve(gamma=gamma, duration=T)
        assert w.valid and c.valid
        assert w.objective <= c.objective * (1 + 1e-9)
        statuses.append(w.status)
    assert statuses[1:] == [NEWTON_STATUS] * 5


def test_a_newton_step_that_diverges_leaves_the_re_solve_to_ipopt_without_a_warning():
    """A Radau-3 slope sweep whose Newton steps run away (the residual's norm overflows at
    gamma = 0.1 rad) hands each re-solve to IPOPT quietly: no RuntimeWarning, every step solved."""
    import warnings

    from twr_opt import Layout, PathDynamics, PathTracking, RobotParams, VelocityProfileProblem, paper_path

    dynamics = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))
    problem = VelocityProfileProblem(dynamics, "min-torque", scheme="radau-3", intervals=50)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        results = [problem.solve(gamma=g, duration=20.0, warm=k > 0)
                   for k, g in enumerate(np.linspace(0.0, 0.1, 9))]
    assert all(r.success for r in results), [r.status for r in results]

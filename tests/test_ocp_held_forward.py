"""A crawl mid-path is held forward: the motion waits where holding the robot is cheap, and goes on.

Min-torque at a fixed duration on a slope spends the time it has to spare where
holding the robot costs least. On the S-bend route (examples/routes) that is
mid-path, on the diagonal where the robot heads across the slope: the optimum
crawls there for seconds. A grid fixed in ``p`` has no wait of its own there,
and the Gauss schemes' polynomials, stretched over a long interval, ran back
along the path between their samples (radau-3, N = 100: 0.41 mm; ``compare
--route examples/routes/s_bend.toml`` exited 1 with two min-torque runs
invalid). Splitting the interval halved the excess a round as the crawl moved
to the interval beside. The refinement now holds such intervals forward
(``Collocation.forward_rows``: ``p`` never falls and its rate is never negative
at the dense check's samples) from the next round on, as the grid is split there.
"""

import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from twr_opt import Layout, PathDynamics, PathTracking, RobotParams, VelocityProfileProblem
from twr_opt.ocp.collocation import make_collocation
from twr_opt.ocp.judge import SPEED_TOL, _speed_findings
from twr_opt.ocp.refine import HeldForward, solve_refined
from twr_opt.path.route import Route
from twr_opt.studies.comparison import CompareSettings, run_comparison

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
GAMMA, T = math.pi / 24, 14.521  # the paper's motion takes T along the S-bend


@pytest.fixture(scope="module")
def s_bend():
    params = RobotParams.paper()
    route = Route.from_toml(EXAMPLES / "routes" / "s_bend.toml", params.l5)
    return PathDynamics(PathTracking(route, params, Layout.DRAGGING, params.l5))


@pytest.mark.parametrize("scheme", ["radau-3", "legendre-2", "hermite-simpson"])
def test_the_state_samples_are_the_dense_checks_polynomials(scheme):
    """The rows' ``p`` and ``dp`` at the check's fractions, as CasADi expressions of the
    variables, equal what the result's check samples (``Collocation.dense``) at random values."""
    opti, N = ca.Opti(), 5
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 1)
    ode = ca.Function("ode", [x, u], [ca.vertcat(x[1], u)])
    h = opti.variable(1, N)
    col = make_collocation(opti, scheme, N, ode, h, lambda X, U: np.concatenate((X[1:], U)))
    rng = np.random.default_rng(3)
    values = {k: rng.uniform(0.1, 1.0, v.shape) for k, v in col.variables().items()}
    h_values = rng.uniform(0.5, 2.0, N)
    subs = [ca.vec(v) for v in col.variables().values()] + [ca.vec(h)]
    numbers = [ca.vec(ca.DM(values[k])) for k in col.variables()] + [ca.vec(ca.DM(h_values[None, :]))]
    m = col.dense_per_interval
    t = np.concatenate([np.r_[0.0, np.cumsum(h_values)][k] + h_values[k] * col.check_fractions
                        for k in range(N)])
    t = np.minimum(t, h_values.sum())
    xs, _ = col.dense(values, t, h_values)
    for row in (0, 1):
        expr = col.state_samples(row)
        got = np.asarray(ca.Function("f", subs, [expr])(*numbers))
        assert got.shape == (m, N)
        # the node closing an interval is the next one's start: compare inside the intervals
        inside = np.reshape(xs[row], (N, m)).T
        np.testing.assert_allclose(got[:-1], inside[:-1], rtol=1e-12, atol=1e-12)


def test_the_trapezoidal_scheme_has_no_rows_its_p_cannot_run_back():
    opti = ca.Opti()
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u", 1)
    col = make_collocation(opti, "trapezoidal", 4, ca.Function("ode", [x, u], [ca.vertcat(x[1], u)]),
                           opti.variable(1, 4), lambda X, U: np.concatenate((X[1:], U)))
    assert col.forward_rows([0, 1]) == []


def test_a_flag_an_interval_or_a_clear_error(s_bend):
    for wrong in (np.ones(19, bool), np.ones(20)):  # one short; numbers, not flags
        with pytest.raises(ValueError, match="forward must be 20 flags"):
            VelocityProfileProblem(s_bend, "min-torque", scheme="radau-3", intervals=20, forward=wrong)


def test_held_stretches_map_onto_a_refined_grid():
    held = HeldForward()
    nodes = np.linspace(0.0, 1.0, 11)
    back = np.zeros(10, bool)
    back[5] = True
    fresh = held.add(nodes, back, applies=True)
    assert fresh.tolist() == back.tolist()
    assert np.flatnonzero(held.flags(nodes)).tolist() == [3, 4, 5, 6, 7]  # and two either side
    finer = np.sort(np.r_[nodes, 0.55, 0.05])  # a split inside and one far off
    assert np.flatnonzero(held.flags(finer)).tolist() == [4, 5, 6, 7, 8, 9]
    assert not held.add(nodes, back, applies=True).any()  # held already: split it instead
    assert not HeldForward().add(nodes, back, applies=False).any()  # a scheme that cannot run back


def test_the_s_bend_crawl_is_held_forward_and_valid(s_bend):
    plain = VelocityProfileProblem(s_bend, "min-torque", scheme="radau-3", intervals=100).solve(
        gamma=GAMMA, duration=T)
    assert plain.success and not plain.valid  # the crawl ran back along the path
    assert any("back along the path" in r for r in plain.verdict.reasons)
    refined = solve_refined(s_bend, "min-torque", scheme="radau-3", intervals=100, gamma=GAMMA, duration=T)
    assert refined.success and refined.valid, refined.message
    assert len(refined.rounds) == 2  # held forward (and split) once: splitting alone took 4
    p, dp = refined.dense["p"], refined.dense["dp"]
    assert np.min(np.diff(p)) >= -1e-9 and np.min(dp) >= -1e-9
    crawl = refined.dense["t"][dp < 0.01]
    assert np.ptp(crawl) > 3.0  # seconds of it
    # Against the trapezoidal scheme (its p cannot run back: no rows) on four times the grid; it
    # moves by 3e-4 between N = 200, 400 and 800.
    trapezoidal = VelocityProfileProblem(s_bend, "min-torque", intervals=400).solve(gamma=GAMMA, duration=T)
    assert trapezoidal.valid
    assert refined.objective == pytest.approx(trapezoidal.objective, rel=1e-3)
    assert refined.rounds[0].objective == pytest.approx(plain.objective, rel=1e-9)  # the same first solve


def test_compare_on_the_s_bend_is_valid():
    params = RobotParams.paper()
    route = Route.from_toml(EXAMPLES / "routes" / "s_bend.toml", params.l5)
    comparison = run_comparison(params, CompareSettings.quick(), path=route)
    torque = [run for run in comparison.runs if run.profile == "min-torque"]
    assert all(run.valid for run in torque), [run.reasons for run in torque]
    on_slope = [run for run in torque if run.gamma > 0]
    assert all("refined mesh" in run.note for run in on_slope)


def test_a_speed_running_back_while_the_position_goes_on_is_invalid_and_held(s_bend):
    """Legendre-2's speed and position polynomials agree at its points only: over the crawl its
    position kept going forward while its speed ran down to -0.2 m/s, and the result was marked
    valid, its int M^2 0.4 % below every consistent scheme's. Now that is a finding, and the
    refinement holds the interval forward (its speed too) like a position running back."""
    plain = VelocityProfileProblem(s_bend, "min-torque", scheme="legendre-2", intervals=100).solve(
        gamma=GAMMA, duration=T)
    assert plain.success and np.min(np.diff(plain.dense["p"])) >= -1e-12  # the position goes on
    speed = [f for f in plain.verdict.findings if "speed along the path runs negative" in f.message]
    assert not plain.valid and len(speed) == 1 and speed[0].amount > 0.1 and speed[0].limit == SPEED_TOL
    refined = solve_refined(s_bend, "min-torque", scheme="legendre-2", intervals=100, gamma=GAMMA,
                            duration=T)
    radau = solve_refined(s_bend, "min-torque", scheme="radau-3", intervals=100, gamma=GAMMA, duration=T)
    assert refined.valid and radau.valid and np.min(refined.dense["dp"]) >= -1e-9
    assert refined.objective == pytest.approx(radau.objective, rel=1e-3)
    assert plain.objective < radau.objective * (1 - 2e-3)  # what the inconsistency had hidden


def test_the_trapezoidal_speed_between_the_nodes_is_not_held():
    """Its speed there is the quadratic of its accelerations (its position goes forward with its
    node speeds): a dip below zero is no finding; a Gauss scheme's is."""
    fine = {"p": np.linspace(0.0, 1.0, 7), "dp": np.array([0.0, -0.01, -0.02, 0.0, 0.1, 0.2, 0.0]),
            "t": np.linspace(0.0, 2.0, 7)}
    assert _speed_findings(fine, "trapezoidal") == []
    found = _speed_findings(fine, "radau")
    assert len(found) == 1 and found[0].amount == pytest.approx(0.02) and found[0].t == pytest.approx(2 / 3)
    fine["dp"] = np.maximum(fine["dp"], -0.5 * SPEED_TOL)  # within the tolerance
    assert _speed_findings(fine, "legendre") == []

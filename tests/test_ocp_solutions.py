"""Along every returned optimal profile: the path constraint, the nonholonomic
constraint and the inverse dynamics hold (issue 4, STYLE.md #6).

Every objective, both layouts and one scheme of each family, on the paper's
path at ``gamma = pi/24`` with a coarse grid (N = 30: the constraints must
hold on any grid, and a coarse one makes the intervals long, so that errors
between points are largest). The checks are independent of the optimiser:
the path is checked against its defining equations (``y = A0 sin(omega x)``
and the tangent lines), A's velocity is differentiated numerically from the
dense samples, and the torques are recomputed by ``Robot.inverse_dynamics``.
"""

import math
import re
from functools import cache

import numpy as np
import pytest

from twr_opt import Layout, Robot, RobotParams
from twr_opt.ocp import PathDynamics, Scheme, VelocityProfileProblem
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

PARAMS = RobotParams.paper()
GAMMA = math.pi / 24
N = 30
OBJECTIVES = ("min-torque", "min-time", "time-energy")
SCHEMES = ("radau-3", "legendre-2", "hermite-simpson", "trapezoidal")
LIMITS = {"min-torque": {"duration": 20.0},
          "min-time": {"torque_limit": 2.0, "wheel_speed_limit": 15.0},
          "time-energy": {"torque_limit": 2.0, "wheel_speed_limit": 15.0, "weight": 0.1}}
CASES = [(o, lay.value, s) for o in OBJECTIVES for lay in Layout for s in SCHEMES]
# A's velocity by finite differences of the dense samples. The dense output is
# a polynomial in t on each interval, so the difference is taken inside the
# interval a collocation point belongs to: central at interior points, one-sided
# from three samples strictly inside at an interval's end or start (never at the
# node itself, where two polynomials meet: their values agree only to the
# solver's tolerance, ~1e-12, which a difference would divide by DT).
# Truncation: <= 2 DT^2 max|d3x/dt3|, and the third derivative of A's position
# stays below ~1e3 m/s^3 on these profiles (speeds < 1.3 m/s, intervals >= 0.05 s):
# < 2e-7 m/s. Rounding adds ~(16 / (2 DT)) eps |x| ~ 1e-9 m/s. Both are below
# the 1e-6 m/s tolerance, the constraint tolerance of the issue (IPOPT's is 1e-9).
DT = 1e-5
TOL = 1e-6
# Values at an interval's end or start are taken this far inside it: the
# control is piecewise constant for the Gauss schemes, so the torque has two
# values at a node, and the NLP constrains the one of the interval the point
# belongs to. The states move by < 1e-8 over it.
INSIDE = 1e-9


@cache
def dynamics(layout: str) -> PathDynamics:
    return PathDynamics(PathTracking(paper_path(), PARAMS, layout), wheel_loads="paper")


@cache
def solution(objective: str, layout: str, scheme: str):
    problem = VelocityProfileProblem(dynamics(layout), objective, scheme=scheme, intervals=N)
    result = problem.solve(gamma=GAMMA, **LIMITS[objective])
    assert result.success, result.message
    return result


def on_paper_path(x, y, extended=False, amplitude=1.0, period=2.45, lead_in=0.5,
                  lead_out=0.5) -> np.ndarray:
    """Distance (m) of points from the paper's path, from its defining equations
    (MODEL.md): the tangent lines of slope A0*omega and the sine in between;
    ``extended``: the lines continued beyond the path's ends (the curve P(p)
    for p outside [0, p_end])."""
    omega = 2 * math.pi / period
    theta = math.atan(amplitude * omega)
    u = np.array([math.cos(theta), math.sin(theta)])
    pts = np.stack([x, y], axis=1)

    def ray(origin, direction, length):  # distance to origin + s*direction, s in [0, length]
        s = np.clip((pts - origin) @ direction, 0.0, np.inf if extended else length)
        return np.linalg.norm(pts - (origin + s[:, None] * direction), axis=1)

    sine = np.where((x >= 0) & (x <= period), np.abs(y - amplitude * np.sin(omega * x)), np.inf)
    line_in = ray(np.zeros(2), -u, lead_in)  # from the sine's start back to the path's start
    line_out = ray(np.array([period, 0.0]), u, lead_out)
    return np.minimum(sine, np.minimum(line_in, line_out))


def node_times(result, scheme: Scheme) -> np.ndarray:
    """The interval boundaries, read off the solution grid (the samples at rest
    before and after the motion, then its nodes plus each scheme's points per
    interval, in order), checked against ``result.node_times``."""
    t = result.histories["t"]
    start, end = result.dwell
    moving = t[(t >= start - 1e-12) & (t <= result.duration - end + 1e-9)]
    assert t.size == moving.size + (start > 0) + (end > 0)
    per_interval = {"trapezoidal": 1, "hermite-simpson": 2}.get(scheme.family)
    if per_interval is None:
        per_interval = scheme.degree + (1 if scheme.family == "legendre" else 0)
    assert moving.size == N * per_interval + 1
    np.testing.assert_allclose(moving[::per_interval], result.node_times, rtol=0, atol=1e-9)
    return moving[::per_interval]


def collocation_points(result, scheme_name: str) -> tuple[np.ndarray, np.ndarray]:
    """Times of the collocation points and where they sit in their interval:
    0 inside, -1 at its end, +1 at its start."""
    scheme = Scheme.parse(scheme_name)
    t_nodes = node_times(result, scheme)
    h = np.diff(t_nodes)
    taus = scheme.local_points()
    times = (t_nodes[:-1, None] + taus[None, :] * h[:, None]).ravel()
    sides = np.tile(np.where(taus == 0.0, 1, np.where(taus == 1.0, -1, 0)), N)
    return times, sides


def at_points(result, t, side) -> dict:
    """Every history column at collocation points, each inside its own interval."""
    return result.sample(t + side * INSIDE)


def derivative(result, keys, t, side) -> list[np.ndarray]:
    """d/dt of history columns at collocation points, by second-order differences
    of ``sample()`` inside each point's interval (see DT)."""
    def at(offsets):
        samples = [result.sample(t + o * DT) for o in offsets]
        return [[s[k] for s in samples] for k in keys]

    out = []
    for (cm, cp), (b1, b2, b3), (f1, f2, f3) in zip(at((-1, 1)), at((-1, -2, -3)), at((1, 2, 3)),
                                                     strict=True):
        central = (cp - cm) / (2 * DT)
        backward = (5 * b1 - 8 * b2 + 3 * b3) / (2 * DT)
        forward = -(5 * f1 - 8 * f2 + 3 * f3) / (2 * DT)
        out.append(np.where(side == 0, central, np.where(side < 0, backward, forward)))
    return out


@pytest.mark.parametrize("objective, layout, scheme", CASES)
def test_path_constraint(objective, layout, scheme):
    """H = A + d e(beta) lies on the curve P(p) and |H - A| = d, on the solution grid
    and between its points (dense samples). P(p) continues the end lines for p
    outside [0, p_end]; that p stays inside is test_solution_grid_stays_within_the_path."""
    result = solution(objective, layout, scheme)
    d = PARAMS.l5
    t_dense = np.linspace(0.0, result.duration, 2001)
    for h in (result.histories, result.sample(t_dense)):
        xH = h["x_A"] + d * np.cos(h["beta"])
        yH = h["y_A"] + d * np.sin(h["beta"])
        assert np.max(on_paper_path(xH, yH, extended=True)) < TOL
        assert np.max(np.hypot(xH - h["x_H"], yH - h["y_H"])) < TOL
        assert np.max(np.abs(np.hypot(h["x_H"] - h["x_A"], h["y_H"] - h["y_A"]) - d)) < TOL


# With dp >= 0 imposed at the points only, the polynomials of p could run back
# between them: the Gauss points are bounded to their interval at a joint where the
# dynamics jump, and to the path in the first and last intervals where the motion
# can wait at rest (transcription.py). Before that, legendre-2 (quadratic states) ran
# back past p = 0 as it set off after the wait on a slope (-3.5e-3 / -7.0e-3 m at N = 30).


@pytest.mark.parametrize("objective, layout, scheme", CASES)
def test_solution_grid_stays_within_the_path(objective, layout, scheme):
    """On the solution grid p stays within [0, p_end] and never decreases (to
    IPOPT's bound relaxation, 1e-8): H on the path itself, not on its continuation."""
    h = solution(objective, layout, scheme).histories
    p = h["p"]
    assert np.min(p) > -1e-7 and np.max(p) < dynamics(layout).p_end + 1e-7
    assert np.all(np.diff(p) >= -1e-7)
    xH = h["x_A"] + PARAMS.l5 * np.cos(h["beta"])
    yH = h["y_A"] + PARAMS.l5 * np.sin(h["beta"])
    assert np.max(on_paper_path(xH, yH)) < TOL


def test_path_check_can_fail():
    """The path check sees a point 1e-5 m off the sine, and one beyond the path's end."""
    x = np.array([1.0, 2.45 + 0.6 * math.cos(math.atan(2 * math.pi / 2.45))])
    y = np.array([math.sin(2 * math.pi / 2.45) + 1e-5, 0.6 * math.sin(math.atan(2 * math.pi / 2.45))])
    dist = on_paper_path(x, y)
    assert dist[0] == pytest.approx(1e-5, rel=1e-3) and dist[1] > 0.09
    assert on_paper_path(x, y, extended=True)[1] < 1e-12


@pytest.mark.parametrize("objective, layout, scheme", CASES)
def test_nonholonomic_constraint(objective, layout, scheme):
    """A moves along its heading: -sin(beta) dx_A/dt + cos(beta) dy_A/dt = 0 at the collocation points."""
    result = solution(objective, layout, scheme)
    t, side = collocation_points(result, scheme)
    vx, vy = derivative(result, ("x_A", "y_A"), t, side)
    at = at_points(result, t, side)
    beta = at["beta"]
    across = -np.sin(beta) * vx + np.cos(beta) * vy
    along = np.cos(beta) * vx + np.sin(beta) * vy
    assert np.max(np.abs(across)) < TOL
    # ... and the speed along the heading is the v_A of the histories (the same
    # difference, so the same error budget, relative to speeds of ~1 m/s).
    assert np.max(np.abs(along - at["v_A"])) < TOL


def test_nonholonomic_check_can_fail():
    """The same check on a heading off by 1 mrad: A's velocity then has a
    component across it of about v_A * 1e-3, far above the tolerance."""
    result = solution("min-time", "dragging", "radau-3")
    t, side = collocation_points(result, "radau-3")
    vx, vy = derivative(result, ("x_A", "y_A"), t, side)
    beta = at_points(result, t, side)["beta"] + 1e-3
    across = -np.sin(beta) * vx + np.cos(beta) * vy
    assert np.max(np.abs(across)) > 100 * TOL


@pytest.mark.parametrize("objective, layout, scheme", CASES)
def test_torques_are_the_inverse_dynamics_of_the_states(objective, layout, scheme):
    result = solution(objective, layout, scheme)
    h = result.histories
    robot = Robot(PARAMS, layout, "paper")
    ref = robot.inverse_dynamics(h["beta"], h["dbeta"], h["ddbeta"], h["v_A"] / PARAMS.r,
                                 h["dv_A"] / PARAMS.r, GAMMA)
    for k in ("M1", "M2"):
        np.testing.assert_allclose(h[k], getattr(ref, k), rtol=0, atol=1e-8)
    for k in ("lam1", "lam2", "N1", "N2"):  # forces ~20 N: the same relative precision
        np.testing.assert_allclose(h[k], getattr(ref, k), rtol=0, atol=1e-7)


@pytest.mark.parametrize("objective, layout, scheme", CASES)
def test_boundary_conditions_and_limits(objective, layout, scheme):
    result = solution(objective, layout, scheme)
    h = result.histories
    dyn = dynamics(layout)
    assert h["t"][0] == 0.0 and h["t"][-1] == pytest.approx(result.duration, rel=1e-12)
    assert abs(h["p"][0]) < 1e-9 and abs(h["p"][-1] - dyn.p_end) < 1e-9
    assert abs(h["v_A"][0]) < 1e-9 and abs(h["v_A"][-1]) < 1e-9
    assert abs(h["beta"][0] - dyn.tracking.initial_heading) < 1e-9
    assert np.all(h["dp"][1:-1] >= -1e-8)  # where the NLP imposes it (the histories hold the points)
    # The nodes sit at their fixed p: evenly spaced within each path segment, the joints among them.
    t_nodes = node_times(result, Scheme.parse(scheme))
    np.testing.assert_allclose(result.sample(t_nodes)["p"], result.p_nodes, rtol=0, atol=1e-9)
    assert np.all(np.isin(dyn.tracking.path.breakpoints, result.p_nodes))
    for a, b in zip(dyn.tracking.path.breakpoints[:-1], dyn.tracking.path.breakpoints[1:], strict=True):
        inside = result.p_nodes[(result.p_nodes >= a) & (result.p_nodes <= b)]
        np.testing.assert_allclose(np.diff(inside), (b - a) / (inside.size - 1), rtol=1e-12)
    if objective == "min-torque":
        assert result.duration == pytest.approx(20.0, rel=1e-9)
        assert result.objective == pytest.approx(result.effort, rel=1e-12)
        return
    # The limits hold where the NLP imposes them, the collocation points (IPOPT
    # relaxes bounds by 1e-8 relative; INSIDE moves a point by < 1e-8). Elsewhere
    # (the nodes of the Gauss schemes, between points) the dense check reports
    # the overshoot; it is not bounded.
    at = at_points(result, *collocation_points(result, scheme))
    torque = np.maximum(np.abs(at["M1"]), np.abs(at["M2"]))
    speed = np.maximum(np.abs(at["dalpha1"]), np.abs(at["dalpha2"]))
    assert np.max(torque) <= 2.0 * (1 + 1e-8) + 1e-7
    assert np.max(speed) <= 15.0 * (1 + 1e-8) + 1e-7
    assert max(np.max(torque) / 2.0, np.max(speed) / 15.0) > 1 - 1e-6  # a limit binds
    assert result.overshoot.torque >= 0 and result.overshoot.wheel_speed >= 0
    expected = result.duration + (0.1 * result.effort if objective == "time-energy" else 0)
    assert result.objective == pytest.approx(expected, rel=1e-9)


def test_bad_inputs_are_named_not_passed_to_casadi():
    """Wrong types and empty or non-finite samples: a ValueError that says what is wrong (they
    escaped as CasADi's assertions, an AttributeError or a RuntimeError of IPOPT's)."""
    dyn = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), "dragging"))
    problem = VelocityProfileProblem(dyn, "min-torque", intervals=30)
    result = problem.solve(gamma=0.1, duration=20.0)
    robot = Robot(RobotParams.paper(), "dragging")
    for call, message in (
            (lambda: problem.solve(gamma=0.1, duration=20.0, ipopt={"bogus_option": 1}),
             "IPOPT refuses the options {'bogus_option': 1}: No such IPOPT option: bogus_option"),
            (lambda: problem.solve(gamma=0.1, duration=20.0, ipopt=5), "ipopt must be a dict"),
            (lambda: problem.solve(gamma=0.1, duration=20.0, guess=5), "guess must be an OptimalProfile"),
            (lambda: result.sample([]), "non-empty"), (lambda: result.sample([np.nan]), "finite"),
            (lambda: robot.inverse_dynamics(*[np.zeros(0)] * 5, gamma=0.0), "no samples"),
            (lambda: robot.inverse_dynamics(*[np.zeros(1)] * 5, gamma=2.0), r"gamma must lie in \(-pi/2"),
            (lambda: VelocityProfileProblem(dyn, "min-torque", limits="torque_limit"), "the string")):
        with pytest.raises(ValueError, match=re.escape(message) if "IPOPT" in message else message):
            call()
    assert problem.solve(gamma=0.1, duration=20.0, warm=True).success  # and nothing of it stuck

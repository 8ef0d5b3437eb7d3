"""A min-torque problem with a closed-form answer: a straight path on level ground.

On a straight line the heading is constant (``dbeta = ddbeta = 0``) and on
level ground (``gamma = 0``) the wheel loads are equal,
``N1 = N2 = N0 (1 - l2/l) =: Nw`` (eq. 18). Eq. (19), third line, then gives
``M1 - M2 = (N1 - N2) f = 0`` and its fourth line

    (2 m1 + m4 + 2 Iz1 / r^2) r^2 ddalpha = M1 + M2 - N1 f1 - N2 f2,

so ``M1 = M2 = M = (J/2) ddalpha + R`` with ``J = (2 m1 + m4 + 2 Iz1/r^2) r^2``
and the rolling-resistance torque ``R = Nw f``. Rest to rest over the angle
``Theta = L / r`` of the formative wheel (A travels the line's length ``L``) in
the time ``T``:

    int (M1^2 + M2^2) dt = 2 int ((J/2) ddalpha + R)^2 dt
                         = (J^2/2) int ddalpha^2 dt + 2 J R [dalpha]_0^T + 2 R^2 T,

and the middle term vanishes (rest at both ends). The first is the classical
minimum-acceleration-energy problem: ``d4 alpha / dt4 = 0``, the acceleration
is linear in time, ``alpha = Theta (3 tau^2 - 2 tau^3)`` with ``tau = t/T``,
``int ddalpha^2 dt = 12 Theta^2 / T^3``. Hence

    J* = 6 J^2 Theta^2 / T^3 + 2 R^2 T.

With L = 2 m and T = 3 s both terms are of the same size (0.63 and 0.52 N^2 m^2 s).
The acceleration being linear in time, collocation with a piecewise-linear
control reproduces the optimum exactly; the trapezoidal rule does not.
"""

import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.path.geometry import Line, Path
from twr_opt.path.tracking import PathTracking

PARAMS = RobotParams.paper()
LENGTH, DURATION = 2.0, 3.0


def closed_form(params: RobotParams = PARAMS, length: float = LENGTH, T: float = DURATION):
    J = (2 * params.m1 + params.m4 + 2 * params.Iz1 / params.r**2) * params.r**2
    R = params.N0 * (1 - params.l2 / params.l) * params.f1
    theta = length / params.r
    return {"J": J, "R": R, "theta": theta,
            "cost": 6 * J**2 * theta**2 / T**3 + 2 * R**2 * T}


def cube_sum(N: int, T: float = DURATION) -> float:
    """``sum_k (h_k / T)^3`` over the intervals of the optimum on a grid of N
    intervals evenly spaced in p: the node times follow from
    ``p/L = 3 tau^2 - 2 tau^3``. Near the ends, where the robot is slow, the
    intervals are long (``h ~ T (3N)^(-1/2)``), so the sum falls as ``N^(-3/2)``."""
    target, lo, hi = np.arange(N + 1) / N, np.zeros(N + 1), np.ones(N + 1)
    for _ in range(60):  # bisection: 3 tau^2 - 2 tau^3 rises monotonically on [0, 1]
        mid = 0.5 * (lo + hi)
        low = 3 * mid**2 - 2 * mid**3 < target
        lo, hi = np.where(low, mid, lo), np.where(low, hi, mid)
    return float(np.sum(np.diff(0.5 * (lo + hi)) ** 3))


def problem(layout: str, scheme: str, N: int) -> VelocityProfileProblem:
    path = Path([Line((0.0, 0.0), 0.0, LENGTH)])
    dynamics = PathDynamics(PathTracking(path, PARAMS, layout), wheel_loads="paper")  # eq. (18) loads
    return VelocityProfileProblem(dynamics, "min-torque",
                                  scheme=scheme, intervals=N)


@pytest.mark.parametrize("scheme", ["hermite-simpson", "radau-2", "radau-3", "radau-5", "legendre-2",
                                    "legendre-3", "legendre-5"])
def test_collocation_is_exact(scheme):
    """The optimum's acceleration is linear in time, which the piecewise-linear
    control represents exactly; the cubic p(t) is then reproduced at the nodes by
    every scheme of order >= 3 (Hermite-Simpson 4, Radau IIA 2D - 1, Gauss 2D), and
    the quadrature is exact for the quadratic integrand M^2. So J* to the solver's
    tolerance on a coarse grid (N = 10), for both layouts."""
    ref = closed_form()
    for layout in Layout:
        result = problem(layout.value, scheme, 10).solve(gamma=0.0, duration=DURATION)
        assert result.success, result.message
        assert result.objective == pytest.approx(ref["cost"], rel=1e-9)


@pytest.mark.parametrize("scheme", ["hermite-simpson", "radau-3", "legendre-3"])
def test_torque_profile_is_exact(scheme):
    """With states of degree >= 3 the whole profile is the closed form:
    M1 = M2 = (J/2) ddalpha(t) + R, v_A = r dalpha(t), beta constant, on the solution grid."""
    ref = closed_form()
    result = problem("propelling", scheme, 10).solve(gamma=0.0, duration=DURATION)
    h = result.histories
    tau = h["t"] / DURATION
    M = ref["J"] / 2 * ref["theta"] / DURATION**2 * (6 - 12 * tau) + ref["R"]
    np.testing.assert_allclose(h["M1"], M, rtol=0, atol=1e-7)
    np.testing.assert_allclose(h["M2"], M, rtol=0, atol=1e-7)
    np.testing.assert_allclose(h["v_A"], PARAMS.r * ref["theta"] / DURATION * 6 * tau * (1 - tau),
                               rtol=0, atol=1e-8)
    np.testing.assert_allclose(h["beta"], 0.0, atol=1e-12)


def test_trapezoidal_error_scales_with_the_interval_cubes():
    """The trapezoidal rule integrates the quadratic dp (into p) and the quadratic
    M^2 (into the cost) with a local error of h^3/12 times a second derivative
    that is constant along this optimum, so the excess over J* is proportional to
    sum_k h_k^3 (``cube_sum``): the ratio stays put as N doubles (observed 1.37,
    1.33, 1.30, 1.28 for N = 10 ... 80; 10 % allowed), while the excess itself falls
    by ~3 per doubling."""
    ref = closed_form()
    ratios = []
    for N in (20, 40):
        result = problem("dragging", "trapezoidal", N).solve(gamma=0.0, duration=DURATION)
        assert result.success, result.message
        excess = result.objective / ref["cost"] - 1
        assert excess > 0
        ratios.append(excess / cube_sum(N))
    assert ratios[1] == pytest.approx(ratios[0], rel=0.10)
    assert 1.0 < ratios[0] < 2.0


def test_closed_form_is_a_minimum_of_the_model():
    """The closed form against the model's own dynamics: the torques of the cubic
    profile (evaluated by PathDynamics) are M1 = M2 = (J/2) ddalpha + R, and
    the cost of another rest-to-rest profile (quintic) is higher."""
    ref = closed_form()
    dyn = PathDynamics(PathTracking(Path([Line((0.0, 0.0), 0.0, LENGTH)]), PARAMS, "dragging"),
                       wheel_loads="paper")
    tau = np.linspace(0.0, 1.0, 2001)
    costs = {}
    for name, (s, ds, dds) in {
            "cubic": (3 * tau**2 - 2 * tau**3, 6 * tau - 6 * tau**2, 6 - 12 * tau),
            "quintic": (10 * tau**3 - 15 * tau**4 + 6 * tau**5, 30 * tau**2 - 60 * tau**3 + 30 * tau**4,
                        60 * tau - 180 * tau**2 + 120 * tau**3)}.items():
        p, dp, ddp = LENGTH * s, LENGTH * ds / DURATION, LENGTH * dds / DURATION**2
        out = dyn.evaluate(p, dp, ddp, 0.0, PARAMS.vector())
        np.testing.assert_allclose(out["M1"], out["M2"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(out["M1"], ref["J"] / 2 * ddp / PARAMS.r + ref["R"], rtol=0,
                                   atol=1e-12)
        M2sum = out["M1"] ** 2 + out["M2"] ** 2
        costs[name] = DURATION * np.trapezoid(M2sum, tau)
    assert costs["cubic"] == pytest.approx(ref["cost"], rel=1e-6)
    assert costs["quintic"] > costs["cubic"] * (1 + 1e-3)

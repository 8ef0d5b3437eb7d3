"""The robot on its path with the loads from the dynamics, against the full model (``Robot``)."""

import numpy as np
import pytest

from twr_opt import Robot, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.path_dynamics import SIGN_WIDTH
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

PARAMS = RobotParams.paper()
GAMMA = np.pi / 24


@pytest.mark.parametrize("layout", ["dragging", "propelling"])
def test_outputs_are_the_full_dynamic_model(layout):
    """At moving samples (where the smoothed rolling signs of both are +-1 to 1e-12) every
    output of the path dynamics is the Robot's, bracket angle and caster contact included."""
    dyn = PathDynamics(PathTracking(paper_path(), PARAMS, layout))
    rng = np.random.default_rng(3)
    p = rng.uniform(0, dyn.p_end, 200)
    dp, ddp = rng.uniform(0.2, 1.0, 200), rng.uniform(-1.0, 1.0, 200)
    out = dyn.evaluate(p, dp, ddp, GAMMA, PARAMS.vector())
    ref = Robot(PARAMS, layout).inverse_dynamics(out["beta"], out["dbeta"], out["ddbeta"],
                                                 out["v_A"] / PARAMS.r, out["dv_A"] / PARAMS.r, GAMMA,
                                                 psi=out["psi"])
    moving = (np.minimum(np.abs(out["dalpha1"]), np.abs(out["dalpha2"])) > 0.3) \
        & (np.minimum(np.abs(out["dalpha1"] / dp), np.abs(out["dalpha2"] / dp)) > 20 * SIGN_WIDTH)
    assert moving.sum() > 150
    for k in ("M1", "M2", "lam1", "lam2", "N1", "N2", "N3", "mu1", "mu2"):
        np.testing.assert_allclose(out[k][moving], getattr(ref, k)[moving], rtol=1e-9, atol=1e-9, err_msg=k)


def test_paper_and_dynamic_loads_differ_as_measured():
    """The caster carries less than eq. (18) says (the wheels' weight is not at S). At rest
    on level ground, about to move forward (the rolling resistance's normal forces f ahead of
    the wheel contacts, away from the caster), the lever rule about the wheel contacts gives
    N3 (l + l4) - (W - N3) f = m4 g l2: 18.8 N against eq. (18)'s 28.0 N."""
    p = np.linspace(0.01, 0.15, 5)  # on the lead line (p is the x of H: it ends at p = 0.18)
    zero = np.zeros_like(p)
    loads = {m: PathDynamics(PathTracking(paper_path(), PARAMS, "dragging"), wheel_loads=m)
             .evaluate(p, zero, zero, 0.0, PARAMS.vector()) for m in ("paper", "dynamic")}
    P = PARAMS
    W = (P.m1 + P.m2 + P.m4) * P.g
    lever = (P.m4 * P.g * P.l2 + W * P.f1) / (P.l + P.l4 + P.f1)
    np.testing.assert_allclose(loads["dynamic"]["N3"], lever, rtol=1e-9)
    assert np.all(loads["paper"]["N3"] > 27.9)


def test_per_wheel_friction_and_lift_off_limits_hold():
    """Min-time under friction 0.6 per wheel and no lift-off: the dense check finds the
    friction each wheel needs and every normal load within the limits (radau-3)."""
    dyn = PathDynamics(PathTracking(paper_path(), PARAMS, "dragging"))
    problem = VelocityProfileProblem(dyn, "min-time", scheme="radau-3", intervals=60,
                                     limits=["torque_limit", "wheel_speed_limit", "friction", "lift_off"])
    free = VelocityProfileProblem(dyn, "min-time", scheme="radau-3", intervals=60).solve(
        gamma=GAMMA, torque_limit=2.0, wheel_speed_limit=15.0)
    result = problem.solve(gamma=GAMMA, torque_limit=2.0, wheel_speed_limit=15.0, friction=0.6, lift_off=1.0)
    assert result.success and free.success
    assert result.duration > free.duration  # the limits cost time
    h = result.histories
    assert np.max(np.maximum(h["mu1"], h["mu2"])) <= 0.6 * (1 + 1e-6)
    assert min(np.min(h[k]) for k in ("N1", "N2", "N3")) >= 1.0 - 1e-6
    # The unconstrained optimum needs more friction than the floor gives: its verdict says so.
    assert not free.valid and any(f.check == "friction" for f in free.verdict.findings)

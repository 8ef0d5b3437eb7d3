"""A route's own friction limits in the checks: each segment's where it sets one, the solve's
(or, with none, a plausible ceiling) elsewhere; never the NLP's stand-in for 'none'."""

from pathlib import Path as FilePath

import numpy as np

from twr_opt import RobotParams
from twr_opt.model.validity import FRICTION_CEILING
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.judge import judge
from twr_opt.ocp.result import Overshoot
from twr_opt.path.route import Route
from twr_opt.path.tracking import PathTracking

RAMP = FilePath(__file__).parents[1] / "examples" / "routes" / "ramp.toml"  # friction 0.6 on the ramp only


def test_without_a_friction_of_its_own_a_solve_is_judged_against_the_ceiling_off_the_ramp():
    """The NLP gives the segments without a friction a stand-in of 1e3 (no limit); the verdict
    judged every segment against it, so a motion needing friction 2.25 off the ramp (a wheel
    slips on any floor) was valid as far as traction went, and the result reported friction 1000."""
    dyn = PathDynamics(PathTracking(Route.from_toml(RAMP), RobotParams.paper(), "propelling"))
    limits = {"torque_limit": 3.0, "wheel_speed_limit": 25.0}
    result = VelocityProfileProblem(dyn, "min-time", intervals=60, limits=list(limits)).solve(**limits)
    assert result.success
    assert "friction" not in result.limits
    d = result.dense
    off_ramp = d["p"] > 2.0 + 1e-9
    needed = np.max(np.where(d["N1"][off_ramp] > 0, d["mu1"][off_ramp], 0.0))
    assert needed > 1.5 * FRICTION_CEILING  # the case: far beyond any floor
    slips = [f for f in result.verdict.findings if f.check == "friction"]
    assert slips and all(f.limit == FRICTION_CEILING for f in slips), result.verdict.reasons
    assert max(f.amount for f in slips) >= needed - 1e-9


def _dense(mu: list[float], per_interval: int = 7) -> dict:
    """Two intervals of samples, drive wheel 1 needing ``mu[k]`` throughout interval ``k``."""
    n = 2 * per_interval
    mu1 = np.repeat(mu, per_interval).astype(float)
    return {"t": np.linspace(0.0, 1.0, n), "p": np.linspace(0.0, 1.0, n), "mu1": mu1, "mu2": 0.1 * np.ones(n),
            "N1": 10.0 * np.ones(n), "N2": 10.0 * np.ones(n), "N3": 10.0 * np.ones(n),
            "M1": np.ones(n), "M2": np.ones(n)}


def test_each_group_of_intervals_is_judged_on_its_own_limit():
    """Interval 0 on a segment of friction 0.6, interval 1 on one with none (the ceiling)."""
    frictions = np.repeat([0.6, np.nan], 7)
    quiet = Overshoot()
    over_own = judge(_dense([0.7, 0.9]), 7, {}, quiet, 0.0, frictions=frictions)
    assert [(f.check, f.limit) for f in over_own.findings] == [("friction", 0.6)]
    assert abs(over_own.findings[0].amount - 0.7) < 1e-12
    over_ceiling = judge(_dense([0.5, 1.2]), 7, {}, quiet, 0.0, frictions=frictions)
    assert [(f.check, f.limit) for f in over_ceiling.findings] == [("friction", FRICTION_CEILING)]
    assert judge(_dense([0.55, 0.95]), 7, {}, quiet, 0.0, frictions=frictions).valid


def test_the_check_at_rest_takes_the_friction_of_the_end_segment():
    """Holding on the 5 deg ramp needs friction 0.087 or so: its own 0.05 cannot set off from
    rest at the start, whatever the solve's friction elsewhere (0.8)."""
    from twr_opt.ocp.at_rest import RestLoads, end_refusal

    data = {"start": [0.0, 0.0], "heading": 0.0,
            "segment": [{"type": "line", "length": 2.0, "gamma": "5 deg", "friction": 0.05},
                        {"type": "line", "length": 1.0, "gamma": 0.0}]}
    dyn = PathDynamics(PathTracking(Route.from_dict(data), RobotParams.paper(), "dragging"))
    values = {"gamma": 0.0, "params": RobotParams.paper().vector(), "friction": 0.8}
    refused = end_refusal(RestLoads(dyn), values, ("friction",))
    assert refused is not None and refused[0] == "infeasible_friction", refused
    assert "friction 0.05 is below" in refused[1] and "p = 0" in refused[1], refused[1]
    own = data | {"segment": [data["segment"][0] | {"friction": 0.3}, data["segment"][1]]}
    dyn = PathDynamics(PathTracking(Route.from_dict(own), RobotParams.paper(), "dragging"))
    assert end_refusal(RestLoads(dyn), values, ("friction",)) is None


def test_a_failed_solve_retries_from_an_easier_problem_with_the_route_frictions_only():
    """The retry's easier problem (min-time on the trapezoidal scheme) was built with the
    route-only friction as a limit of its own, then asked for its value: a ValueError
    ("friction is required") out of a solve, and ``compare`` stopped with nothing written.
    Up 7.5 deg, a metre of friction 0.02 between two half-metre lines cannot be crossed (the
    robot slows by about 1.1 m/s^2 on it, from at most 1.24 m/s): a failure, after the retries."""
    data = {"start": [0.0, 0.0], "heading": 0.0,
            "segment": [{"type": "line", "length": 0.5}, {"type": "line", "length": 1.0, "friction": 0.02},
                        {"type": "line", "length": 0.5}]}
    dyn = PathDynamics(PathTracking(Route.from_dict(data), RobotParams.paper(), "dragging"))
    limits = {"torque_limit": 2.0, "wheel_speed_limit": 15.0}
    problem = VelocityProfileProblem(dyn, "min-time", scheme="radau-3", intervals=40, limits=list(limits))
    result = problem.solve(gamma=0.1309, **limits)
    assert not result.success and " then " in result.start, (result.status, result.start)


def test_a_route_friction_too_low_to_set_off_is_refused_up_front():
    """Setting off at 7.5 deg on a segment of friction 0.02 (holding needs 0.18): the NLP's
    check at rest names it (it went to IPOPT, which blamed the torque or the wheel speed)."""
    data = {"start": [0.0, 0.0], "heading": 0.0,
            "segment": [{"type": "line", "length": 1.0, "friction": 0.02}, {"type": "line", "length": 1.0}]}
    dyn = PathDynamics(PathTracking(Route.from_dict(data), RobotParams.paper(), "dragging"))
    limits = {"torque_limit": 2.0, "wheel_speed_limit": 15.0}
    problem = VelocityProfileProblem(dyn, "min-time", intervals=40, limits=list(limits))
    result = problem.solve(gamma=0.1309, **limits)
    assert result.status == "infeasible_friction", result.message
    assert "friction 0.02 is below" in result.message

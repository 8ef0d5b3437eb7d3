"""The NLP handed to IPOPT: expanded to scalar operations where that is cheap to
differentiate, kept as the matrix graph where the expansion is large (the drive's
and the traction's outputs on a Gauss grid); both give the same optimum."""

import math
from pathlib import Path

import casadi as ca
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.drive.params import DriveParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem, oracle, problem
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

DRIVE = DriveParams.from_toml(Path(__file__).parents[1] / "examples" / "drives" / "gearmotor_24v_40to1.toml")
LIMITS = ("drive", "friction", "lift_off")


def dynamics() -> PathDynamics:
    return PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))


def test_plain_limits_are_expanded_and_the_drive_on_radau_is_not():
    plain = VelocityProfileProblem(dynamics(), "min-time", intervals=40)
    heavy = VelocityProfileProblem(dynamics(), "min-time", scheme="radau-3", intervals=40, limits=LIMITS)
    assert plain._oracle.is_a("SXFunction") and heavy._oracle.is_a("MXFunction")


def test_both_forms_give_the_same_optimum(monkeypatch):
    values = {"gamma": math.pi / 24, "drive": DRIVE, "friction": 0.8, "lift_off": 1.0}
    as_mx = VelocityProfileProblem(dynamics(), "min-time", scheme="radau-3", intervals=40, limits=LIMITS)
    monkeypatch.setattr(oracle, "SX_PER_VARIABLE", math.inf)
    as_sx = VelocityProfileProblem(dynamics(), "min-time", scheme="radau-3", intervals=40, limits=LIMITS)
    assert as_sx._oracle.is_a("SXFunction") and isinstance(as_mx._oracle, ca.Function)
    a, b = as_mx.solve(**values), as_sx.solve(**values)
    assert a.success and b.success
    assert a.duration == pytest.approx(b.duration, rel=1e-9) and a.iterations == b.iterations


def test_a_solver_with_other_options_reuses_the_derivatives_to_the_same_result(monkeypatch):
    """A second IPOPT solver of one problem (a warm start's options, a user's) takes the
    first one's derivative functions instead of generating them again: the same
    iterations and optimum as a solver built afresh with those options."""
    values = {"gamma": math.pi / 24, "torque_limit": 2.0, "wheel_speed_limit": 15.0}
    shared = VelocityProfileProblem(dynamics(), "min-time", scheme="radau-3", intervals=40)
    monotone = {"mu_strategy": "monotone"}
    monkeypatch.setattr(problem, "IPOPT_DEFAULTS", problem.IPOPT_DEFAULTS | monotone)
    fresh = VelocityProfileProblem(dynamics(), "min-time", scheme="radau-3", intervals=40)  # built monotone
    a, b = shared.solve(**values, ipopt=monotone), fresh.solve(**values, ipopt=monotone)
    assert len(shared._solvers) == 2 and len(fresh._solvers) == 1
    assert a.success and b.success and a.iterations == b.iterations and a.objective == b.objective

"""A cold solve that does not converge is repeated with IPOPT's other barrier rules
(``problem._FALLBACKS``), and the result counts every attempt's iterations and time.

The case that needed it, time-energy with the 12 V 60:1 gearmotor on level ground
(the adaptive quality-function rule cycles there until its iteration limit), is in
the robustness suite (tests/test_robustness.py); here the mechanism, forced by an
iteration limit no rule meets."""

import math
from functools import cache

import pytest

from twr_opt import Layout, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.interrupt import STALL_AFTER, STALL_WINDOW, _cycles
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

LIMITS = {"torque_limit": 2.0, "wheel_speed_limit": 15.0}


@cache
def problem() -> VelocityProfileProblem:
    dyn = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))
    return VelocityProfileProblem(dyn, "min-time", scheme="trapezoidal", intervals=40)


def test_every_barrier_rule_is_tried_and_counted_before_a_failure():
    one = problem().solve(gamma=math.pi / 24, **LIMITS, ipopt={"max_iter": 2, "mu_oracle": "loqo"})
    assert one.start == "cold" and one.status == "Maximum_Iterations_Exceeded"
    assert one.iterations == 2
    result = problem().solve(gamma=math.pi / 24, **LIMITS, ipopt={"max_iter": 2})
    assert not result.success and result.status == "Maximum_Iterations_Exceeded"
    assert result.start == "cold then loqo then monotone"
    assert result.iterations == 3 * 2  # all three attempts


def test_a_rule_of_the_callers_own_is_kept():
    for rule in ({"mu_strategy": "monotone"}, {"mu_oracle": "probing"}):
        result = problem().solve(gamma=0.0, **LIMITS, ipopt={"max_iter": 2} | rule)
        assert result.start == "cold" and result.iterations == 2


def test_a_solve_that_converges_is_not_repeated_and_a_failed_warm_start_goes_on_cold():
    solved = problem().solve(gamma=0.0, **LIMITS)
    assert solved.success and solved.start == "cold"
    warm = problem().solve(gamma=0.01, **LIMITS, warm=True, ipopt={"max_iter": 2})
    assert warm.start == "warm then cold then loqo then monotone"
    assert warm.iterations == 4 * 2


def test_a_cycle_is_told_from_progress():
    """The stall rule (interrupt.STALL_AFTER): a two-step cycle of the objective after
    enough iterations, not a slow descent, not a short run, not a converged one."""
    n = STALL_AFTER + STALL_WINDOW
    cycle = [15.26 + 0.013 * (k % 2) for k in range(n)]
    assert _cycles(cycle)
    assert not _cycles(cycle[:STALL_AFTER - 1])
    assert not _cycles([15.3 - 0.01 * math.log1p(k) for k in range(n)])  # slow progress
    assert not _cycles([15.3] * n)  # converged: no steps
    zig_zag_descent = [15.3 - 5e-4 * k + 1e-3 * (k % 2) for k in range(n)]  # up and down, net down
    assert not _cycles(zig_zag_descent)
    drifting_cycle = [15.26 - 1e-5 * k + 0.013 * (k % 2) for k in range(n)]  # as IPOPT's was
    assert _cycles(drifting_cycle)


def test_the_easier_start_of_each_objective_and_scheme():
    from twr_opt.ocp.fallbacks import EasierStart
    from twr_opt.ocp.spec import objective_spec

    names = {(o, s): EasierStart(VelocityProfileProblem, None, objective_spec(o), s, None, (), False).name
             for o in ("min-torque", "min-energy", "min-time", "time-energy")
             for s in ("trapezoidal", "hermite-simpson")}
    assert names == {("min-torque", "trapezoidal"): None, ("min-torque", "hermite-simpson"): None,
                     ("min-energy", "trapezoidal"): "from min-torque",
                     ("min-energy", "hermite-simpson"): "from min-torque",
                     ("min-time", "trapezoidal"): None, ("min-time", "hermite-simpson"): "from trapezoidal",
                     ("time-energy", "trapezoidal"): None,
                     ("time-energy", "hermite-simpson"): "from trapezoidal"}


def test_min_energy_downhill_that_no_barrier_rule_solves_cold_solves_from_min_torque():
    """The 12 V 20:1 drive at T = 8 s down pi/24 (fallbacks.py): every rule failed cold; the
    result must be the optimum a solve started from the min-torque solution reaches."""
    from pathlib import Path

    from twr_opt.drive.params import DriveParams

    drive = DriveParams.from_toml(Path(__file__).resolve().parent.parent / "examples" / "drives"
                                  / "gearmotor_12v_20to1.toml")
    dyn = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))
    limits = ("friction", "lift_off", "drive")
    values = {"gamma": -math.pi / 24, "duration": 8.0, "friction": 0.8, "lift_off": 1.0, "drive": drive}
    problem = VelocityProfileProblem(dyn, "min-energy", "hermite-simpson", intervals=100, limits=limits)
    result = problem.solve(**values)
    assert result.success, result.message
    easy = VelocityProfileProblem(dyn, "min-torque", scheme="hermite-simpson", nodes=problem.model.p_nodes,
                                  limits=limits).solve(**values)
    again = VelocityProfileProblem(dyn, "min-energy", scheme="hermite-simpson", nodes=problem.model.p_nodes,
                                   limits=limits).solve(**values, guess=easy, ipopt={"mu_oracle": "loqo"})
    assert again.success
    assert result.objective == pytest.approx(again.objective, rel=1e-6)

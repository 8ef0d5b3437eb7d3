"""A failed solve says what stopped it: IPOPT's finding (no motion within the limits, or
no convergence) and the limits the last iterate uses up, the drive's current and voltage
among them, with a hint where a fixed duration may be below the least time."""

import math
from functools import cache
from pathlib import Path

from twr_opt import Layout, RobotParams
from twr_opt.drive.params import DriveParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

DRIVES = Path(__file__).resolve().parent.parent / "examples" / "drives"


@cache
def dynamics() -> PathDynamics:
    return PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))


def test_a_duration_below_the_least_time_says_so_and_is_not_repeated():
    """The least time of the same limits on the same grid: the cone program's on the
    trapezoidal scheme, the min-time NLP's on another (each its own grid's)."""
    for scheme in ("trapezoidal", "radau-3"):
        least = VelocityProfileProblem(dynamics(), "min-time", scheme=scheme, intervals=40).solve(
            gamma=math.pi / 24, torque_limit=2.0, wheel_speed_limit=15.0)
        assert least.success
        problem = VelocityProfileProblem(dynamics(), "min-torque", scheme=scheme, intervals=40,
                                         limits=("torque_limit", "wheel_speed_limit"))
        result = problem.solve(gamma=math.pi / 24, duration=0.8 * least.duration, torque_limit=2.0,
                               wheel_speed_limit=15.0)
        assert not result.success
        expected = f"is below the least time these limits allow on this grid, {least.duration:.4g} s"
        assert expected in result.message, result.message
        assert result.start == "cold"  # no other barrier rule tried: none would meet it
        assert "(limit 2 N m)" in result.message or "(limit 15 rad/s)" in result.message, result.message
        # just above it, it solves
        assert problem.solve(gamma=math.pi / 24, duration=1.01 * least.duration, torque_limit=2.0,
                             wheel_speed_limit=15.0).success


def test_a_drive_too_slow_for_the_duration_names_its_voltage():
    drive = DriveParams.from_toml(DRIVES / "gearmotor_12v_120to1.toml")  # its least time: ~10 s
    problem = VelocityProfileProblem(dynamics(), "min-energy", intervals=40, limits=("drive",))
    result = problem.solve(gamma=0.0, duration=8.0, drive=drive)
    assert not result.success
    assert result.status == "Infeasible_Problem_Detected", result.status
    assert "is below the least time these limits allow on this grid" in result.message, result.message
    assert "IPOPT found no motion within the limits" in result.message
    assert "motor voltage" in result.message, result.message
    assert f"(limit {drive.voltage:g} V)" in result.message, result.message


def test_once_the_cone_program_has_found_the_least_time_a_shorter_duration_is_refused_up_front():
    """A sweep of T below the least time pays one failed solve, not one a point: the cone
    program's least time is exact on the trapezoidal grid. The NLP's (another scheme) is a local
    optimum: there every duration is still tried."""
    limits = {"gamma": math.pi / 24, "torque_limit": 2.0, "wheel_speed_limit": 15.0}
    problem = VelocityProfileProblem(dynamics(), "min-torque", intervals=40, limits=tuple(limits)[1:])
    first = problem.solve(duration=3.0, **limits)
    assert not first.success and first.iterations > 0 and "is below the least time" in first.message
    assert "torque limit 2 N m, wheel speed limit 15 rad/s" in first.message, first.message
    again = problem.solve(duration=4.0, **limits)
    assert again.status == "infeasible_duration" and again.iterations == 0, again.status
    least = float(again.message.split("on this grid, ")[1].split(" s")[0])
    assert again.message.startswith(f"T = 4 s is below the least time these limits allow on this grid, "
                                    f"{least:.4g} s")
    assert problem.solve(duration=1.02 * least, **limits).success  # above it: solved
    # another case (slope) is its own: solved or failed, not refused from the first
    other = problem.solve(duration=4.0, **(limits | {"gamma": 0.0}))
    assert other.status != "infeasible_duration"
    radau = VelocityProfileProblem(dynamics(), "min-torque", scheme="radau-3", intervals=20,
                                   limits=tuple(limits)[1:])
    for T in (3.0, 4.0):
        tried = radau.solve(duration=T, **limits)
        assert not tried.success and tried.iterations > 0 and "is below the least time" in tried.message


def test_a_caster_that_lifts_mid_path_is_named_not_the_friction():
    """A heavier robot, its centre of mass ahead (m4 = 15 kg, l2 = 0.02 m, r = 0.1 m) on the
    paper's slope: at rest on the sine at p = 2.22 m its caster's load is -6.0 N, and no slow
    motion keeps it loaded. Min-torque under the traction limits fails; the diagnosis named the
    friction the last iterate used (0.65 of 0.8: not binding) and not the caster's load, held at
    its margin there, which it did not look at."""
    params = RobotParams.paper().replace(m4=15.0, l2=0.02, r=0.1)
    dyn = PathDynamics(PathTracking(paper_path(), params, Layout.PROPELLING))
    problem = VelocityProfileProblem(dyn, "min-torque", intervals=60, limits=("friction", "lift_off"))
    result = problem.solve(gamma=math.pi / 24, duration=19.142, friction=0.8, lift_off=1.0)
    assert not result.success
    named = result.message.split("at the last iterate:")[1]
    assert "normal load N3" in named and "(limit >= 1 N)" in named, result.message
    assert "friction needed" not in named, result.message

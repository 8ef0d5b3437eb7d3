"""The drive in the optimiser: its envelope as the limits, the battery energy as the objective."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from twr_opt import RobotParams
from twr_opt.drive import DriveParams, electrical, load_drives
from twr_opt.ocp import PathDynamics, VelocityProfileProblem, drive_smoothing
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

GAMMA = np.pi / 24
DRIVES = {d.name: d for d in load_drives([Path(__file__).parents[1] / "examples" / "drives"])}
COMFORTABLE = DRIVES["24 V gearmotor 40:1"]
MARGINAL = DRIVES["12 V gearmotor 60:1"]


@pytest.fixture(scope="module")
def dynamics():
    return PathDynamics(PathTracking(paper_path(), RobotParams.paper(), "dragging"))


@pytest.fixture(scope="module")
def min_time(dynamics):
    return VelocityProfileProblem(dynamics, "min-time", intervals=60, limits=["drive"])


def exact(drive: DriveParams, h: dict) -> dict:
    return electrical(drive, h["t"], h["dalpha1"], h["dalpha2"], h["ddalpha1"], h["ddalpha2"],
                      h["M1"], h["M2"])


def test_ideal_drive_equals_the_box_limits(dynamics, min_time):
    """eta = 1, no rotor, a supply that never binds: the envelope is |M_i| <= n k_t I_peak
    (the gearbox factor is 1/n both ways, so the smoothing has nothing to blend)."""
    ideal = dataclasses.replace(COMFORTABLE, efficiency=1.0, rotor_inertia=0.0, voltage=1e4)
    box = ideal.gear_ratio * ideal.torque_constant * ideal.current_peak
    with_drive = min_time.solve(gamma=GAMMA, drive=ideal)
    boxes = VelocityProfileProblem(dynamics, "min-time", intervals=60).solve(
        gamma=GAMMA, torque_limit=box, wheel_speed_limit=1e4 / (ideal.torque_constant * ideal.gear_ratio))
    assert with_drive.success and boxes.success
    assert with_drive.duration == pytest.approx(boxes.duration, rel=1e-8)


@pytest.mark.parametrize("drive", [COMFORTABLE, MARGINAL], ids=lambda d: d.name)
def test_min_time_holds_the_envelope_at_the_nodes(min_time, drive):
    result = min_time.solve(gamma=GAMMA, drive=drive)
    assert result.success
    e = exact(drive, result.histories)
    # The NLP's gearbox switch is smoothed (DRIVE_EPS): within its band the current is
    # overstated, so the exact current stays within the limit up to the bias at rest.
    assert np.max(np.abs(np.r_[e["I1"], e["I2"]])) <= drive.current_peak * (1 + 1e-3)
    assert np.max(np.abs(np.r_[e["V1"], e["V2"]])) <= drive.voltage * (1 + 1e-3)
    # ...and a limit binds: the motion is as fast as the drive allows.
    ratio = max(np.max(np.abs(np.r_[e["I1"], e["I2"]])) / drive.current_peak,
                np.max(np.abs(np.r_[e["V1"], e["V2"]])) / drive.voltage)
    assert ratio > 0.99
    assert np.isfinite(result.battery_energy) and result.battery_energy > 0


def test_min_energy_beats_the_papers_motion(dynamics):
    """At the paper's duration the least-energy profile needs less battery energy
    than the paper's take-off, 0.3 m/s, braking (by the exact model of both)."""
    problem = VelocityProfileProblem(dynamics, "min-energy", intervals=100, limits=["drive"])
    T, traj = problem.paper_guess
    out = dynamics.evaluate(traj.p, traj.dp, traj.ddp, GAMMA, RobotParams.paper().vector())
    paper = exact(MARGINAL, {"t": traj.t, **out})
    paper_energy = float(np.trapezoid(paper["P_battery"], traj.t))
    result = problem.solve(gamma=GAMMA, drive=MARGINAL, duration=T)
    assert result.success
    assert result.battery_energy < 0.98 * paper_energy


def test_rms_current_limit_holds(dynamics):
    problem = VelocityProfileProblem(dynamics, "min-energy", intervals=100, limits=["drive", "current_rms"])
    tight = dataclasses.replace(MARGINAL, current_continuous=1.1)
    result = problem.solve(gamma=GAMMA, drive=tight, duration=19.14)
    assert result.success
    t = result.histories["t"]
    e = exact(tight, result.histories)
    T, (wait, _) = result.duration, result.dwell
    assert wait > 0 and t[0] == 0.0 and t[1] == pytest.approx(wait)  # at rest, then off at the node
    for i in ("I1", "I2"):
        # At rest through the wait (the first sample), then the motion's nodes.
        heat = wait * e[i][0] ** 2 + np.trapezoid(e[i][1:] ** 2, t[1:])
        assert np.sqrt(heat / T) <= tight.current_continuous * (1 + 1e-4)
    assert max(np.sqrt((wait * e[i][0] ** 2 + np.trapezoid(e[i][1:] ** 2, t[1:])) / T)
               for i in ("I1", "I2")) > 0.999 * tight.current_continuous  # it binds


def test_a_drive_that_cannot_hold_the_robot_is_refused(min_time):
    weak = dataclasses.replace(MARGINAL, current_peak=0.2, current_continuous=0.1)
    result = min_time.solve(gamma=GAMMA, drive=weak)
    assert not result.success and result.status == "infeasible_drive"
    assert "current_peak" in result.message and "p = " in result.message


def test_drive_arguments_are_checked(dynamics, min_time):
    with pytest.raises(ValueError, match="drive"):
        min_time.solve(gamma=GAMMA)
    with pytest.raises(ValueError, match="min-energy needs drive"):
        VelocityProfileProblem(dynamics, "min-energy", intervals=20, limits=["torque_limit"])
    boxes = VelocityProfileProblem(dynamics, "min-time", intervals=20)
    with pytest.raises(ValueError, match="without a drive"):
        boxes.solve(gamma=GAMMA, torque_limit=2.0, wheel_speed_limit=15.0, drive=MARGINAL)


def test_battery_energy_is_checked_against_the_exact_model(dynamics):
    """The trapezoidal rule lets the battery power zig-zag between the nodes: its quadrature
    then understates the energy (by ~10 % at N = 100) and the verdict says so; the default
    scheme of min-energy (hermite-simpson) meets the exact model to the smoothing's ~0.1 %."""
    duration = 19.14
    trapezoidal = VelocityProfileProblem(dynamics, "min-energy", scheme="trapezoidal", intervals=100,
                                         limits=["drive"]).solve(gamma=GAMMA, drive=COMFORTABLE,
                                                                 duration=duration)
    default = VelocityProfileProblem(dynamics, "min-energy", intervals=100, limits=["drive"])
    assert default.scheme.name == "hermite-simpson"
    good = default.solve(gamma=GAMMA, drive=COMFORTABLE, duration=duration)
    assert trapezoidal.success and good.success
    assert any("battery energy" in r for r in trapezoidal.verdict.reasons)
    assert not any("battery energy" in r for r in good.verdict.reasons)
    assert good.objective == pytest.approx(good.battery_energy, rel=5e-3)


def _battery_finding(result) -> str:
    (found,) = [f.message for f in result.verdict.findings if "battery energy" in f.message]
    return found


def test_a_battery_miss_of_the_smoothing_is_named_as_such(dynamics, monkeypatch):
    """Downhill the least-energy motion coasts near zero wheel power, where the optimiser's
    smoothed drive model is widest: its energy (26.5 J) is 2.4 % above the exact model's
    (25.9 J), the smoothed model itself 2.3 % on the same samples. Left at that width (no
    sharpening rounds), the finding says so, not that the quadrature (hermite-simpson
    already) should be refined."""
    monkeypatch.setattr(drive_smoothing, "SHARPEN_ROUNDS", 0)
    problem = VelocityProfileProblem(dynamics, "min-energy", intervals=100, limits=["drive"])
    result = problem.solve(gamma=-GAMMA, duration=12.0, drive=DRIVES["12 V gearmotor 120:1"])
    assert result.success and not result.valid and result.drive_eps == 0.2
    found = _battery_finding(result)
    assert "smoothed 0.2 W wide" in found and "quadrature" not in found and "hermite-simpson" not in found


def test_the_smoothing_is_narrowed_until_the_battery_energy_holds(dynamics, monkeypatch):
    """The same run by default: re-solved warm at 0.1 and 0.05 W, where the smoothed model is
    within half the tolerance of the exact one; the result is valid, and the exact model's
    energy of its motion is below that of the motion found at 0.2 W (the optimiser's model
    is nearer the exact one), as is the optimiser's own figure (within the tolerance of it)."""
    problem = VelocityProfileProblem(dynamics, "min-energy", intervals=100, limits=["drive"])
    drive = DRIVES["12 V gearmotor 120:1"]
    sharp = problem.solve(gamma=-GAMMA, duration=12.0, drive=drive)
    monkeypatch.setattr(drive_smoothing, "SHARPEN_ROUNDS", 0)
    wide = problem.solve(gamma=-GAMMA, duration=12.0, drive=drive)
    assert sharp.valid, sharp.verdict.reasons
    assert sharp.start == "cold then sharpened" and sharp.drive_eps == 0.05
    assert sharp.iterations > wide.iterations and sharp.solve_time > wide.solve_time  # every round counted
    assert abs(sharp.battery_energy_smoothed - sharp.battery_energy) <= 5e-3 * sharp.battery_energy
    assert sharp.objective == pytest.approx(sharp.battery_energy, rel=1e-2)
    assert sharp.battery_energy < wide.battery_energy - 1e-3 * wide.battery_energy


def test_the_battery_is_judged_only_where_it_is_minimised(dynamics):
    """Min-torque with a drive downhill: the optimiser's smoothed battery energy is 7 % off the
    exact one (0.2 W wide, coasting), but it steers nothing there: the result is valid, with
    the exact model's energy, and no round narrows the smoothing."""
    problem = VelocityProfileProblem(dynamics, "min-torque", intervals=100, limits=["drive"])
    result = problem.solve(gamma=-GAMMA, duration=20.0, drive=DRIVES["12 V gearmotor 120:1"])
    assert result.valid, result.verdict.reasons
    assert result.start == "cold" and result.drive_eps == 0.2
    assert result.battery_energy_smoothed > 1.05 * result.battery_energy > 0


def test_a_battery_miss_of_the_quadrature_is_named_as_such(dynamics):
    """The trapezoidal rule misses the battery power between the nodes (4.4 % at N = 100):
    refine, or use hermite-simpson."""
    problem = VelocityProfileProblem(dynamics, "min-energy", scheme="trapezoidal", intervals=100,
                                     limits=["drive"])
    result = problem.solve(gamma=0.0, duration=12.0, drive=COMFORTABLE)
    assert result.success and not result.valid
    found = _battery_finding(result)
    assert "quadrature" in found and "hermite-simpson" in found and "smoothed" not in found


def test_a_cold_solve_that_stalls_starts_again_on_a_smoother_drive_model(monkeypatch):
    """Min-energy with the 12 V 20:1 drive downhill in 8 s (dragging) stalls cold at 0.2 W: started
    again at 1.6 W and halved back, it reaches the optimum that the fallbacks (fallbacks.py: LOQO's
    barrier rule, then from the min-torque optimum) found (the same exact energy), in fewer iterations."""
    from twr_opt.ocp import problem as problem_module

    dynamics = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), "dragging"))
    drive = DRIVES["12 V gearmotor 20:1"]
    problem = VelocityProfileProblem(dynamics, "min-energy", intervals=100, limits=["drive"])
    wider = problem.solve(gamma=-GAMMA, duration=8.0, drive=drive)
    monkeypatch.setattr(problem_module, "from_wider", lambda failed, solve, eps: failed)
    chain = problem.solve(gamma=-GAMMA, duration=8.0, drive=drive)
    assert wider.valid and chain.valid, (wider.verdict.reasons, chain.verdict.reasons)
    assert wider.start == "cold then from 1.6 W then sharpened"
    assert chain.start.startswith("cold then loqo then ")  # the barrier rules and easier starts after it
    assert wider.battery_energy == pytest.approx(chain.battery_energy, rel=1e-4)
    assert wider.iterations < chain.iterations


@pytest.mark.parametrize("scheme", ["radau-3", "legendre-2", "hermite-simpson"])
@pytest.mark.parametrize("route", ["paper", "ramp"])
def test_the_drive_limits_hold_wherever_the_torque_limit_does(scheme, route):
    """Current and voltage (6 rows a point) at every point the torque limit (2 rows) is imposed
    at: the evaluation points, and the nodes and joints they miss (a route's grades change there)."""
    from twr_opt.path.route import Route

    path = paper_path() if route == "paper" else Route.from_toml(Path(__file__).parents[1] / "examples" /
                                                                  "routes" / f"{route}.toml")
    dynamics = PathDynamics(PathTracking(path, RobotParams.paper(), "dragging"))
    rows = {limits: VelocityProfileProblem(dynamics, "min-torque", scheme=scheme, intervals=12,
                                           limits=limits).nlp.nlp["g"].shape[0]
            for limits in ((), ("torque_limit",), ("drive",))}
    points = (rows[("torque_limit",)] - rows[()]) // 2
    assert points > 12 * (1 if scheme == "hermite-simpson" else 2)  # more than the evaluation points' share
    assert rows[("drive",)] - rows[()] == 6 * points

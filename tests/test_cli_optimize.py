"""``twr-opt optimize``: what it writes and prints, failed and invalid cases, and what it refuses.

Coarse grids (N = 20) keep most runs short: the command is under test here,
the optimisation in the tests/test_ocp_*.py modules. The numbers the
command writes are checked against what it does not compute itself: the
route's length and peak curvature in closed form, the static wheel loads by
hand (moments about the caster), the normal force balance, the drive's
formulas, a lower bound on the battery energy (the potential energy gained).
"""

import contextlib
import io
import json
import math

import numpy as np
import pytest

from twr_opt import RobotParams
from twr_opt.cli import main
from twr_opt.drive.params import DriveParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.histories import HISTORY_COLUMNS
from twr_opt.ocp.problem import MAX_INTERVALS
from twr_opt.paper.case import PaperSettings, run_case
from twr_opt.path.tracking import PathTracking

FAST = ["--intervals", "20"]
DRIVE = "examples/drives/gearmotor_24v_40to1.toml"
ELECTRICAL = ["ddalpha1", "ddalpha2", "w1", "w2", "tau1", "tau2", "I1", "I2", "V1", "V2", "P1", "P2",
              "P_battery"]
CASE_KEYS = {"layout", "gamma", "csv", "success", "valid", "reasons", "findings", "checks", "status",
             "message", "objective", "duration", "iterations", "solve_time_s", "peaks", "overshoot", "start",
             "paper", "battery_energy_J", "drive_smoothing_W", "mesh"}
COLUMNS = [*HISTORY_COLUMNS, "quadrature_weight"]  # a CSV's
FINDING_KEYS = {"check", "message", "amount", "limit", "t", "p"}
G = 9.81


def run(args):
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["optimize", *args])
    return code, stdout.getvalue(), stderr.getvalue()


def read_csv(path):
    """The columns of a CSV the command wrote, by name."""
    names = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return names, {k: data[:, i] for i, k in enumerate(names)}


@pytest.fixture(scope="module")
def min_torque_run(tmp_path_factory):
    """Both layouts, both default inclinations, the default duration, figures, the default mesh."""
    out = tmp_path_factory.mktemp("cli") / "optimize"
    code, stdout, stderr = run(["--objective", "min-torque", *FAST, "--out", str(out)])
    return code, out, stdout, stderr


def test_min_torque_run_writes_everything(min_torque_run):
    code, out, stdout, stderr = min_torque_run
    assert code == 0, stderr
    names = sorted(p.name for p in out.iterdir())
    cases = ["dragging_gamma_0deg", "dragging_gamma_7.5deg", "propelling_gamma_0deg",
             "propelling_gamma_7.5deg"]
    assert [n for n in names if n.endswith(".csv")] == [f"{c}.csv" for c in cases]
    assert [n for n in names if n.endswith(".png")] == sorted(f"optimal_{c}.png" for c in cases)
    assert "summary.json" in names and len(names) == 9
    assert not [p for p in out.parent.iterdir() if p.name.endswith(".partial")]
    summary = json.loads((out / "summary.json").read_text())
    paper_T = run_case(RobotParams.paper(), "dragging", 0.0, round_trip=False).duration
    for c in summary["cases"]:
        assert set(c) >= CASE_KEYS
        assert c["success"] is True and c["status"] == "Solve_Succeeded"
        assert c["valid"] is True and c["reasons"] == [] and c["findings"] == []
        assert {"lift-off", "friction", "limits between nodes", "model error"} <= set(c["checks"])
        assert c["battery_energy_J"] is None  # no drive
        assert c["mesh"]["intervals"] == 20 and len(c["mesh"]["solves"]) == 1  # no limit to refine for
        assert c["duration"] == pytest.approx(paper_T, rel=1e-9)  # the default: the paper's
        assert c["objective"] < c["paper"]["effort_N2m2s"]  # cheaper than the paper's profile
        assert set(c["overshoot"]) >= {"torque_Nm", "wheel_speed_rad_s", "friction", "lift_off_N"}
        assert set(c["peaks"]) == {"M1", "M2", "lam1", "lam2"}
        names, cols = read_csv(out / c["csv"])
        assert names == COLUMNS and {"N3", "mu1", "mu2"} <= set(names)
        # The solution grid of the default (trapezoidal) scheme: the 20 intervals' nodes,
        # and a sample at rest before and after the motion where the robot waits.
        waits = (c["wait_s"]["start"] > 0) + (c["wait_s"]["end"] > 0)
        assert cols["t"].size == 20 + 1 + waits and all(np.all(np.isfinite(v)) for v in cols.values())
        if c["gamma"] > 0:  # on the slope min-torque waits at the start, where holding is cheap
            assert c["wait_s"]["start"] > 1.0
        assert c["peaks"]["M1"] == pytest.approx(np.max(np.abs(cols["M1"])))
        assert cols["t"][-1] == pytest.approx(c["duration"], rel=1e-12)
        # The weights integrate as the NLP does (its trapezoid on the nodes, the waits at rest):
        # the optimum's int M^2 dt, and the duration.
        w = cols["quadrature_weight"]
        assert np.sum(w) == pytest.approx(c["duration"], rel=1e-12)
        assert np.sum(w * (cols["M1"] ** 2 + cols["M2"] ** 2)) == pytest.approx(c["objective"], rel=1e-9)
        # The dynamic loads balance the weight normal to the plane at every sample.
        weight = RobotParams.paper().total_mass * G * math.cos(c["gamma"])
        np.testing.assert_allclose(cols["N1"] + cols["N2"] + cols["N3"], weight, rtol=1e-9)
        assert (out / c["figure"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Every case solved on its own refined mesh, from cold.
    assert [c["start"] for c in summary["cases"]] == ["cold"] * 4
    assert set(summary["build_time_s"]) == {"dragging", "propelling"}
    assert summary["objective"] == "min-torque" and summary["scheme"] == "trapezoidal"
    assert summary["mesh"] == "refined" and summary["intervals"] == 20
    assert summary["all_succeeded"] is True and summary["all_valid"] is True
    assert summary["wheel_loads"] == "dynamic" and summary["drive"] is None
    # The units of every column, from one table.
    assert summary["columns"] == COLUMNS and list(summary["units"]) == COLUMNS
    assert summary["units"]["quadrature_weight"] == "s"
    assert summary["units"]["M1"] == "N m" and summary["units"]["mu1"] == "-" and summary["units"]["t"] == "s"
    assert summary["units"]["N3"] == "N" and summary["units"]["dalpha1"] == "rad/s"
    # The route as read: the paper's path, 0.5 m lines and one period of the sine.
    omega = 2 * math.pi / 2.45
    x = np.linspace(0.0, 2.45, 200_001)
    sine = np.trapezoid(np.hypot(1.0, omega * np.cos(omega * x)), x)
    assert summary["route"]["length"] == pytest.approx(1.0 + sine, rel=1e-6)
    assert summary["route"]["curvature_max"] == pytest.approx(omega**2, rel=1e-6)  # A0 omega^2 at a crest
    # The layouts side by side on stdout with the verdict, progress on stderr.
    head = stdout.splitlines()[0].split()
    assert head[0] == "gamma[rad]" and head[-2:] == ["dragging", "propelling"]
    valid_rows = [line.split() for line in stdout.splitlines() if line.split()[:1] == ["valid"]]
    assert len(valid_rows) == 2 and all(r[1:] == ["yes", "yes"] for r in valid_rows)
    assert "built in" in stderr and "wrote 9 files" in stderr


def test_fixed_mesh_resolves_warm(tmp_path):
    """One problem per layout on the grid given, re-solved warm across the inclinations."""
    out = tmp_path / "o"
    code, _, stderr = run(["--objective", "min-torque", "--mesh", "fixed", "--no-figures", *FAST,
                           "--out", str(out)])
    assert code == 0, stderr
    summary = json.loads((out / "summary.json").read_text())
    assert [c["start"] for c in summary["cases"]] == ["cold", "warm", "cold", "warm"]
    assert summary["mesh"] == "fixed" and all(t > 0 for t in summary["build_time_s"].values())


def test_cases_match_a_direct_solve(tmp_path):
    """Path and tracked-point options reach the problem: the CLI's objective is
    that of the API on the same settings."""
    out = tmp_path / "o"
    options = ["--amplitude", "0.8", "--period", "3", "--lead-in", "0.3", "--lead-out", "0.4",
               "--track-offset", "0.133"]
    code, _, stderr = run(["--objective", "min-torque", "--layout", "propelling", "--gamma", "pi/12",
                           "--duration", "25", "--scheme", "hermite-simpson", "--no-figures",
                           *options, *FAST, "--out", str(out)])
    assert code == 0, stderr
    case = json.loads((out / "summary.json").read_text())["cases"][0]
    path = PaperSettings(amplitude=0.8, period=3, lead_in=0.3, lead_out=0.4).path()
    dyn = PathDynamics(PathTracking(path, RobotParams.paper(), "propelling", 0.133))
    ref = VelocityProfileProblem(dyn, "min-torque", scheme="hermite-simpson", intervals=20).solve(
        gamma=math.pi / 12, duration=25.0)
    assert case["objective"] == pytest.approx(ref.objective, rel=1e-8)
    assert case["duration"] == pytest.approx(25.0)
    assert sorted(p.name for p in out.iterdir()) == ["propelling_gamma_15deg.csv", "summary.json"]


@pytest.mark.parametrize("objective, extra", [
    ("min-time", []), ("time-energy", ["--weight", "0.1"]),
])
def test_time_objectives_are_valid_by_default(tmp_path, objective, extra):
    """The defaults: torque 2 N m, wheel speed 15 rad/s, friction 0.8 per wheel, every load
    >= 1 N; refined until they hold between the nodes, so the result is valid."""
    out = tmp_path / "o"
    code, stdout, stderr = run(["--objective", objective, "--layout", "dragging", "--gamma", "0",
                                "--no-figures", *extra, *FAST, "--out", str(out)])
    assert code == 0, stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["limits"]["torque_limit"] == 2.0 and summary["limits"]["wheel_speed_limit"] == 15.0
    assert summary["limits"]["friction"] == 0.8 and summary["limits"]["lift_off"] == 1.0
    case = summary["cases"][0]
    assert case["success"] and case["valid"], case["reasons"]
    assert 4.0 < case["duration"] < case["paper"]["duration"] / 2
    solves = case["mesh"]["solves"]
    assert case["mesh"]["intervals"] == solves[-1]["intervals"] > 20 and len(solves) > 1  # refined
    assert solves[-1]["excess"] <= 1e-3
    _, cols = read_csv(out / case["csv"])
    assert np.max(np.abs(np.r_[cols["M1"], cols["M2"]])) <= 2.0 + 1e-6  # imposed at the nodes
    # The cone program holds each wheel's friction with the load shares iterated to 1e-5.
    assert np.max(np.r_[cols["mu1"], cols["mu2"]]) <= 0.8 * (1 + 1e-5)
    assert np.min(np.r_[cols["N1"], cols["N2"], cols["N3"]]) >= 1.0 - 1e-6
    if objective == "time-energy":
        assert summary["limits"]["weight"] == 0.1
        assert case["objective"] == pytest.approx(case["duration"] + 0.1 * case["effort_N2m2s"])


def test_without_traction_limits_min_time_is_invalid(tmp_path):
    """'none' drops the defaults: the fastest motion then lifts the caster (the
    verdict's amount is the least N3 of the dense check, below that of the CSV's
    grid) and the command exits 1 after writing."""
    out = tmp_path / "o"
    code, stdout, _ = run(["--objective", "min-time", "--layout", "dragging", "--gamma", "0",
                           "--friction", "none", "--lift-off", "none", "--out", str(out)])
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["limits"]["friction"] is None and summary["limits"]["lift_off"] is None
    case = summary["cases"][0]
    assert case["success"] is True and case["valid"] is False
    lift = [f for f in case["findings"] if f["check"] == "lift-off"]
    assert lift and set(lift[0]) == FINDING_KEYS and "caster" in lift[0]["message"]
    _, cols = read_csv(out / case["csv"])
    assert lift[0]["amount"] <= cols["N3"].min() < 0
    assert lift[0]["limit"] == 0.0
    assert any(r.startswith("lift-off: the caster's normal load N3") for r in case["reasons"])
    assert "INVALID dragging, gamma = 0: lift-off" in stdout
    assert (out / case["figure"]).exists()  # drawn, titled INVALID (output.optimize_files)


def test_too_short_a_duration_is_invalid_with_reasons(tmp_path):
    """T = 0.1 s for the 5.85 m path: a rest-to-rest motion over distance s in T needs
    |dv_A| >= 4 s / T^2 somewhere (bang-bang is the least), thousands of m/s^2 here,
    so kilonewtons of contact force that no wheel load carries. Invalid, exit 1,
    everything written."""
    out = tmp_path / "o"
    code, stdout, stderr = run(["--objective", "min-torque", "--layout", "dragging", "--gamma", "0",
                                "--duration", "0.1", "--out", str(out)])
    assert code == 1, stderr
    assert "1 case(s) INVALID" in stderr
    assert sorted(p.name for p in out.iterdir()) == [
        "dragging_gamma_0deg.csv", "optimal_dragging_gamma_0deg.png", "summary.json"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["all_succeeded"] is True and summary["all_valid"] is False
    case = summary["cases"][0]
    assert case["success"] is True and case["valid"] is False and case["duration"] == pytest.approx(0.1)
    checks = {f["check"] for f in case["findings"]}
    assert {"lift-off", "friction"} <= checks
    assert len(case["reasons"]) == len(case["findings"]) >= 2
    _, cols = read_csv(out / case["csv"])
    s_A = np.trapezoid(np.abs(cols["v_A"]), cols["t"])
    assert np.max(np.abs(cols["dv_A"])) >= 4 * s_A / 0.1**2 * 0.9  # the grid samples the peak coarsely
    assert min(f["amount"] for f in case["findings"] if f["check"] == "lift-off") < -1000.0  # kN pulls
    assert "INVALID dragging" in stdout and any(line.split()[:2] == ["valid", "NO"]
                                                for line in stdout.splitlines())


def test_steep_downhill_needs_more_friction_than_a_floor_has(tmp_path):
    """Propelling min-torque at gamma = -0.5 rad: a wheel needs friction above the
    ceiling of 1; the finding's amount is the most of the dense check (at least
    the CSV grid's)."""
    out = tmp_path / "o"
    code, stdout, _ = run(["--objective", "min-torque", "--layout", "propelling", "--gamma=-0.5",
                           "--no-figures", "--out", str(out)])
    assert code == 1
    case = json.loads((out / "summary.json").read_text())["cases"][0]
    assert case["valid"] is False
    friction = [f for f in case["findings"] if f["check"] == "friction"]
    assert friction and friction[0]["limit"] == 1.0
    _, cols = read_csv(out / case["csv"])
    grid_peak = np.max(np.r_[cols["mu1"], cols["mu2"]])
    assert grid_peak > 1.0 and friction[0]["amount"] >= grid_peak * (1 - 1e-9)
    assert "give --friction" in friction[0]["message"]


def test_mild_downhill_is_valid(tmp_path):
    """gamma = -0.3 rad is within the robot's means: valid, exit 0 (on 40 intervals: on 20 the
    optimiser's int M^2 misses the full model's by 2 % for the dragging layout, and says so)."""
    out = tmp_path / "o"
    code, _, stderr = run(["--objective", "min-torque", "--gamma=-0.3", "--no-figures", "--intervals", "40",
                           "--out", str(out)])
    assert code == 0, stderr
    assert all(c["valid"] for c in json.loads((out / "summary.json").read_text())["cases"])


def test_rolling_arm_from_a_params_file_is_invalid(tmp_path):
    """f1 = f2 = 0.5 m (six times the wheel radius): the rolling resistance lifts the wheels."""
    params = tmp_path / "robot.toml"
    params.write_text("f1 = 0.5\nf2 = 0.5\n")
    out = tmp_path / "o"
    code, stdout, _ = run(["--objective", "min-torque", "--layout", "propelling", "--gamma", "0",
                           "--params", str(params), "--no-figures", "--out", str(out)])
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["params"]["f1"] == 0.5
    case = summary["cases"][0]
    assert case["valid"] is False and any(r.startswith("lift-off") for r in case["reasons"])
    assert "INVALID propelling" in stdout


def test_a_caster_with_mass_is_optimised_on_the_dynamic_loads(tmp_path):
    """The paper's load model has a massless caster: the paper's case of a design with m3 > 0
    was computed on it and refused the run (exit 2). Its profile is now on the dynamic loads,
    as the optimisation is, and the caster's mass costs torque up the slope."""
    efforts = []
    for m3 in (0.0, 0.5):
        params = tmp_path / f"robot{m3}.toml"
        params.write_text(f"m3 = {m3}\n")
        out = tmp_path / f"o{m3}"
        code, _, stderr = run(["--objective", "min-torque", "--layout", "dragging", "--gamma", "pi/24", *FAST,
                               "--params", str(params), "--no-figures", "--out", str(out)])
        assert code == 0, stderr
        summary = json.loads((out / "summary.json").read_text())
        assert summary["params"]["m3"] == m3 and summary["cases"][0]["success"]
        efforts.append(summary["cases"][0]["objective"])
    assert efforts[1] > efforts[0]


def static_loads(layout: str, gamma: float, beta: float):
    """N1, N2, N3 (N) of the robot at rest on the plane, psi = 0, by the balance of
    the normal forces and of the moments about two in-plane axes (the plane's x up
    the slope). Wheel 1 is on the right of the dragging robot, on the left of the
    propelling one; each wheel's normal force acts f ahead of its contact (the
    rolling resistance of the motion about to start, forward); the caster, massless,
    carries N3 at F = D - l4 e."""
    p = RobotParams.paper()
    e, n = np.array([math.cos(beta), math.sin(beta)]), np.array([-math.sin(beta), math.cos(beta)])
    ahead = 1.0 if layout == "propelling" else -1.0  # where S and D lie along e
    right = -1.0 if layout == "dragging" else 1.0  # wheel 1's side along n
    B, C = right * p.l1 * n, -right * p.l1 * n
    S, F = ahead * p.l2 * e, ahead * p.l * e - p.l4 * e
    contacts = [B + p.f1 * e, C + p.f2 * e, F]
    bodies = [(p.m1, B, p.r), (p.m2, C, p.r), (p.m4, S, p.hS)]
    c, s = math.cos(gamma), math.sin(gamma)
    matrix = np.array([[1.0, 1.0, 1.0], [k[1] for k in contacts], [k[0] for k in contacts]])
    rhs = np.array([sum(m for m, _, _ in bodies) * G * c,
                    sum(m * G * c * q[1] for m, q, _ in bodies),
                    sum(m * G * (q[0] * c - h * s) for m, q, h in bodies)])
    return np.linalg.solve(matrix, rhs)


@pytest.mark.parametrize("layout", ["dragging", "propelling"])
def test_wheel_loads_option_reaches_the_model(tmp_path, layout):
    """Dynamic loads: at rest at the start on the slope (min-torque waits there), those of
    an independent statics; the paper's, eq. (18) on the level: N0 (1 - l2/l) on each
    wheel throughout (no transfer from accelerations), the caster 2 N0 - N1 - N2."""
    cols = {}
    for model, gamma in (("dynamic", "pi/24"), ("paper", "0")):
        out = tmp_path / model
        code, _, stderr = run(["--objective", "min-torque", "--layout", layout, "--gamma", gamma,
                               "--wheel-loads", model, "--no-figures", *FAST, "--out", str(out)])
        assert code == 0, stderr
        summary = json.loads((out / "summary.json").read_text())
        assert summary["wheel_loads"] == model
        assert summary["cases"][0]["paper"]["wheel_loads"] == model  # the reference on the same model
        _, cols[model] = read_csv(out / summary["cases"][0]["csv"])
    dyn = cols["dynamic"]
    assert dyn["v_A"][0] == 0.0 and dyn["dv_A"][0] == 0.0 and dyn["t"][1] > 1.0  # waiting at rest
    expected = static_loads(layout, math.pi / 24, dyn["beta"][0])
    np.testing.assert_allclose([dyn["N1"][0], dyn["N2"][0], dyn["N3"][0]], expected, rtol=1e-9)
    downhill = "N2" if layout == "dragging" else "N1"  # the left wheel: x, uphill, is to the right
    assert dyn[downhill][0] > min(dyn["N1"][0], dyn["N2"][0])
    paper = cols["paper"]
    N0 = 43.35
    np.testing.assert_allclose(paper["N1"], N0 * (1 - 0.07 / 0.217), rtol=1e-12)
    np.testing.assert_allclose(paper["N2"], N0 * (1 - 0.07 / 0.217), rtol=1e-12)
    np.testing.assert_allclose(paper["N3"], 2 * N0 - paper["N1"] - paper["N2"], rtol=1e-12)


def test_route_file(tmp_path):
    """The corridor corner: 1.5 m line, 0.4 m clothoid, an arc of R = 0.6 m over
    pi/2 - 2/3 rad, 0.4 m clothoid, 1.5 m line; its grade (0) set on every segment."""
    out = tmp_path / "o"
    code, _, stderr = run(["--objective", "min-torque", "--layout", "dragging", "--route",
                           "examples/routes/corridor_corner.toml", "--no-figures", "--out", str(out)])
    assert code == 0, stderr
    summary = json.loads((out / "summary.json").read_text())
    length = 1.5 + 0.4 + 0.6 * (math.pi / 2 - 2 / 3) + 0.4 + 1.5
    assert summary["route"]["length"] == pytest.approx(length, rel=1e-9)
    assert summary["route"]["curvature_max"] == pytest.approx(1 / 0.6, rel=1e-6)
    case = summary["cases"][0]
    assert case["gamma"] is None and summary["route_grades"] == [0.0] * 5  # the route's own grades
    assert case["success"] and case["valid"], case["reasons"]
    _, cols = read_csv(out / case["csv"])
    assert cols["p"][-1] == pytest.approx(length, rel=1e-9)  # p is arc length on these segments
    end_heading = (cols["beta"][-1] - cols["beta"][0]) % (2 * math.pi)
    assert end_heading == pytest.approx(math.pi / 2, abs=1e-3)  # a 90 deg turn


def test_resolution_per_metre(tmp_path):
    out = tmp_path / "o"
    code, _, stderr = run(["--objective", "min-torque", "--layout", "dragging", "--gamma", "0",
                           "--mesh", "fixed", "--resolution", "10", "--no-figures", "--out", str(out)])
    assert code == 0, stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["intervals"] == math.ceil(10 * summary["route"]["length"]) == 59
    assert summary["resolution_per_m"] == 10.0 and summary["cases"][0]["mesh"]["intervals"] == 59


def electrical_reference(drive: DriveParams, c: dict) -> dict:
    """The drive's electrical side from its formulas (per wheel: motor speed, gearbox
    switch by the sign of the wheel's power, current, voltage, power; the battery)."""
    out = {}
    n, eta, kt = drive.gear_ratio, drive.efficiency, drive.torque_constant
    for i in (1, 2):
        da, dda, M = c[f"dalpha{i}"], c[f"ddalpha{i}"], c[f"M{i}"]
        tau = drive.rotor_inertia * n * dda + np.where((M * da >= 0) | (np.abs(da) <= 1e-9),
                                                         M / (n * eta), M * eta / n)
        current = tau / kt
        voltage = drive.resistance * current + kt * n * da
        out |= {f"w{i}": n * da, f"tau{i}": tau, f"I{i}": current, f"V{i}": voltage,
                f"P{i}": voltage * current}
    out["P_battery"] = sum(np.maximum(out[f"P{i}"], 0) + drive.regeneration * np.minimum(out[f"P{i}"], 0)
                           for i in (1, 2))
    return out


def test_drive_min_time(tmp_path):
    """Min-time under the drive's envelope (no torque or speed boxes): the electrical
    columns recomputed from the drive's formulas, the friction each wheel needs from
    the spin equation and the load-proportional lateral split, the envelope at the nodes."""
    out = tmp_path / "o"
    code, stdout, stderr = run(["--objective", "min-time", "--drive", DRIVE, "--layout", "dragging",
                                "--gamma", "pi/24", "--no-figures", "--intervals", "40", "--out", str(out)])
    assert code == 0, stderr
    summary = json.loads((out / "summary.json").read_text())
    drive = DriveParams.from_toml(DRIVE)
    assert summary["drive"]["name"] == drive.name and summary["drive"]["gear_ratio"] == 40.0
    assert summary["drive"]["current_peak"] == 4.0 and summary["drive"]["voltage"] == 24.0
    assert summary["limits"]["torque_limit"] is None and "drive" in summary["problem_limits"]
    assert summary["columns"] == list(HISTORY_COLUMNS) + ELECTRICAL + ["quadrature_weight"]
    assert summary["units"]["I1"] == "A" and summary["units"]["P_battery"] == "W"
    case = summary["cases"][0]
    assert case["valid"], case["reasons"]
    names, cols = read_csv(out / case["csv"])
    assert names == list(HISTORY_COLUMNS) + ELECTRICAL + ["quadrature_weight"]
    for name, ref in electrical_reference(drive, cols).items():
        np.testing.assert_allclose(cols[name], ref, rtol=1e-9, atol=1e-9 * np.max(np.abs(ref)), err_msg=name)
    assert np.max(np.abs(np.r_[cols["I1"], cols["I2"]])) <= 4.0 * (1 + 1e-6)
    assert np.max(np.abs(np.r_[cols["V1"], cols["V2"]])) <= 24.0 * (1 + 1e-6)
    # mu_i = |F_i| / N_i: F_long from the wheel's spin equation, F_lat the axle's lateral
    # force lam . e_perp(beta) shared in proportion to the loads. Where a wheel turns at
    # 0.1 rad/s or more the rolling sign is +-1 within 4e-9 (tanh(10)).
    p = RobotParams.paper()
    across = -cols["lam1"] * np.sin(cols["beta"]) + cols["lam2"] * np.cos(cols["beta"])
    for i in (1, 2):
        turning = np.abs(cols[f"dalpha{i}"]) >= 0.1
        assert turning.sum() > 0.8 * turning.size
        rolling = cols[f"N{i}"] * p.f1 * np.sign(cols[f"dalpha{i}"])
        f_long = (cols[f"M{i}"] - rolling - p.Iz1 * cols[f"ddalpha{i}"]) / p.r
        f_lat = cols[f"N{i}"] / (cols["N1"] + cols["N2"]) * across
        mu = np.hypot(f_long, f_lat) / cols[f"N{i}"]
        np.testing.assert_allclose(cols[f"mu{i}"][turning], mu[turning], rtol=1e-7)
    assert case["battery_energy_J"] > 0
    assert "battery energy [J]" in stdout


def test_drive_min_energy(tmp_path):
    """Least battery energy at the paper's duration: at least the potential energy
    gained up the slope (m g sin(gamma) times the rise of x, 2.81 m), and close to
    the trapezoidal integral of the CSV's battery power on a grid fine enough for
    that rule (N = 400: the energy of the exact model on the dense grid and the
    NLP's agree to 0.2 % there; at N = 100 they differ by 6 %)."""
    out = tmp_path / "o"
    code, _, stderr = run(["--objective", "min-energy", "--drive", DRIVE, "--layout", "dragging",
                           "--gamma", "pi/24", "--no-figures", "--intervals", "400", "--out", str(out)])
    assert code == 0, stderr
    case = json.loads((out / "summary.json").read_text())["cases"][0]
    assert case["valid"], case["reasons"]
    _, cols = read_csv(out / case["csv"])
    rise = cols["x_H"][-1] - cols["x_H"][0]
    assert rise == pytest.approx(2.813, abs=1e-3)
    assert case["battery_energy_J"] > RobotParams.paper().total_mass * G * math.sin(math.pi / 24) * rise
    assert case["battery_energy_J"] == pytest.approx(np.trapezoid(cols["P_battery"], cols["t"]), rel=1e-2)
    assert case["objective"] == pytest.approx(case["battery_energy_J"], rel=1e-2)
    assert case["drive_smoothing_W"] == 0.2  # up the slope the smoothing misses little: left as it is


def test_drive_min_energy_downhill_narrows_the_smoothing(tmp_path):
    """Downhill the least-energy motion coasts near zero wheel power, where the drive model's
    smoothing at 0.2 W puts the battery energy 2.3 % off the exact one: the command narrows it
    and writes a valid result that says so."""
    out = tmp_path / "o"
    drive = "examples/drives/gearmotor_12v_120to1.toml"
    code, _, stderr = run(["--objective", "min-energy", "--drive", drive, "--layout", "dragging",
                           "--gamma=-pi/24", "--duration", "12", "--no-figures", "--intervals", "100",
                           "--out", str(out)])
    assert code == 0, stderr
    case = json.loads((out / "summary.json").read_text())["cases"][0]
    assert case["valid"], case["reasons"]
    assert case["start"].endswith("then sharpened") and case["drive_smoothing_W"] < 0.2
    assert case["objective"] == pytest.approx(case["battery_energy_J"], rel=1e-2)


@pytest.mark.parametrize("options", [
    [], ["--objective", "fastest"], ["--objective", "min-torque", "--layout", "sideways"],
    ["--objective", "min-torque", "--gamma", "2"], ["--objective", "min-torque", "--gamma", "0", "0"],
    ["--objective", "min-torque", "--gamma", "pi/12", "0.2617993877991494"],
    ["--objective", "min-torque", "--duration", "0"], ["--objective", "min-torque", "--duration", "-1"],
    ["--objective", "min-torque", "--duration", "long"], ["--objective", "min-time", "--duration", "5"],
    ["--objective", "min-torque", "--weight", "0.1"], ["--objective", "min-time", "--weight", "0.1"],
    ["--objective", "time-energy"], ["--objective", "time-energy", "--weight", "0"],
    ["--objective", "min-time", "--torque-limit", "0"], ["--objective", "min-time", "--torque-limit", "inf"],
    ["--objective", "min-time", "--wheel-speed-limit", "nan"],
    ["--objective", "min-torque", "--friction", "-0.5"], ["--objective", "min-time", "--friction", "0"],
    ["--objective", "min-time", "--lift-off", "-1"], ["--objective", "min-time", "--lift-off", "many"],
    ["--objective", "min-torque", "--intervals", "1"], ["--objective", "min-torque", "--intervals", "many"],
    ["--objective", "min-torque", "--intervals", "100", "--resolution", "10"],
    ["--objective", "min-torque", "--resolution", "0"],
    ["--objective", "min-torque", "--mesh", "adaptive"],
    ["--objective", "min-torque", "--scheme", "radau-7"],
    ["--objective", "min-torque", "--track-offset", "0"], ["--objective", "min-torque", "--amplitude", "-1"],
    ["--objective", "min-torque", "--lead-in", "-0.5"], ["--objective", "min-torque", "--period", "0"],
    ["--objective", "min-torque", "--track-offset", "2"],
    ["--objective", "min-torque", "--params", "/nonexistent/robot.toml"],
    ["--objective", "min-energy"], ["--objective", "min-torque", "--rms-current"],
    ["--objective", "min-time", "--drive", "/nonexistent/drive.toml"],
    ["--objective", "min-torque", "--route", "/nonexistent/route.toml"],
    ["--objective", "min-torque", "--route", "examples/routes/corridor_corner.toml", "--amplitude", "1"],
    ["--objective", "min-torque", "--route", "examples/routes/corridor_corner.toml", "--gamma", "0.1"],
], ids=lambda o: " ".join(o) or "no-objective")
def test_invalid_options(tmp_path, options):
    out = tmp_path / "out"
    code, stdout, stderr = run([*FAST, *options, "--out", str(out)] if "--intervals" not in options
                               and "--resolution" not in options else [*options, "--out", str(out)])
    assert code == 2
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("twr-opt optimize: error: "), stderr
    assert stdout == ""
    assert list(tmp_path.iterdir()) == []  # nothing written, no temporary directory either


@pytest.mark.parametrize("options, figure", [
    (["--intervals", str(MAX_INTERVALS + 1)], f"{MAX_INTERVALS}"),
    (["--resolution", "1e5"], f"{MAX_INTERVALS}"),
])
def test_grids_that_would_exhaust_the_machine_are_refused_with_the_figure(tmp_path, options, figure):
    code, _, stderr = run(["--objective", "min-time", *options, "--out", str(tmp_path / "o")])
    assert code == 2 and figure in stderr and stderr.count("\n") == 1
    assert "--resolution" in stderr or "per metre" in stderr
    assert not (tmp_path / "o").exists()


def test_failed_cases_are_written_as_failures(tmp_path):
    """A torque limit between what the two inclinations need to hold the robot at the
    path's ends (0.33 N m at gamma = 0, 0.81 at pi/12): gamma = 0 is solved, gamma = pi/12
    is refused by the pre-check. Both are written, the failure without a CSV; exit code 1."""
    out = tmp_path / "o"
    code, stdout, stderr = run(["--objective", "min-torque", "--layout", "dragging", "--gamma", "pi/12",
                                "0", "--torque-limit", "0.7", *FAST, "--out", str(out)])
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    failed, solved = summary["cases"]
    assert failed["success"] is False and failed["csv"] is None and failed["figure"] is None
    assert failed["valid"] is False and failed["reasons"][0].startswith("infeasible_torque_limit: ")
    assert failed["status"] == "infeasible_torque_limit"
    assert "below the" in failed["message"] and "at the start of the path (p = 0)" in failed["message"]
    assert failed["objective"] is None and failed["duration"] is None and failed["peaks"] == {}
    assert solved["success"] is True and (out / solved["csv"]).exists()
    assert sorted(p.name for p in out.iterdir()) == [
        "dragging_gamma_0deg.csv", "optimal_dragging_gamma_0deg.png", "summary.json"]
    assert summary["all_succeeded"] is False
    assert "FAILED dragging, gamma = 0.261799: infeasible_torque_limit" in stdout
    assert "1 case(s) FAILED" in stderr


def test_duration_too_short_for_the_torque_limit(tmp_path):
    """T = 2 s with |M| <= 2 N m: IPOPT fails, and the case says which limit binds where."""
    out = tmp_path / "o"
    code, _, _ = run(["--objective", "min-torque", "--layout", "dragging", "--gamma", "pi/24",
                      "--duration", "2", "--torque-limit", "2", "--no-figures", *FAST, "--out", str(out)])
    assert code == 1
    case = json.loads((out / "summary.json").read_text())["cases"][0]
    assert case["success"] is False and case["csv"] is None
    assert "torque" in case["message"] and "at t =" in case["message"] and "p =" in case["message"]
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]


def test_out_must_be_a_directory(tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    code, _, stderr = run(["--objective", "min-torque", *FAST, "--out", str(target)])
    assert code == 2 and "not a directory" in stderr
    assert target.read_text() == "x"

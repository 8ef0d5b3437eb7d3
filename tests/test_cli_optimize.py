"""``twr-opt optimize``: what it writes and prints, failed cases, and what it refuses.

Coarse grids (N = 20) keep the runs short: the command is under test here,
the optimisation in the tests/test_ocp_*.py modules.
"""

import contextlib
import io
import json
import math

import numpy as np
import pytest

from twr_opt import RobotParams
from twr_opt.cli import main
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.paper.case import CSV_COLUMNS, PaperSettings, run_case
from twr_opt.path.tracking import PathTracking

FAST = ["--intervals", "20"]
CASE_KEYS = {"layout", "gamma", "csv", "success", "status", "message", "objective", "duration",
             "iterations", "solve_time_s", "peaks", "overshoot", "start", "paper"}


def run(args):
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["optimize", *args])
    return code, stdout.getvalue(), stderr.getvalue()


@pytest.fixture(scope="module")
def min_torque_run(tmp_path_factory):
    """Both layouts, both default inclinations, the default duration, figures."""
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
        assert c["duration"] == pytest.approx(paper_T, rel=1e-9)  # the default: the paper's
        assert c["objective"] < c["paper"]["effort_N2m2s"]  # cheaper than the paper's profile
        assert set(c["overshoot"]) >= {"torque_Nm", "wheel_speed_rad_s", "friction_N"}
        assert set(c["peaks"]) == {"M1", "M2", "lam1", "lam2"}
        lines = (out / c["csv"]).read_text().splitlines()
        assert lines[0] == ",".join(CSV_COLUMNS)
        data = np.loadtxt(out / c["csv"], delimiter=",", skiprows=1)
        # The solution grid of the default (trapezoidal) scheme: the 20 intervals' nodes,
        # and a sample at rest before and after the motion where the robot waits.
        waits = (c["wait_s"]["start"] > 0) + (c["wait_s"]["end"] > 0)
        assert data.shape == (20 + 1 + waits, len(CSV_COLUMNS)) and np.all(np.isfinite(data))
        if c["gamma"] > 0:  # on the slope min-torque waits at the start, where holding is cheap
            assert c["wait_s"]["start"] > 1.0
        assert c["peaks"]["M1"] == pytest.approx(np.max(np.abs(data[:, CSV_COLUMNS.index("M1")])))
        assert data[-1, 0] == pytest.approx(c["duration"], rel=1e-12)
        assert (out / c["figure"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # One problem per layout, re-solved warm across the inclinations.
    assert [c["start"] for c in summary["cases"]] == ["cold", "warm", "cold", "warm"]
    assert set(summary["build_time_s"]) == {"dragging", "propelling"}
    assert summary["objective"] == "min-torque" and summary["scheme"] == "trapezoidal"
    assert summary["intervals"] == 20 and summary["all_succeeded"] is True
    # The layouts side by side on stdout, progress on stderr.
    head = stdout.splitlines()[0].split()
    assert head[0] == "gamma[rad]" and head[-2:] == ["dragging", "propelling"]
    assert "built in" in stderr and "wrote 9 files" in stderr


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
def test_time_objectives(tmp_path, objective, extra):
    out = tmp_path / "o"
    code, stdout, stderr = run(["--objective", objective, "--layout", "dragging", "--gamma", "0",
                                "--no-figures", *extra, *FAST, "--out", str(out)])
    assert code == 0, stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["limits"]["torque_limit"] == 2.0 and summary["limits"]["wheel_speed_limit"] == 15.0
    case = summary["cases"][0]
    assert case["success"] and 4.0 < case["duration"] < case["paper"]["duration"] / 2
    data = np.loadtxt(out / case["csv"], delimiter=",", skiprows=1)
    torque = np.abs(data[:, [CSV_COLUMNS.index("M1"), CSV_COLUMNS.index("M2")]])
    assert np.max(torque) <= 2.0 + 1e-6  # on the solution grid, where the NLP imposes it
    if objective == "time-energy":
        assert summary["limits"]["weight"] == 0.1
        assert case["objective"] == pytest.approx(case["duration"] + 0.1 * case["effort_N2m2s"])


def test_failed_cases_are_written_as_failures(tmp_path):
    """A torque limit between what the two inclinations need to hold the robot:
    gamma = 0 is solved, gamma = pi/12 is refused by the pre-check. Both are
    written, the failure without a CSV; exit code 1."""
    out = tmp_path / "o"
    code, stdout, stderr = run(["--objective", "min-torque", "--layout", "dragging", "--gamma", "pi/12",
                                "0", "--torque-limit", "1.0", *FAST, "--out", str(out)])
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    failed, solved = summary["cases"]
    assert failed["success"] is False and failed["csv"] is None and failed["figure"] is None
    assert failed["status"] == "infeasible_torque_limit"
    assert "below the" in failed["message"] and "at p =" in failed["message"]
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
    ["--objective", "min-torque", "--friction", "-0.5"],
    ["--objective", "min-torque", "--intervals", "1"], ["--objective", "min-torque", "--intervals", "many"],
    ["--objective", "min-torque", "--scheme", "radau-7"],
    ["--objective", "min-torque", "--track-offset", "0"], ["--objective", "min-torque", "--amplitude", "-1"],
    ["--objective", "min-torque", "--lead-in", "-0.5"], ["--objective", "min-torque", "--period", "0"],
    ["--objective", "min-torque", "--track-offset", "2"],
    ["--objective", "min-torque", "--params", "/nonexistent/robot.toml"],
], ids=lambda o: " ".join(o) or "no-objective")
def test_invalid_options(tmp_path, options):
    out = tmp_path / "out"
    code, stdout, stderr = run([*FAST, *options, "--out", str(out)])
    assert code == 2
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("twr-opt optimize: error: "), stderr
    assert stdout == ""
    assert list(tmp_path.iterdir()) == []  # nothing written, no temporary directory either


def test_out_must_be_a_directory(tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    code, _, stderr = run(["--objective", "min-torque", *FAST, "--out", str(target)])
    assert code == 2 and "not a directory" in stderr
    assert target.read_text() == "x"

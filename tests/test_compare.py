"""``twr-opt compare``: the report it writes, and its numbers against independent runs.

The command runs once (``--quick``: 40 intervals, 501 samples) through
``twr_opt.cli.main``; the paper's case and every optimisation are then
solved again here, independently (cold, one problem per solve), and the
report's numbers are checked against them and against the report's own data
files.
"""

import contextlib
import csv
import io
import json
import math
import re

import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.cli import main
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.paper.case import PaperSettings, run_paper
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking
from twr_opt.plots.paper import gamma_label
from twr_opt.studies.comparison import CompareSettings
from twr_opt.studies.metrics import SAMPLE_COLUMNS, figures_of
from twr_opt.util.quadrature import simpson_weights

QUICK = CompareSettings.quick()
GAMMAS = (math.pi / 24, 0.0)
PROFILES = ("paper", "min-torque", "min-time")
FIGURE_KEYS = ("duration", "peak_M1", "peak_M2", "rms_M1", "rms_M2", "peak_lambda", "peak_wheel_speed",
               "energy", "effort", "friction_needed")


def _cli(argv):
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(argv)
    return code, stdout.getvalue(), stderr.getvalue()


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare") / "report"
    code, stdout, stderr = _cli(["compare", "--quick", "--out", str(out)])
    rows = list(csv.DictReader(open(out / "comparison.csv")))
    return {"code": code, "out": out, "stdout": stdout, "stderr": stderr, "rows": rows,
            "json": json.loads((out / "comparison.json").read_text()),
            "md": (out / "report.md").read_text()}


def _row(report, layout, gamma, profile):
    for row in report["rows"]:
        if row["layout"] == layout and float(row["gamma"]) == gamma and row["profile"] == profile:
            return {k: (float(v) if k in FIGURE_KEYS + ("saving", "objective", "gamma") and v != "" else v)
                    for k, v in row.items()}
    raise KeyError((layout, gamma, profile))


@pytest.fixture(scope="module")
def independent():
    """The paper's case and every optimal profile, solved here from scratch."""
    params = RobotParams.paper()
    paper = run_paper(params, PaperSettings(samples=QUICK.samples), round_trip=False)
    optimal = {}
    for layout in Layout:
        dynamics = PathDynamics(PathTracking(paper_path(), params, layout))
        for objective in ("min-torque", "min-time"):
            for gamma in GAMMAS:
                problem = VelocityProfileProblem(dynamics, objective, scheme=QUICK.scheme,
                                                 intervals=QUICK.intervals)
                values = ({"duration": paper.case(layout, gamma).duration} if objective == "min-torque"
                          else {"torque_limit": 2.0, "wheel_speed_limit": 15.0})
                result = problem.solve(gamma=gamma, **values)
                assert result.success, result.message
                optimal[(layout.value, gamma, objective)] = result
    return paper, optimal


# ---------------------------------------------------------------- what is written
def test_writes_every_file(report):
    assert report["code"] == 0, report["stderr"]
    out = report["out"]
    names = sorted(p.name for p in out.iterdir())
    runs = [f"{layout.value}_gamma_{gamma_label(g)}_{p}.csv" for layout in Layout for g in GAMMAS
            for p in PROFILES]
    pngs = [f"profiles_{layout.value}_gamma_{gamma_label(g)}.png" for layout in Layout for g in GAMMAS]
    assert names == sorted(runs + pngs + ["summary.png", "comparison.csv", "comparison.json", "report.md"])
    for name in pngs + ["summary.png"]:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in runs:
        header = (out / name).read_text().splitlines()[0]
        assert header == ",".join(SAMPLE_COLUMNS)
    assert not [p for p in out.parent.iterdir() if p.name.endswith(".partial")]
    assert sorted(report["json"]["files"]) == names


def test_progress_on_stderr_table_on_stdout(report):
    assert "twr-opt compare:" in report["stderr"] and "problem built" in report["stderr"]
    assert "wrote 20 files" in report["stderr"]
    lines = report["stdout"].strip().splitlines()
    assert lines[0].split()[:4] == ["layout", "gamma", "profile", "T"]
    assert len(lines) == 2 + 12
    assert "twr-opt" not in report["stdout"]


def _markdown_rows(md: str, first_header: str) -> list[list[str]]:
    """Data rows of the Markdown table whose header starts with ``first_header``."""
    lines = md.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {first_header} |"))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]])
    return rows


def test_report_holds_every_table_row(report):
    printed = [line.split() for line in report["stdout"].strip().splitlines()[2:]]
    in_report = _markdown_rows(report["md"], "layout")
    assert len(printed) == 12 and printed == in_report


def test_report_holds_every_figure(report):
    md, out = report["md"], report["out"]
    linked = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert sorted(linked) == pngs
    for name, info in report["json"]["figures"].items():
        assert name in pngs
        for data in info["data"]:
            assert (out / data).exists() and f"`{data}`" in md


def test_report_states_the_findings(report):
    md = report["md"]
    for finding in report["json"]["findings"]:
        assert f"- {finding}" in md
    assert "paper's claim" in md and "Every solve converged." in md


# ---------------------------------------------------------------- the numbers
def test_numbers_are_those_of_the_data_files(report):
    """Every figure of merit is a max or a weighted sum over its run's CSV."""
    out = report["out"]
    for layout in Layout:
        for gamma in GAMMAS:
            for profile in PROFILES:
                row = _row(report, layout.value, gamma, profile)
                data = np.loadtxt(out / f"{layout.value}_gamma_{gamma_label(gamma)}_{profile}.csv",
                                  delimiter=",", skiprows=1)
                s = dict(zip(SAMPLE_COLUMNS, data.T, strict=True))
                w = s["w"]
                assert row["peak_M1"] == np.max(np.abs(s["M1"]))
                assert row["peak_lambda"] == pytest.approx(np.max(np.hypot(s["lam1"], s["lam2"])), rel=1e-14)
                assert row["effort"] == pytest.approx(np.sum(w * (s["M1"] ** 2 + s["M2"] ** 2)), rel=1e-12)
                assert row["energy"] == pytest.approx(
                    np.sum(w * (s["M1"] * s["dalpha1"] + s["M2"] * s["dalpha2"])), rel=1e-12)
                assert row["rms_M2"] == pytest.approx(math.sqrt(np.sum(w * s["M2"] ** 2) / s["t"][-1]),
                                                      rel=1e-12)
                assert row["friction_needed"] == pytest.approx(
                    np.max(np.hypot(s["lam1"], s["lam2"]) / (s["N1"] + s["N2"])), rel=1e-14)
                assert np.sum(w) == pytest.approx(row["duration"], rel=1e-12)


def test_json_rows_equal_csv_rows(report):
    for entry in report["json"]["rows"]:
        row = _row(report, entry["layout"], entry["gamma"], entry["profile"])
        for key in FIGURE_KEYS:
            assert entry[key] == row[key]


def test_paper_rows_equal_the_paper_case(report, independent):
    paper, _ = independent
    for case in paper.cases:
        row = _row(report, case.layout.value, case.gamma, "paper")
        dy, t = case.dynamics, case.trajectory.t
        assert row["duration"] == pytest.approx(case.duration, rel=1e-12)
        assert row["peak_M1"] == pytest.approx(case.peaks["M1"], rel=1e-12)
        assert row["peak_M2"] == pytest.approx(case.peaks["M2"], rel=1e-12)
        assert row["rms_M1"] == pytest.approx(case.rms["M1"], rel=1e-10)
        assert row["rms_M2"] == pytest.approx(case.rms["M2"], rel=1e-10)
        assert row["energy"] == pytest.approx(case.energy, rel=1e-10)
        # Simpson's rule written out: weights 1 4 2 4 ... 4 1 times h/3 (an odd count of samples).
        effort = dy.M1**2 + dy.M2**2
        assert t.size % 2 == 1
        simpson = (t[1] - t[0]) / 3 * (effort[0] + effort[-1] + 4 * effort[1:-1:2].sum()
                                       + 2 * effort[2:-1:2].sum())
        assert row["effort"] == pytest.approx(simpson, rel=1e-10)
        lam = np.hypot(dy.lam1, dy.lam2)
        assert row["peak_lambda"] == pytest.approx(np.max(lam), rel=1e-12)
        assert row["friction_needed"] == pytest.approx(np.max(lam / (dy.N1 + dy.N2)), rel=1e-12)
        assert row["saving"] == "" and row["objective"] == ""


def test_optimal_rows_equal_independent_solves(report, independent):
    paper, optimal = independent
    for (layout, gamma, objective), result in optimal.items():
        row = _row(report, layout, gamma, objective)
        reference = _row(report, layout, gamma, "paper")
        # What the solver reports (cold here, warm in the command at gamma = 0).
        assert row["objective"] == pytest.approx(result.objective, rel=1e-6)
        assert row["duration"] == pytest.approx(result.duration, rel=1e-6)
        # The effort from the histories against the solver's own quadrature of it.
        assert row["effort"] == pytest.approx(result.effort, rel=1e-4)
        assert row["saving"] == pytest.approx(1 - row["effort"] / reference["effort"], rel=1e-12)
        # The work of the drives is fixed by the path (loads depend on the position only).
        assert row["energy"] == pytest.approx(paper.case(layout, gamma).energy, rel=1e-5)
        # Peaks against a dense sampling of the independent solution.
        t = np.linspace(0.0, result.duration, 40001)
        dense = result.sample(t)
        hist = result.histories
        for key in ("M1", "M2"):
            expected = max(np.max(np.abs(dense[key])), np.max(np.abs(hist[key])))
            # Where the torque limit binds (min-time) the peak is the limit plus the overshoot
            # between collocation points, which differs between the command's warm solve and
            # this cold one by up to the overshoot itself: the optimal T is unique, the torque
            # between the points is not.
            slack = 2 * result.overshoot.torque if objective == "min-time" else 0.0
            assert abs(row[f"peak_{key}"] - expected) <= max(2e-3 * expected, slack)
            assert row[f"rms_{key}"] == pytest.approx(
                math.sqrt(np.trapezoid(dense[key] ** 2, t) / result.duration), rel=1e-2)
        lam = np.hypot(dense["lam1"], dense["lam2"])
        assert row["peak_lambda"] == pytest.approx(np.max(lam), rel=2e-3)
        assert row["friction_needed"] == pytest.approx(np.max(lam / (dense["N1"] + dense["N2"])), rel=2e-3)
        speed = max(np.max(np.abs(dense["dalpha1"])), np.max(np.abs(dense["dalpha2"])))
        assert row["peak_wheel_speed"] == pytest.approx(speed, rel=2e-3)
        if objective == "min-time":  # the wheel-speed limit binds (exceeded a little between the points)
            assert row["peak_wheel_speed"] >= 15.0 * (1 - 1e-6)


# ---------------------------------------------------------------- pieces and refusals
def test_figures_of_known_motion():
    """M1 = M2 = 1, dalpha = 2, lam = (3, 4), N1 + N2 = 10 over 2 s."""
    t = np.linspace(0.0, 2.0, 11)
    one = np.ones_like(t)
    samples = {"t": t, "w": simpson_weights(t), "M1": one, "M2": -one, "dalpha1": 2 * one,
               "dalpha2": -2 * one, "lam1": 3 * one, "lam2": 4 * one, "N1": 4 * one, "N2": 6 * one}
    f = figures_of(samples)
    assert (f.duration, f.peak_M1, f.peak_lambda, f.peak_wheel_speed) == (2.0, 1.0, 5.0, 2.0)
    assert f.energy == pytest.approx(8.0) and f.effort == pytest.approx(4.0)
    assert f.rms_M2 == pytest.approx(1.0) and f.friction_needed == pytest.approx(0.5)


@pytest.mark.parametrize("argv, message", [
    (["--intervals", "1"], "--intervals must be an integer >= 2"),
    (["--intervals", "x"], "--intervals must be an integer"),
    (["--scheme", "euler"], "unknown collocation scheme"),
    (["--torque-limit", "-1"], "--torque-limit must be positive"),
    (["--samples", "2"], "--samples must be an integer >= 3"),
])
def test_bad_options_one_line_nothing_written(tmp_path, argv, message):
    out = tmp_path / "never"
    code, stdout, stderr = _cli(["compare", "--out", str(out), *argv])
    assert code == 2 and stdout == ""
    assert stderr.count("\n") == 1 and message in stderr
    assert not out.exists()


def test_failed_solve_is_reported_not_presented(tmp_path):
    """A torque limit below what holding the robot needs: the min-time runs fail."""
    out = tmp_path / "report"
    code, stdout, stderr = _cli(["compare", "--quick", "--torque-limit", "0.2", "--out", str(out)])
    assert code == 1
    rows = list(csv.DictReader(open(out / "comparison.csv")))
    failed = [r for r in rows if r["profile"] == "min-time"]
    assert len(failed) == 4
    for r in failed:
        assert r["success"] == "False" and r["status"] == "infeasible_torque_limit"
        assert all(r[k] == "" for k in FIGURE_KEYS)
        assert not (out / f"{r['layout']}_gamma_{gamma_label(float(r['gamma']))}_min-time.csv").exists()
    assert stdout.count("FAILED:infeasible_torque_limit") == 4
    assert "Failed solves (no numbers reported)" in (out / "report.md").read_text()

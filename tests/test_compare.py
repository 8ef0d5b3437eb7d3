"""``twr-opt compare``: the report it writes, and its numbers against independent runs.

The command runs once (``--quick``: 40 intervals, 501 samples) through
``twr_opt.cli.main``, in its default load model (the loads from the
dynamics) and traction limits (friction 0.8 per drive wheel, loads >= 1 N);
the paper's case and the min-torque optimisations are then solved again
here, independently (cold, one problem per solve), the min-time profiles
checked on a dense grid of their own, and the report's numbers are checked
against them and against the report's own data files.
"""

import contextlib
import csv
import io
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.cli import main
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.output.report import CSV_FIELDS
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
               "energy", "positive_work", "effort", "friction_needed", "mu1_needed", "mu2_needed",
               "least_load")
NUMBER_KEYS = FIGURE_KEYS + ("saving", "time_saved", "duration_unlimited", "traction_cost", "objective",
                             "gamma")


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
            return {k: (float(v) if k in NUMBER_KEYS and v != "" else v) for k, v in row.items()}
    raise KeyError((layout, gamma, profile))


@pytest.fixture(scope="module")
def independent():
    """The paper's case and every optimal profile, solved here from scratch."""
    params = RobotParams.paper()
    paper = run_paper(params, PaperSettings(samples=QUICK.samples, wheel_loads="dynamic"), round_trip=False)
    optimal = {}
    for layout in Layout:
        dynamics = PathDynamics(PathTracking(paper_path(), params, layout), wheel_loads="dynamic")
        for gamma in GAMMAS:
            problem = VelocityProfileProblem(dynamics, "min-torque", scheme=QUICK.scheme,
                                             intervals=QUICK.intervals)
            result = problem.solve(gamma=gamma, duration=paper.case(layout, gamma).duration)
            assert result.success, result.message
            optimal[(layout.value, gamma, "min-torque")] = result
    return paper, optimal


# ---------------------------------------------------------------- what is written
def test_every_row_is_valid_exit_0(report):
    assert report["code"] == 0, report["stderr"]
    assert all(r["valid"] == "True" and r["reasons"] == "" for r in report["rows"])
    assert report["json"]["valid"] is True and report["json"]["wheel_loads"] == "dynamic"
    assert report["json"]["traction_limits"]["friction"] == 0.8
    assert report["json"]["traction_limits"]["lift_off_N"] == 1.0
    for run in report["json"]["runs"]:
        assert run["valid"] is True and run["findings"] == [] and "friction" in run["checks"]
    # The min-time profile without the traction limits breaks them: it is kept beside, not as a row.
    for run in report["json"]["unlimited"]:
        assert run["valid"] is False and {f["check"] for f in run["findings"]} >= {"lift-off"}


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
    assert lines[0].startswith("wheel loads: dynamic") and "friction 0.8 per drive wheel" in lines[0]
    assert lines[1].split()[:4] == ["layout", "gamma", "profile", "T"]
    assert lines[1].split()[-1] == "verdict" and all(line.endswith(" ok") for line in lines[3:15])
    assert lines[15] == "" and lines[16].startswith("what the traction limits")
    assert len(lines) == 1 + 2 + 12 + 1 + 3 + 4
    assert "twr-opt" not in report["stdout"] and "INVALID:" not in report["stdout"]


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
    printed = [line.split() for line in report["stdout"].strip().splitlines()[3:15]]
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
    assert "paper's claim" in md and "Every run is valid" in md


def test_report_reads_right(report):
    """What min-torque minimises, no saving for min-time, the units of every column."""
    md, js = report["md"], report["json"]
    assert "minimises ∫(M1²+M2²)dt in the paper's time T" in md and "its peak torque may be higher" in md
    assert "## What the traction limits cost in time" in md and "## Units" in md
    for row in report["rows"]:
        if row["profile"] == "min-torque":
            assert 0 < float(row["saving"]) < 0.5 and row["time_saved"] == ""
        elif row["profile"] == "min-time":
            paper = _row(report, row["layout"], float(row["gamma"]), "paper")
            assert row["saving"] == ""
            assert float(row["time_saved"]) == pytest.approx(1 - float(row["duration"]) / paper["duration"])
            assert float(row["traction_cost"]) == pytest.approx(
                float(row["duration"]) - float(row["duration_unlimited"]), rel=1e-12)
            assert float(row["traction_cost"]) > 0
        else:
            assert row["saving"] == row["time_saved"] == ""
    assert not re.search(r"\|\s*-\d{2,}\.\d\s*\|", md)  # no saving like -101.6
    units = js["units"]
    assert list(units["samples"]) == list(SAMPLE_COLUMNS)
    assert list(units["comparison_csv"]) == list(CSV_FIELDS)
    header = (report["out"] / "comparison.csv").read_text().splitlines()[0].split(",")
    assert header == list(CSV_FIELDS)
    assert units["samples"]["M1"] == "N m" and units["samples"]["w"] == "s" and units["samples"]["mu1"] == "-"
    assert units["comparison_csv"]["effort"] == "N^2 m^2 s" and units["comparison_csv"]["least_load"] == "N"
    for column, unit in units["samples"].items():
        assert f"`{column}` [{unit}]" in md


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
                # the work put in: the power each drive gives, where it gives it (none regenerated)
                given = np.maximum(s["M1"] * s["dalpha1"], 0) + np.maximum(s["M2"] * s["dalpha2"], 0)
                assert row["positive_work"] == pytest.approx(np.sum(w * given), rel=1e-12)
                # the net work is what was put in less what the braking gave back
                taken = np.maximum(-s["M1"] * s["dalpha1"], 0) + np.maximum(-s["M2"] * s["dalpha2"], 0)
                assert row["positive_work"] - row["energy"] == pytest.approx(np.sum(w * taken), abs=1e-9)
                assert row["rms_M2"] == pytest.approx(math.sqrt(np.sum(w * s["M2"] ** 2) / s["t"][-1]),
                                                      rel=1e-12)
                for i in ("1", "2"):
                    assert row[f"mu{i}_needed"] == np.max(s["mu" + i][s["N" + i] > 0])
                assert row["friction_needed"] == max(row["mu1_needed"], row["mu2_needed"])
                assert row["least_load"] == min(np.min(s[k]) for k in ("N1", "N2", "N3"))
                assert np.sum(w) == pytest.approx(row["duration"], rel=1e-12)


def test_json_rows_equal_csv_rows(report):
    for entry in report["json"]["rows"]:
        row = _row(report, entry["layout"], entry["gamma"], entry["profile"])
        for key in FIGURE_KEYS:
            assert entry[key] == row[key]


def test_paper_rows_are_the_paper_motion_by_the_optima_model(report, independent):
    """The paper rows: the paper's motion by the model the optima are solved and checked with,
    whose rolling resistance along the path is that of the motion about to start, at rest too
    (docs/conventions.md). The paper case's own model, whose rolling resistance follows each
    wheel's rate (none at rest), agrees with it wherever the wheels turn; at rest they differ
    by the rolling resistance's moment ``N_i f_i`` (the optima were compared with the case's
    own, and a min-torque optimum on a ramp came out 0.1 % dearer than the paper's motion)."""
    paper, optimal = independent
    params = RobotParams.paper()
    for case in paper.cases:
        row = _row(report, case.layout.value, case.gamma, "paper")
        tr, dy = case.trajectory, case.dynamics
        dyn = PathDynamics(PathTracking(paper_path(), params, case.layout), wheel_loads="dynamic")
        out = dyn.evaluate(tr.p, tr.dp, tr.ddp, case.gamma, params)
        turning = (np.abs(out["dalpha1"]) > 0.2) & (np.abs(out["dalpha2"]) > 0.2)  # 20 eps: tanh = sign
        assert turning.sum() > 0.9 * turning.size
        for key in ("M1", "M2", "N1", "N2", "N3", "lam1", "lam2"):
            np.testing.assert_allclose(out[key][turning], getattr(dy, key)[turning], rtol=1e-7, atol=1e-9)
        for k, (M, N, f) in enumerate(((out["M1"], out["N1"], params.f1), (out["M2"], out["N2"], params.f2))):
            case_M = (dy.M1, dy.M2)[k]
            assert M[0] - case_M[0] == pytest.approx(N[0] * f, rel=0.05)  # at rest: its moment
        assert row["duration"] == pytest.approx(case.duration, rel=1e-12)
        assert row["peak_M1"] == pytest.approx(np.max(np.abs(out["M1"])), rel=1e-12)
        assert row["peak_M2"] == pytest.approx(np.max(np.abs(out["M2"])), rel=1e-12)
        # Simpson's rule written out: weights 1 4 2 4 ... 4 1 times h/3 (an odd count of samples).
        effort = out["M1"] ** 2 + out["M2"] ** 2
        t = tr.t
        assert t.size % 2 == 1
        simpson = (t[1] - t[0]) / 3 * (effort[0] + effort[-1] + 4 * effort[1:-1:2].sum()
                                       + 2 * effort[2:-1:2].sum())
        assert row["effort"] == pytest.approx(simpson, rel=1e-10)
        assert row["peak_lambda"] == pytest.approx(np.max(np.hypot(out["lam1"], out["lam2"])), rel=1e-12)
        assert row["least_load"] == pytest.approx(min(np.min(out[k]) for k in ("N1", "N2", "N3")), rel=1e-12)
        assert row["saving"] == "" and row["objective"] == ""
        # min-torque, over the same time by the same model: never dearer than the paper's motion
        best = optimal[(case.layout.value, case.gamma, "min-torque")]
        assert best.objective < row["effort"]


def test_min_torque_rows_equal_independent_solves(report, independent):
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
        # Peaks against a dense sampling of the independent solution.
        t = np.linspace(0.0, result.duration, 40001)
        dense = result.sample(t)
        hist = result.histories
        for key in ("M1", "M2"):
            expected = max(np.max(np.abs(dense[key])), np.max(np.abs(hist[key])))
            assert abs(row[f"peak_{key}"] - expected) <= 2e-3 * expected
            assert row[f"rms_{key}"] == pytest.approx(
                math.sqrt(np.trapezoid(dense[key] ** 2, t) / result.duration), rel=1e-2)
        lam = np.hypot(dense["lam1"], dense["lam2"])
        assert row["peak_lambda"] == pytest.approx(np.max(lam), rel=2e-3)
        assert row["friction_needed"] == pytest.approx(max(np.max(dense["mu1"]), np.max(dense["mu2"])),
                                                       rel=2e-3)
        speed = max(np.max(np.abs(dense["dalpha1"])), np.max(np.abs(dense["dalpha2"])))
        assert row["peak_wheel_speed"] == pytest.approx(speed, rel=2e-3)


def test_min_time_keeps_every_limit_on_a_dense_grid(report):
    """The min-time samples CSV, checked on its own rows (8 Gauss points per interval, none of
    them the verdict's): torque, wheel speed, each wheel's friction, every load; and the limits
    bind (the friction reaches 0.8 on both wheels, the wheel speed 15 rad/s)."""
    out = report["out"]
    for layout in Layout:
        for gamma in GAMMAS:
            data = np.loadtxt(out / f"{layout.value}_gamma_{gamma_label(gamma)}_min-time.csv",
                              delimiter=",", skiprows=1)
            s = dict(zip(SAMPLE_COLUMNS, data.T, strict=True))
            tol = 1e-3  # the verdict's and the refinement's (relative)
            assert np.max(np.abs(np.r_[s["M1"], s["M2"]])) <= 2.0 * (1 + tol)
            assert np.max(np.abs(np.r_[s["dalpha1"], s["dalpha2"]])) <= 15.0 * (1 + tol)
            for i in ("1", "2"):
                assert np.all(s["N" + i] > 0)
                assert np.max(s["mu" + i]) <= 0.8 * (1 + tol)
                assert np.max(s["mu" + i]) >= 0.8 * (1 - 1e-2)  # it binds
            assert min(np.min(s[k]) for k in ("N1", "N2", "N3")) >= 1.0 - 0.01
            assert np.max(np.abs(np.r_[s["dalpha1"], s["dalpha2"]])) >= 15.0 * (1 - 1e-3)
            row = _row(report, layout.value, gamma, "min-time")
            assert 5.0 < row["duration"] < 6.0 and row["duration"] > row["duration_unlimited"]


# ---------------------------------------------------------------- pieces and refusals
def test_figures_of_known_motion():
    """M1 = M2 = 1, dalpha = 2, lam = (3, 4) over 2 s; wheel 2 lifts at one sample, where its
    mu (meaningless there) is not counted."""
    t = np.linspace(0.0, 2.0, 11)
    one = np.ones_like(t)
    N2 = 6 * one
    N2[5] = -1.0
    mu2 = 0.2 * one
    mu2[5] = 9.0
    samples = {"t": t, "w": simpson_weights(t), "M1": one, "M2": -one, "dalpha1": 2 * one,
               "dalpha2": -2 * one, "lam1": 3 * one, "lam2": 4 * one, "N1": 4 * one, "N2": N2,
               "N3": 7 * one, "mu1": 0.5 * one, "mu2": mu2}
    f = figures_of(samples)
    assert (f.duration, f.peak_M1, f.peak_lambda, f.peak_wheel_speed) == (2.0, 1.0, 5.0, 2.0)
    assert f.energy == pytest.approx(8.0) and f.effort == pytest.approx(4.0)
    assert f.rms_M2 == pytest.approx(1.0)
    assert (f.mu1_needed, f.mu2_needed, f.friction_needed, f.least_load) == (0.5, 0.2, 0.5, -1.0)


@pytest.mark.parametrize("argv, message", [
    (["--intervals", "1"], "--intervals must be an integer >= 2"),
    (["--intervals", "x"], "--intervals must be an integer"),
    (["--scheme", "euler"], "unknown collocation scheme"),
    (["--torque-limit", "-1"], "--torque-limit must be positive"),
    (["--samples", "2"], "--samples must be an integer >= 3"),
    (["--friction", "0"], "--friction must be positive"),
    (["--lift-off", "-1"], "--lift-off must be"),
    (["--route", "nowhere.toml"], "--route: no such file"),
])
def test_bad_options_one_line_nothing_written(tmp_path, argv, message):
    out = tmp_path / "never"
    code, stdout, stderr = _cli(["compare", "--out", str(out), *argv])
    assert code == 2 and stdout == ""
    assert stderr.count("\n") == 1 and message in stderr
    assert not out.exists()


def test_invalid_runs_are_marked_and_exit_1(tmp_path):
    """A floor of friction 0.33: the paper's motion on the slope needs 0.344 at the dragging robot's
    wheels (invalid); the min-time profiles hold it and stay valid, slower."""
    out = tmp_path / "slippery"
    code, stdout, stderr = _cli(["compare", "--quick", "--friction", "0.33", "--out", str(out)])
    assert code == 1
    rows = {(r["layout"], float(r["gamma"]), r["profile"]): r
            for r in csv.DictReader(open(out / "comparison.csv"))}
    bad = rows[("dragging", math.pi / 24, "paper")]
    assert bad["valid"] == "False" and "drive wheel 1 needs friction 0.34" in bad["reasons"]
    assert float(bad["mu1_needed"]) > 0.33
    for key, row in rows.items():
        if key[2] == "min-time":
            assert row["valid"] == "True" and float(row["friction_needed"]) <= 0.33 * (1 + 1e-3)
    assert f"INVALID: dragging, gamma = {math.pi / 24:.6g} rad, paper: friction" in stdout
    js = json.loads((out / "comparison.json").read_text())
    assert js["valid"] is False and js["traction_limits"]["friction"] == 0.33
    md = (out / "report.md").read_text()
    assert "INVALID runs (not drawn in the figures" in md
    marked = re.findall(r"^\| (?:dragging|propelling) \| [^|]+ \| (?:paper|min-torque|min-time) \|.*"
                        r"\| INVALID \|$", md, flags=re.M)
    assert len(marked) == sum(r["valid"] == "False" for r in rows.values()) >= 1
    caption = js["figures"][f"profiles_dragging_gamma_{gamma_label(math.pi / 24)}.png"]
    assert "dragging_gamma_7.5deg_paper.csv" not in caption["data"] and "not drawn" in caption["caption"]
    assert "INVALID" in stderr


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
    assert stdout.count("INVALID: ") == 4 and "solve failed: infeasible_torque_limit" in stdout
    md = (out / "report.md").read_text()
    assert "INVALID runs (not drawn in the figures" in md


def test_a_route_that_grades_every_segment_is_compared_on_its_grades(tmp_path):
    """``examples/routes/ramp.toml`` (5 deg, then level): one case, on the route's own grades
    (the solves take no gamma: they refused one and the command stopped halfway)."""
    out = tmp_path / "report"
    ramp = Path(__file__).parents[1] / "examples" / "routes" / "ramp.toml"
    code, stdout, stderr = _cli(["compare", "--quick", "--route", str(ramp), "--out", str(out)])
    assert code == 0, stderr
    rows = list(csv.DictReader(open(out / "comparison.csv")))
    assert len(rows) == 6 and all(r["success"] == "True" and r["valid"] == "True" for r in rows)


def test_a_leg_with_moving_ends_gives_no_saving_against_the_paper(tmp_path):
    """The paper's motion runs from rest to rest; on a leg that starts at 0.4 m/s and ends at
    0.3 m/s the optima keep those speeds: "saving +50 %" compared two motions, and the report
    said "rest to rest"."""
    route = tmp_path / "leg.toml"
    route.write_text('[route]\nstart = [0.0, 0.0]\nheading = 0.0\nstart_speed = 0.4\nend_speed = 0.3\n'
                     '[[route.segment]]\ntype = "line"\nlength = 2.0\n')
    out = tmp_path / "leg"
    code, _, stderr = _cli(["compare", "--quick", "--route", str(route), "--out", str(out)])
    assert code in (0, 1), stderr
    rows = list(csv.DictReader(open(out / "comparison.csv")))
    assert {r["profile"] for r in rows} == {"paper", "min-torque", "min-time"}
    assert all(r["saving"] == "" and r["time_saved"] == "" for r in rows), rows
    md = (out / "report.md").read_text()
    assert "between the route's end speeds" in md and "paper's), rest to rest," not in md
    assert "the route's leg starts or ends moving" in md


def test_what_the_traction_limits_cost_is_measured_on_one_grid():
    """A light robot on small wheels (m4 = 2 kg, r = 0.04 m, l5 = 0.15 m), --quick: min-time runs
    into the wheel-speed limit, and the traction limits refine its grid to 268-313 intervals. The
    run without them stayed on its first 100 and came out 0.7 % slower: the limits "cost"
    -0.08 s. Now it starts from the grid of the run with them; the cost is that of the limits."""
    from twr_opt.studies.comparison import run_comparison

    params = RobotParams.paper().replace(m4=2.0, r=0.04, l5=0.15)
    comparison = run_comparison(params, CompareSettings.quick(layouts=(Layout.DRAGGING,)))
    timed = [run for run in comparison.runs if run.profile == "min-time"]
    assert len(timed) == 2 and all(run.valid for run in timed)
    for run in timed:
        free = comparison.unlimited[(run.layout, run.gamma)]
        assert free.optimal.intervals >= run.optimal.intervals  # from its grid, refined further at most
        assert set(run.optimal.p_nodes) <= set(free.optimal.p_nodes)
        assert comparison.traction_cost(run) > 0.0

"""A route that sets the grade of every segment: no output claims a single gamma.

Its solves take the route's grades (no gamma), but the outputs were labelled with the
first segment's: on a 5/-2/0/0/1 deg route ``compare`` printed gamma 5 in its table,
named its files ``*_gamma_5deg_*`` and said "gamma = 0.0872665 rad"; ``optimize``,
``paper`` and sweeps did the same. Now every label says the route's grades
(``path.grade_label``), the CSV gamma columns are empty, the JSON's gamma null with the
grades under ``route_grades``; a route that grades some segments only keeps its gamma.
"""

import contextlib
import csv
import io
import json
import math

import pytest

from twr_opt.cli import main
from twr_opt.path.geometry import paper_path
from twr_opt.path.grade_label import grade_label, grades_everywhere, route_grades
from twr_opt.path.route import Route
from twr_opt.sweep import SweepDefinition, SweepStore, parse_vary, solve_serial
from twr_opt.sweep.worker import clear_cache

GRADES_DEG = (5.0, -2.0, 0.0, 0.0, 1.0)
LABEL = "on the route's grades (5, -2, 0, 0, 1 deg)"
FIRST = "0.0872665"  # 5 deg in rad, as the messages printed it
FAST = ("--intervals", "20")
_SEGMENTS = ('type = "line"\nlength = 1.0\n', 'type = "line"\nlength = 0.5\n',
             'type = "clothoid"\nlength = 0.5\ncurvature_start = 0.0\ncurvature_end = 1.0\n',
             'type = "clothoid"\nlength = 0.5\ncurvature_start = 1.0\ncurvature_end = 0.0\n',
             'type = "line"\nlength = 0.5\n')


def route_file(path, grades):
    """A 3 m route, 5 segments; ``grades[i]`` (deg) on segment i, or None: none of its own."""
    text = '[route]\nstart = [0.0, 0.0]\nheading = "0"\n'
    for segment, grade in zip(_SEGMENTS, grades, strict=True):
        text += "\n[[route.segment]]\n" + segment + ("" if grade is None else f'gamma = "{grade:g} deg"\n')
    path.write_text(text)
    return path


def cli(*argv):
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(list(argv))
    return code, stdout.getvalue(), stderr.getvalue()


@pytest.fixture(scope="module")
def routes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("routes")
    return {"graded": route_file(folder / "graded.toml", GRADES_DEG),
            "partly": route_file(folder / "partly.toml", (5.0, None, None, None, None))}


def no_single_gamma(text: str) -> None:
    """No message claims a gamma: neither the first grade nor any "gamma = " at all."""
    assert FIRST not in text and "gamma = " not in text and "5deg" not in text, text


# ---------------------------------------------------------------- the helper
def test_the_label_of_the_routes_grades(routes):
    graded, partly = Route.from_toml(routes["graded"]), Route.from_toml(routes["partly"])
    assert route_grades(graded) == pytest.approx([math.radians(g) for g in GRADES_DEG])
    assert grades_everywhere(graded) and not grades_everywhere(partly)
    assert route_grades(partly) is None and route_grades(paper_path()) is None
    grades = route_grades(graded)
    assert grade_label(grades[0], grades) == LABEL
    assert grade_label(grades[0], grades, form="file") == "route-grades"
    assert grade_label(grades[0], grades, form="cell") == "route"
    assert grade_label(math.pi / 24, None) == "gamma = 0.1309 rad"  # one gamma: as before
    assert grade_label(math.pi / 24, None, "gamma_{deg:.6g}deg", "file") == "gamma_7.5deg"
    assert grade_label(0.0, (0.0,) * 3) == "on the route's grades (0 deg on every segment)"
    many = [math.radians(g) for g in range(-3, 7)]
    assert grade_label(0.0, many) == "on the route's grades (-3 to 6 deg over 10 segments)"
    with pytest.raises(ValueError, match="form"):
        grade_label(0.0, many, form="title")


# ---------------------------------------------------------------- compare
@pytest.fixture(scope="module")
def compared(routes, tmp_path_factory):
    out = tmp_path_factory.mktemp("compare") / "report"
    # Trapezoidal min-torque: Radau-3's stops for a while where the grade changes, and its
    # polynomial there runs back along the path (16.5 mm at N = 100: INVALID, exit 1).
    code, stdout, stderr = cli("compare", "--quick", "--scheme", "trapezoidal", "--route",
                               str(routes["graded"]), "--out", str(out))
    assert code == 0, stderr
    return {"out": out, "stdout": stdout, "stderr": stderr,
            "rows": list(csv.DictReader(open(out / "comparison.csv"))),
            "json": json.loads((out / "comparison.json").read_text()), "md": (out / "report.md").read_text()}


def test_compare_names_its_files_by_the_routes_grades(compared):
    names = sorted(p.name for p in compared["out"].iterdir())
    runs = [f"{layout}_route-grades_{profile}.csv" for layout in ("dragging", "propelling")
            for profile in ("paper", "min-torque", "min-time")]
    figures = ["profiles_dragging_route-grades.png", "profiles_propelling_route-grades.png"]
    assert names == sorted(runs + figures + ["comparison.csv", "comparison.json", "report.md", "summary.png",
                                             "route_dragging.png", "route_propelling.png"])
    assert compared["json"]["files"] and not [n for n in compared["json"]["files"] if "gamma" in n]


def test_compare_prints_the_routes_grades_not_a_gamma(compared):
    stdout, stderr = compared["stdout"], compared["stderr"]
    no_single_gamma(stdout)
    no_single_gamma(stderr)
    assert stderr.count(f"dragging, {LABEL}, min-torque") == 1 and f"propelling, {LABEL}: inverse" in stderr
    assert f"x 3 profiles {LABEL};" in stderr
    table = [line.split() for line in stdout.splitlines() if line.startswith(("dragging ", "propelling "))]
    assert len(table) == 6 + 2  # the comparison's runs, then the traction table's min-time rows
    assert all(cells[1] == "route" for cells in table), table


def test_compare_writes_no_gamma_in_its_columns(compared):
    rows, js = compared["rows"], compared["json"]
    assert len(rows) == 6 and all(r["gamma"] == "" and r["gamma_deg"] == "" for r in rows)
    assert all(float(r["duration"]) > 0 for r in rows)  # the numbers are there
    assert js["route_grades"] == pytest.approx([math.radians(g) for g in GRADES_DEG])
    assert all(r["gamma"] is None and r["gamma_deg"] is None for r in js["rows"])
    assert all(r["gamma"] is None and "route-grades" in r["csv"] for r in js["runs"])
    assert all(d["gamma"] is None for d in js["layout_differences"]) and js["layout_differences"]
    assert js["settings"]["gammas"] is None and js["paper_settings"]["gammas"] is None


def test_the_report_reads_the_routes_grades(compared):
    md = compared["md"]
    assert "γ = 5°" not in md and "At γ" not in md and "gamma_5deg" not in md
    assert f"- {LABEL[0].upper()}{LABEL[1:]} the min-torque profile" in md
    assert md.count("| dragging | route |") >= 3 and "the route sets the grade of every segment" in md
    assert "![dragging, on the route's grades (5, -2, 0, 0, 1 deg): speed of A" in md


# ---------------------------------------------------------------- optimize, paper
def test_optimize_on_the_routes_grades(routes, tmp_path):
    out = tmp_path / "o"
    code, stdout, stderr = cli("optimize", "--objective", "min-torque", "--mesh", "fixed", *FAST,
                               "--layout", "dragging", "--route", str(routes["graded"]), "--out", str(out))
    assert code in (0, 1), stderr
    assert sorted(p.name for p in out.iterdir()) == [
        "dragging_route-grades.csv", "optimal_dragging_route-grades.png", "route_dragging.png",
        "summary.json"]
    no_single_gamma(stdout)
    no_single_gamma(stderr)
    assert f"dragging, {LABEL} (cold, 1 solve(s)" in stderr and f"1 layout(s) {LABEL}," in stderr
    assert stdout.splitlines()[1].split()[:2] == ["route", "status"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cases"][0]["gamma"] is None and summary["cases"][0]["csv"] == "dragging_route-grades.csv"
    assert summary["route_grades"] == pytest.approx([math.radians(g) for g in GRADES_DEG])


def test_paper_on_the_routes_grades(routes, tmp_path):
    out = tmp_path / "p"
    code, stdout, stderr = cli("paper", "--samples", "501", "--route", str(routes["graded"]),
                               "--out", str(out))
    assert code == 0, stderr
    names = sorted(p.name for p in out.iterdir())
    assert [n for n in names if "route-grades" in n] == [
        "dragging_route-grades.csv", "dynamics_dragging_route-grades.png",
        "dynamics_propelling_route-grades.png", "loads_dragging_route-grades.png",
        "loads_propelling_route-grades.png", "propelling_route-grades.csv"]
    assert not [n for n in names if "gamma" in n]
    no_single_gamma(stdout)
    no_single_gamma(stderr)
    assert f"dragging, {LABEL}: valid" in stdout and f"propelling, {LABEL}: inverse dynamics" in stderr
    rows = [line.split() for line in stdout.splitlines() if line.startswith(("dragging ", "propelling "))]
    assert [cells[1] for cells in rows] == ["route", "route"]
    summary = json.loads((out / "summary.json").read_text())
    assert [c["gamma"] for c in summary["cases"]] == [None, None]
    assert summary["settings"]["gammas"] is None
    assert summary["route_grades"] == pytest.approx([math.radians(g) for g in GRADES_DEG])
    assert all(row["gamma"] is None for rows in summary["claim"]["comparisons"].values() for row in rows)


def test_a_route_that_grades_some_segments_keeps_its_gamma(routes, tmp_path):
    """The solve's gamma applies on the segments without a grade: the labels name it."""
    out = tmp_path / "p"
    code, stdout, stderr = cli("paper", "--samples", "501", "--layout", "dragging", "--gamma", "pi/24",
                               "--no-figures", "--route", str(routes["partly"]), "--out", str(out))
    assert code == 0, stderr
    assert sorted(p.name for p in out.iterdir()) == ["dragging_gamma_7.5deg.csv", "summary.json"]
    assert "dragging, gamma = 0.1309 rad: valid" in stdout
    assert [line.split()[1] for line in stdout.splitlines() if line.startswith("dragging ")] == ["0.1309"]
    assert "route's grades" not in stdout + stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cases"][0]["gamma"] == pytest.approx(math.pi / 24) and summary["route_grades"] is None
    out = tmp_path / "o"
    code, stdout, stderr = cli("optimize", "--objective", "min-torque", "--mesh", "fixed", *FAST,
                               "--layout", "dragging", "--gamma", "0", "--no-figures",
                               "--route", str(routes["partly"]), "--out", str(out))
    assert code in (0, 1), stderr
    assert sorted(p.name for p in out.iterdir()) == ["dragging_gamma_0deg.csv", "summary.json"]
    assert "dragging, gamma = 0 rad (cold" in stderr and "route's grades" not in stdout + stderr
    assert stdout.splitlines()[1].split()[:2] == ["0", "status"]
    assert json.loads((out / "summary.json").read_text())["cases"][0]["gamma"] == 0.0


# ---------------------------------------------------------------- sweeps
@pytest.mark.parametrize("which", ["graded", "partly"])
def test_a_sweep_records_no_gamma_on_the_routes_grades(routes, tmp_path, which):
    clear_cache()
    definition = SweepDefinition.create("min-torque", [parse_vary("l2=0.05,0.1")], layouts=["dragging"],
                                        route=Route.from_toml(routes[which]), intervals=20, mesh="fixed")
    rows = solve_serial(definition)
    clear_cache()
    with SweepStore(tmp_path, definition) as store:
        for row in rows:
            store.append(row | {"attempt": 1})
        store.finish(definition.points())
    written = list(csv.DictReader(open(tmp_path / "points.csv")))
    assert len(written) == 2 and all(r["success"] == "True" for r in written)
    manifest = json.loads((tmp_path / "sweep.json").read_text())
    if which == "graded":
        assert all(r["gamma"] == "" for r in written)
        assert definition.fixed["gamma"] is None and manifest["definition"]["fixed"]["gamma"] is None
    else:  # the default gamma applies on the segments without a grade
        assert all(float(r["gamma"]) == pytest.approx(math.pi / 24) for r in written)
        assert manifest["definition"]["fixed"]["gamma"] == pytest.approx(math.pi / 24)


def test_size_on_the_routes_grades(routes, tmp_path):
    out = tmp_path / "s"
    drive = "examples/drives/gearmotor_24v_40to1.toml"
    code, stdout, stderr = cli("size", *FAST, "--drive", drive, "--layout", "dragging", "--no-figures",
                               "--route", str(routes["graded"]), "--out", str(out))
    assert code == 0, stderr
    no_single_gamma(stderr)
    assert f"1 layout(s), paper duty, {LABEL}, wheel loads" in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"]["gamma"] is None
    assert summary["route_grades"] == pytest.approx([math.radians(g) for g in GRADES_DEG])

"""Every example route runs through the commands (fast settings) and is described in the outputs."""

import json
from pathlib import Path

import pytest

from twr_opt.cli import main
from twr_opt.path.route import Route

ROUTES = sorted((Path(__file__).parents[1] / "examples" / "routes").iterdir())


def test_the_examples_are_there():
    names = {p.name for p in ROUTES}
    assert {"paper.toml", "corridor_corner.toml", "s_bend.toml", "ramp.toml", "waypoints.csv"} <= names


@pytest.mark.parametrize("route", ROUTES, ids=lambda p: p.name)
def test_optimize_and_paper_take_the_route(route, tmp_path):
    read = Route.from_csv(route) if route.suffix == ".csv" else Route.from_toml(route)
    out = tmp_path / "optimize"
    code = main(["optimize", "--objective", "min-torque", "--route", str(route), "--layout", "dragging",
                 "--intervals", "40", "--out", str(out)])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["route"]["length"] == pytest.approx(read.length, rel=1e-12)
    assert summary["route"]["curvature_max"] == pytest.approx(read.curvature_max, rel=1e-12)
    assert (out / "route_dragging.png").stat().st_size > 0
    assert code == (0 if summary["all_valid"] else 1)
    assert summary["all_valid"], [c["reasons"] for c in summary["cases"]]
    out = tmp_path / "paper"
    code = main(["paper", "--route", str(route), "--layout", "dragging", "--out", str(out),
                 "--samples", "401"])
    assert code == 0 and (out / "route_dragging.png").exists()


def test_the_readme_corner(tmp_path):
    """The README's route example: the fastest run round the corridor corner, valid, 4.963 s."""
    out = tmp_path / "corner"
    corner = ROUTES[0].parent / "corridor_corner.toml"
    code = main(["optimize", "--objective", "min-time", "--route", str(corner), "--layout", "dragging",
                 "--out", str(out), "--no-figures"])
    (case,) = json.loads((out / "summary.json").read_text())["cases"]
    assert code == 0 and case["valid"]
    assert case["duration"] == pytest.approx(4.963, abs=5e-4)


def test_compare_takes_a_route(tmp_path):
    """The layout comparison along the S-bend: its report, the route as read, the route figures."""
    out = tmp_path / "compare"
    code = main(["compare", "--quick", "--route", str(ROUTES[0].parent / "s_bend.toml"), "--out", str(out)])
    record = json.loads((out / "comparison.json").read_text())
    route = Route.from_toml(ROUTES[0].parent / "s_bend.toml")
    assert record["route"]["length"] == pytest.approx(route.length, rel=1e-12)
    assert record["route"]["curvature_max"] == pytest.approx(route.curvature_max, rel=1e-12)
    assert (out / "route_dragging.png").exists() and (out / "route_propelling.png").exists()
    rows = record["rows"]
    assert len(rows) == 12 and code == (0 if all(r["valid"] for r in rows) else 1)

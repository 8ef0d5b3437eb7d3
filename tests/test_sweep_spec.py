"""Sweeps without solving: ``--vary`` parsing, the grid, block dispatch, the store, CLI refusals."""

import contextlib
import io
import json
import math
import sys

import numpy as np
import pytest

from twr_opt.cli import main
from twr_opt.drive.params import DriveParams
from twr_opt.model.layout import Layout
from twr_opt.model.params import RobotParams
from twr_opt.ocp.problem import MAX_INTERVALS
from twr_opt.path.route import Route
from twr_opt.sweep import SweepDefinition, SweepStore, parse_vary, read_rows
from twr_opt.sweep.blocks import BlockDispatcher
from twr_opt.sweep.spec import check_specs


def define(objective="min-torque", *specs, **kwargs):
    return SweepDefinition.create(objective, [parse_vary(s) for s in specs], **kwargs)


# ---------------------------------------------------------------- --vary
def test_range_is_evenly_spaced_with_both_ends():
    spec = parse_vary("l2=0.0:0.14:15")
    assert spec.field == "l2" and spec.is_param
    assert len(spec.values) == 15 and spec.values[0] == 0.0 and spec.values[-1] == 0.14
    np.testing.assert_allclose(np.diff(spec.values), 0.01, rtol=1e-12)
    assert parse_vary("l2=0.07:0.07:1").values == (0.07,)


def test_list_aliases_and_angles():
    assert parse_vary("gamma=0,0.1309").values == (0.0, 0.1309)
    assert parse_vary("gamma=0,pi/24").values == (0.0, math.pi / 24)
    assert parse_vary("gamma=-pi/24:pi/24:3").values == (-math.pi / 24, 0.0, math.pi / 24)
    assert parse_vary("T=18,20").field == "duration"
    assert parse_vary("torque-limit=1,2").field == "torque_limit"
    assert parse_vary(" lead_in = 0 , 0.5 ").values == (0.0, 0.5)


@pytest.mark.parametrize("text, words", [
    ("foo=1,2", "unknown field 'foo'"),
    ("layout=1,2", "--layout both"),
    ("l2", "expected FIELD="),
    ("=1,2", "no field name"),
    ("l2=", "no values"),
    ("l2=0:0.1", "START:STOP:COUNT"),
    ("l2=0:0.1:", "START:STOP:COUNT"),
    ("l2=0:0.1:0", "an empty range"),
    ("l2=0:0.1:-3", "at least 1"),
    ("l2=0.1:0.1:5", "an empty range"),
    ("l2=0:0.1:1", "START == STOP"),
    ("l2=0:0.1:2.5", "COUNT must be an integer"),
    ("l2=a,b", "l2 must be a number, got 'a'"),
    ("l2=0:x:3", "l2 must be a number, got 'x'"),
    ("l2=nan,1", "l2 must be a finite number"),
    ("l2=0.1,,0.2", "an empty value"),
    ("l2=0.1,0.1", "listed twice"),
    ("gamma=0,2", "(-pi/2, pi/2)"),
    ("period=0,1", "must be positive"),
    ("lead_in=-1,0", "must be >= 0"),
    ("track_offset=0.1,-0.2", "must be positive"),
])
def test_invalid_specs_name_the_problem(text, words):
    with pytest.raises(ValueError) as info:
        parse_vary(text)
    message = str(info.value)
    assert words in message and f"--vary {text!r}" in message
    assert "\n" not in message


@pytest.mark.parametrize("objective, specs, words", [
    ("min-torque", ["l2=0,0.1", "l2=0.05,0.06"], "already varied"),
    ("min-torque", ["T=18,19", "duration=20,21"], "already varied"),
    ("min-time", ["T=18,19"], "min-torque only"),
    ("min-torque", ["weight=1,2"], "time-energy objective only"),
    ("min-torque", ["l3=0.1,0.2"], "vary track_offset instead"),
    ("min-torque", ["l5=0.2,0.3", "track_offset=0.2,0.25"], "vary one of them"),
])
def test_specs_that_do_not_fit_together(objective, specs, words):
    with pytest.raises(ValueError, match=words):
        check_specs([parse_vary(s) for s in specs], objective)


# ---------------------------------------------------------------- the grid
def test_defaults_follow_optimize():
    d = define("min-torque", "l2=0,0.1")
    assert d.fixed["gamma"] == math.pi / 24
    assert d.fixed["duration"] is None  # the paper profile's, resolved by the worker
    assert d.fixed["torque_limit"] is None and d.fixed["wheel_speed_limit"] is None
    assert d.has == {"torque_limit": False, "wheel_speed_limit": False, "friction": False, "lift_off": False}
    t = define("min-time", "gamma=0,pi/24")
    assert (t.fixed["torque_limit"], t.fixed["wheel_speed_limit"]) == (2.0, 15.0)
    assert (t.fixed["friction"], t.fixed["lift_off"]) == (0.8, 1.0)  # ocp.spec.DEFAULT_TRACTION
    assert all(t.has.values()) and t.problem_limits == ("torque_limit", "wheel_speed_limit", "friction",
                                                        "lift_off")
    bare = define("min-time", "gamma=0,pi/24", no_default=("friction", "lift_off"))
    assert bare.fixed["friction"] is None and not bare.has["lift_off"]
    assert define("min-time", "gamma=0,0.1", lift_off=0.0).fixed["lift_off"] == 0.0  # a margin of 0
    assert define("time-energy", "l2=0,0.1", weight=0.1).fixed["weight"] == 0.1
    with pytest.raises(ValueError, match="needs a weight"):
        define("time-energy", "l2=0,0.1")
    with pytest.raises(ValueError, match="fixed value .* and varied"):
        define("min-torque", "duration=18,20", duration=19.0)
    with pytest.raises(ValueError, match="l5 only sets the default track offset"):
        define("min-torque", "l5=0.2,0.3", track_offset=0.27)
    with pytest.raises(ValueError, match="unknown collocation scheme"):
        define("min-torque", "l2=0,0.1", scheme="euler")


def test_without_a_scheme_each_objective_takes_its_own_as_optimize_does():
    """None: the worker takes ``ocp.spec.auto_scheme`` (min-energy on hermite-simpson: on the
    trapezoidal grid 2 of 3 points of a level straight missed the battery energy by 3 %)."""
    assert define("min-time", "gamma=0,0.1").scheme is None
    assert define("min-torque", "l2=0,0.1", scheme="Radau-3").scheme == "radau-3"
    from twr_opt.ocp.spec import auto_scheme
    assert auto_scheme("min-energy", None) == "hermite-simpson" and auto_scheme("min-time", None) == "radau-3"


def test_full_grid_with_stable_unique_ids():
    d = define("min-torque", "l2=0.0:0.14:15", "gamma=0,0.1309")
    points = d.points()
    assert d.size == len(points) == 2 * 15 * 2
    assert [p.index for p in points] == list(range(60))
    assert len({p.id for p in points}) == 60
    # Same definition, same ids; the id depends on the point, not on the grid around it.
    again = define("min-torque", "gamma=0,0.1309", "l2=0.0:0.14:15")
    assert {p.id for p in again.points()} == {p.id for p in points}
    first = points[0]
    assert first.layout is Layout.DRAGGING and first.varied == (("l2", 0.0), ("gamma", 0.0))
    assert points[1].varied == (("l2", 0.0), ("gamma", 0.1309))  # the last spec fastest


def test_an_impossible_design_fails_before_any_work():
    with pytest.raises(ValueError, match="l2=0.25 is invalid.*smaller than 'l'"):
        define("min-torque", "l2=0.1,0.25")
    with pytest.raises(ValueError, match="l2=0.2, l=0.15 is invalid"):
        define("min-torque", "l2=0.1,0.2", "l=0.15,0.3")


def test_resolution_track_offset_and_twins():
    d = define("min-torque", "l5=0.2,0.3", "m1=1.5,2.0")
    rows = [d.inputs(p) for p in d.points() if p.layout is Layout.DRAGGING]
    assert [r.track_offset for r in rows] == [0.2, 0.2, 0.3, 0.3]  # d follows l5
    assert [(r.params.m1, r.params.m2) for r in rows[:2]] == [(1.5, 1.5), (2.0, 2.0)]  # m2 = m1
    # With the twin varied too the wheels may differ.
    a = define("min-torque", "m1=1.5,2.0", "m2=1.0,3.0")
    assert {(x.params.m1, x.params.m2) for x in map(a.inputs, a.points())} == \
        {(1.5, 1.0), (1.5, 3.0), (2.0, 1.0), (2.0, 3.0)}
    fixed_d = define("min-torque", "l2=0,0.1", track_offset=0.133)
    assert {fixed_d.inputs(p).track_offset for p in fixed_d.points()} == {0.133}
    base = define("min-torque", "gamma=0,0.1", params=RobotParams.paper(l5=0.3))
    assert {base.inputs(p).track_offset for p in base.points()} == {0.3}


def test_one_problem_per_layout_and_geometry():
    def structures(d):
        return {d.structure_key(d.inputs(p)) for p in d.points()}

    fixed = {"mesh": "fixed"}
    # Design, gamma, limits: on the fixed mesh one problem per layout serves every point.
    assert len(structures(define("min-time", "l2=0:0.14:5", "gamma=0,0.1", "torque_limit=1,2", **fixed))) == 2
    assert define("min-time", "l2=0:0.14:5", **fixed).vary_design
    assert not define("min-time", "gamma=0,0.1", **fixed).vary_design
    assert not define("min-time", "l2=0:0.14:5").vary_design  # refined (the default): each design its own
    # Geometry: one per distinct path or track offset (l5 moves the tracked point).
    assert len(structures(define("min-torque", "amplitude=0.5,1", "gamma=0,0.1", layouts=["dragging"],
                                 **fixed))) == 2
    assert len(structures(define("min-torque", "l5=0.2,0.3", layouts=["dragging"], **fixed))) == 2
    offsets = define("min-torque", "track_offset=0.2,0.3,0.4", layouts=["dragging"], **fixed)
    assert len(structures(offsets)) == 3


def test_submission_order_steps_one_field_at_a_time():
    d = define("min-torque", "l2=0:0.14:5", "gamma=0,0.1", "amplitude=0.8,1")
    order = d.submission_order(d.points())
    assert sorted(p.index for p in order) == list(range(d.size))
    position = {s.field: {v: k for k, v in enumerate(s.values)} for s in d.specs}

    def coords(p):
        return [list(Layout).index(p.layout)] + [position[f][v] for f, v in p.varied]

    steps = [np.abs(np.subtract(coords(a), coords(b))) for a, b in zip(order, order[1:], strict=False)]
    assert all(s.sum() == 1 for s in steps)
    # Geometry outermost: each (layout, amplitude) is one run.
    runs = [(p.layout, dict(p.varied)["amplitude"]) for p in order]
    assert len([k for k in range(1, len(runs)) if runs[k] != runs[k - 1]]) == 3
    # Of the other fields, gamma (2 values) changes less often than l2 (5 values).
    changes = {f: sum(dict(a.varied)[f] != dict(b.varied)[f] for a, b in zip(order, order[1:], strict=False))
               for f in ("gamma", "l2")}
    assert changes["gamma"] < changes["l2"]


DRIVE = "examples/drives/gearmotor_24v_40to1.toml"
CORNER = "examples/routes/corridor_corner.toml"


def test_drive_gear_ratio_route_and_load_model():
    drive = DriveParams.from_toml(DRIVE)
    d = define("min-time", "gear_ratio=20:60:5", drive=drive, layouts=["dragging"])
    assert d.problem_limits == ("friction", "lift_off", "drive")  # the envelope instead of the boxes
    assert d.fixed["torque_limit"] is None and d.fixed["wheel_speed_limit"] is None
    ratios = [d.inputs(p).drive.gear_ratio for p in d.points()]
    assert ratios == [20.0, 30.0, 40.0, 50.0, 60.0] == [d.inputs(p).gear_ratio for p in d.points()]
    assert {d.inputs(p).drive.resistance for p in d.points()} == {drive.resistance}
    # The drive's numbers are parameters: one problem serves every ratio.
    assert len({d.structure_key(d.inputs(p)) for p in d.points()}) == 1
    plain = define("min-energy", "gamma=0,0.1", drive=drive, rms_current=True)
    assert plain.problem_limits == ("friction", "lift_off", "drive", "current_rms")
    assert {plain.inputs(p).gear_ratio for p in plain.points()} == {40.0}
    described = plain.describe()
    assert described["drive"]["name"] == drive.name and described["rms_current"] is True
    # The load model and the route are part of what a problem serves.
    keys = {wl: define("min-torque", "gamma=0,0.1", layouts=["dragging"], wheel_loads=wl)
            for wl in ("dynamic", "paper")}
    assert keys["dynamic"].describe()["wheel_loads"] == "dynamic"
    assert (keys["dynamic"].structure_key(keys["dynamic"].inputs(keys["dynamic"].points()[0]))
            != keys["paper"].structure_key(keys["paper"].inputs(keys["paper"].points()[0])))
    route = Route.from_toml(CORNER)
    r = define("min-torque", "l2=0,0.1", route=route, layouts=["dragging"])
    point = r.inputs(r.points()[0])
    assert point.amplitude is None and r.path(point) is route
    assert r.describe()["route"]["length"] == pytest.approx(route.length)
    assert r.route_key and r.structure_key(point) != keys["dynamic"].structure_key(
        keys["dynamic"].inputs(keys["dynamic"].points()[0]))


@pytest.mark.parametrize("kwargs, words", [
    ({"objective": "min-time", "specs": ["gear_ratio=20,40"]}, "the gear ratio is the drive's"),
    ({"objective": "min-energy", "specs": ["gamma=0,0.1"]}, "give a drive"),
    ({"objective": "min-torque", "specs": ["gamma=0,0.1"], "rms_current": True}, "continuous rating"),
    ({"objective": "min-torque", "specs": ["amplitude=0.5,1"], "route": "corner"}, "not with a route"),
    ({"objective": "min-torque", "specs": ["gamma=0,0.1"], "route": "corner", "lead_in": 0.2},
     "not with a route"),
    ({"objective": "min-torque", "specs": ["gamma=0,0.1"], "intervals": MAX_INTERVALS + 1},
     f"<= {MAX_INTERVALS}"),
    ({"objective": "min-torque", "specs": ["gamma=0,0.1"], "wheel_loads": "guess"}, "wheel"),
    ({"objective": "min-time", "specs": ["gamma=0,0.1"], "lift_off": -1.0}, "lift_off must be >= 0"),
])
def test_definitions_that_do_not_fit_the_drive_or_route(kwargs, words):
    kwargs = dict(kwargs)
    if kwargs.get("route") == "corner":
        kwargs["route"] = Route.from_toml(CORNER)
    with pytest.raises(ValueError, match=words):
        define(kwargs.pop("objective"), *kwargs.pop("specs"), **kwargs)


# ---------------------------------------------------------------- block dispatch
def test_blocks_hand_out_each_point_once_and_balance():
    dispatcher = BlockDispatcher(10, ["a", "b"])
    assert [dispatcher.take("a") for _ in range(3)] == [0, 1, 2]
    assert dispatcher.take("b") == 5  # the second half is b's
    taken = {0, 1, 2, 5}
    # b runs fast: it finishes its block, then steals the back half of a's.
    taken |= {dispatcher.take("b") for _ in range(4)}
    assert taken == {0, 1, 2, 5, 6, 7, 8, 9}
    stolen = dispatcher.take("b")
    assert stolen == 4  # a keeps 3, b takes 4 (a's block [3, 5) split)
    assert dispatcher.take("a") == 3
    assert dispatcher.take("a") is None and dispatcher.take("b") is None
    assert dispatcher.remaining == 0


def test_blocks_steal_for_an_unbuilt_problem_only_when_worth_it():
    groups = ["drag"] * 6 + ["prop"] * 6
    dispatcher = BlockDispatcher(12, ["a", "b"], groups)
    dispatcher.foreign_min = 5
    assert [dispatcher.take("a") for _ in range(6)] == list(range(6))
    assert dispatcher.take("b") == 6
    # b's 5 left are 'prop', a problem a has not built: 5 >= foreign_min, a takes the back half.
    assert dispatcher.take("a") == 10  # [7, 12) split at 10
    dispatcher = BlockDispatcher(12, ["a", "b"], groups)
    dispatcher.foreign_min = 6
    assert [dispatcher.take("a") for _ in range(6)] == list(range(6))
    assert dispatcher.take("b") == 6
    assert dispatcher.take("a") is None  # 5 < 6: b finishes them, warm, without a second build
    assert [dispatcher.take("b") for _ in range(5)] == [7, 8, 9, 10, 11]
    # Within a problem a worker already has, it steals whatever the size.
    same = BlockDispatcher(8, ["a", "b"], ["g"] * 8)
    same.foreign_min = 100
    assert [same.take("a") for _ in range(4)] == [0, 1, 2, 3]
    assert same.take("a") == 6


def test_blocks_of_a_worker_that_left_go_to_others():
    dispatcher = BlockDispatcher(6, ["a", "b"])
    assert dispatcher.take("a") == 0
    dispatcher.release("a")
    got = []
    while (k := dispatcher.take("c")) is not None:
        got.append(k)
    while (k := dispatcher.take("b")) is not None:
        got.append(k)
    assert sorted(got) == [1, 2, 3, 4, 5]


# ---------------------------------------------------------------- the store
def fake_row(point, success=True, status="Solve_Succeeded", attempt=1, valid=None):
    return {"id": point.id, "index": point.index, "layout": point.layout.value, **dict(point.varied),
            "success": success, "valid": success if valid is None else valid, "status": status,
            "reasons": "" if success else f"{status}: why", "objective": 1.0 if success else math.nan,
            "attempt": attempt, "message": "a, \"quoted\" message", "finished_at": "now"}


def test_store_resumes_and_repairs_a_cut_row(tmp_path):
    d = define("min-torque", "l2=0,0.05,0.1", layouts=["dragging"])
    points = d.points()
    with SweepStore(tmp_path / "s", d) as store:
        assert store.pending(points) == points
        store.append(fake_row(points[0]))
        store.append(fake_row(points[1], success=False, status="Infeasible_Problem_Detected"))
        store.append(fake_row(points[2], success=False, status="error"))
    csv_path = tmp_path / "s" / "points.csv"
    with open(csv_path, "a") as f:
        f.write(points[0].id + ",0,dragg")  # a kill in the middle of a row
    with SweepStore(tmp_path / "s", d) as store:
        assert set(store.rows) == {p.id for p in points}
        # Failed points are done (a deterministic verdict); only 'error' is retried.
        assert store.pending(points) == [points[2]]
        assert store.pending(points, retry_failed=True) == points[1:]
        assert store.next_attempt(points[2].id) == 2 and store.next_attempt("new") == 1
        store.append(fake_row(points[2], attempt=2))
        counts = store.finish(points)
    assert counts == {"points": 3, "done": 3, "succeeded": 2, "failed": 1, "invalid": 0}
    rows = read_rows(csv_path)
    assert [r["id"] for r in rows] == [p.id for p in points]  # grid order, one row per id
    assert rows[2]["attempt"] == 2 and rows[0]["message"] == "a, \"quoted\" message"
    assert rows[0]["valid"] is True and rows[1]["valid"] is False and rows[1]["reasons"].endswith(": why")
    manifest = json.loads((tmp_path / "s" / "sweep.json").read_text())
    assert manifest["state"] == "complete" and manifest["definition"]["vary"][0]["field"] == "l2"


def test_store_retries_what_an_interrupt_cut_short(tmp_path):
    """A solve a Ctrl-C stopped on a worker is no verdict: solved again on resume, like
    an error; an invalid result is a result (kept), counted apart."""
    d = define("min-torque", "l2=0,0.05,0.1", layouts=["dragging"])
    points = d.points()
    with SweepStore(tmp_path / "s", d) as store:
        store.append(fake_row(points[0], success=False, status="interrupted"))
        store.append(fake_row(points[1], valid=False))
    with SweepStore(tmp_path / "s", d) as store:
        assert store.pending(points) == [points[0], points[2]]
        counts = store.finish(points)
    assert counts["invalid"] == 1 and counts["done"] == 2
    manifest = json.loads((tmp_path / "s" / "sweep.json").read_text())
    assert manifest["state"] == "running" and "interrupted" in manifest["resume"]
    units = manifest["units"]
    assert list(units) == manifest["columns"]
    assert units["l2"] == "m" and units["objective"] == "N^2 m^2 s" and units["min_N3"] == "N"
    assert units["peak_mu1"] == "-" and units["valid"] == ""


def test_store_refuses_another_sweep_and_a_second_writer(tmp_path):
    d = define("min-torque", "l2=0,0.1")
    with SweepStore(tmp_path, d):
        with pytest.raises(ValueError, match="another sweep is writing"):
            SweepStore(tmp_path, d).open()
    with pytest.raises(ValueError, match="holds a different sweep"):
        SweepStore(tmp_path, define("min-torque", "l2=0,0.12")).check()
    (tmp_path / "f").write_text("x")
    with pytest.raises(ValueError, match="not a directory"):
        SweepStore(tmp_path / "f", d).check()


# ---------------------------------------------------------------- the command
def run_cli(argv):
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(argv)
    return code, stdout.getvalue(), stderr.getvalue()


@pytest.mark.parametrize("vary", ["foo=1,2", "l2=0:0.1:0", "l2=a,b", "l2=", "l2=0.1,0.1", "l3=0.1,0.2"])
def test_cli_invalid_vary_is_one_line_before_any_work(vary, tmp_path, monkeypatch):
    def no_work(*args, **kwargs):
        raise AssertionError("work started")

    monkeypatch.setattr("twr_opt.cli.sweep.run_sweep", no_work)
    out = tmp_path / "out"
    code, stdout, stderr = run_cli(["sweep", "--objective", "min-torque", "--vary", "gamma=0,0.1",
                                    "--vary", vary, "--out", str(out)])
    assert code == 2 and stdout == ""
    assert stderr.count("\n") == 1 and stderr.startswith("twr-opt sweep: error: ")
    assert not out.exists()


@pytest.mark.parametrize("extra, words", [
    (["--objective", "fastest"], "--objective must be one of"),
    (["--layout", "sideways"], "--layout must be"),
    (["--intervals", "1"], "--intervals must be an integer >= 2"),
    (["--intervals", "2"], "intervals must be at least the number of path segments (3)"),
    (["--torque-limit", "-1"], "--torque-limit must be positive"),
    (["--workers", "0"], "--workers must be an integer >= 1"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers applies to the embedded"),
    (["--scheme", "euler"], "unknown collocation scheme"),
    (["--objective", "min-energy"], "give a drive"),
    (["--gear-ratio", "20:60:5"], "the gear ratio is the drive's"),
    (["--gear-ratio", "20:60", "--drive", DRIVE], "--gear-ratio must be START:STOP:COUNT"),
    (["--gear-ratio", "20:60:0", "--drive", DRIVE], "--gear-ratio '20:60:0'"),
    (["--drive", "/nonexistent/drive.toml"], "drive file"),
    (["--lift-off", "-1"], "--lift-off must be >= 0"),
    (["--friction", "0"], "--friction must be positive"),
    (["--route", "/nonexistent/route.toml"], "no such file"),
    (["--route", CORNER, "--vary", "amplitude=0.5,1"], "not with a route"),
    (["--intervals", str(MAX_INTERVALS + 1)], f"<= {MAX_INTERVALS}"),
    (["--vary", "N0=40,50"], "--vary N0: the dynamic wheel loads follow the masses"),
])
def test_cli_invalid_options(extra, words, tmp_path, monkeypatch):
    monkeypatch.setattr("twr_opt.cli.sweep.run_sweep", lambda *a, **k: pytest.fail("work started"))
    argv = ["sweep", "--objective", "min-torque", "--vary", "l2=0,0.1", "--out", str(tmp_path / "o")]
    code, _, stderr = run_cli(argv + extra)
    assert code == 2 and words in stderr and stderr.count("\n") == 1


def test_cli_without_dask_says_how_to_install(tmp_path, monkeypatch):
    # An import of a module mapped to None in sys.modules raises ImportError.
    monkeypatch.setitem(sys.modules, "distributed", None)
    code, stdout, stderr = run_cli(["sweep", "--objective", "min-torque", "--vary", "l2=0,0.1",
                                    "--out", str(tmp_path / "o")])
    assert code == 2 and stdout == ""
    assert stderr.count("\n") == 1 and "pip install 'twr-opt[sweep]'" in stderr
    assert not (tmp_path / "o").exists()


def test_the_summary_points_a_fixed_mesh_to_the_refinement():
    from twr_opt.sweep.progress import sweep_summary

    row = {"layout": "dragging", "success": True, "valid": False, "objective": 5.3, "id": "a", "index": 0,
           "status": "Solve_Succeeded", "reasons": "friction: drive wheel 1 needs friction 0.82 | limit ..."}
    fixed, refined = sweep_summary([row], "fixed"), sweep_summary([row], "refined")
    assert "dragging    1/1 solved, 0 valid" in fixed and "invalid: 1 x friction" in fixed
    assert "--mesh refined" in fixed and "--mesh refined" not in refined


def test_numpy_numbers_are_written_as_plain_numbers(tmp_path):
    """A drive sweep's battery energy came as a numpy float and was written as its repr,
    ``np.float64(134.42...)``: the next run could not read the file (exit 2, no resume)."""
    d = define("min-torque", "l2=0,0.05", layouts=["dragging"])
    points = d.points()
    with SweepStore(tmp_path / "s", d) as store:
        for point in points:
            store.append(fake_row(point) | {"objective": np.float64(134.42436018002337),
                                            "attempt": np.int64(1)})
    text = (tmp_path / "s" / "points.csv").read_text()
    assert "np." not in text
    with SweepStore(tmp_path / "s", d) as store:
        assert store.pending(points) == []
    rows = read_rows(tmp_path / "s" / "points.csv")
    assert [r["objective"] for r in rows] == [134.42436018002337] * 2


def test_the_weight_is_per_joule_with_a_drive(tmp_path):
    """With a drive, time-energy weighs the battery energy (T + w E): w is in s/J, not the
    1/(N^2 m^2) of the torques' effort."""
    from twr_opt.drive.params import DriveParams

    for drive, unit in ((None, "1/(N^2 m^2)"), (DriveParams.from_toml(DRIVE), "s/J")):
        d = define("time-energy", "weight=0.01,0.1", layouts=["dragging"], drive=drive)
        with SweepStore(tmp_path / unit.replace("/", "_"), d) as store:
            store.finish(d.points())
        manifest = json.loads((tmp_path / unit.replace("/", "_") / "sweep.json").read_text())
        assert manifest["units"]["weight"] == unit


def test_an_interrupted_sweep_says_so_with_what_it_has(tmp_path):
    """sweep.json said 'running', 0 done, after Ctrl-C with 13 of 20 points in points.csv."""
    d = define("min-torque", "l2=0,0.05,0.1", layouts=["dragging"])
    points = d.points()
    with pytest.raises(KeyboardInterrupt), SweepStore(tmp_path / "s", d) as store:
        store.append(fake_row(points[0]))
        store.append(fake_row(points[1]))
        raise KeyboardInterrupt
    manifest = json.loads((tmp_path / "s" / "sweep.json").read_text())
    assert manifest["state"] == "interrupted" and manifest["counts"]["done"] == 2
    with SweepStore(tmp_path / "s", d) as store:  # and a resume takes it up
        assert store.pending(points) == [points[2]]

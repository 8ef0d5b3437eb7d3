"""Sweeps that change the loads, the drive or the route, solved serially (``worker.solve_point``).

No cluster: the points are solved in this process as a worker solves them
(``solve_serial``), small grids at N = 30. Checked against what the sweep
does not compute: eq. (18) by hand in the paper's load model (on the level
each wheel carries ``N0 (1 - l2/l)`` throughout, ``N0 = 0.5 (m1 + m2 + m4)
10`` from the table's rule), and a problem built for one design or drive
against the sweep's parametric re-solve of it.
"""

import math

import numpy as np
import pytest

from twr_opt.drive.params import DriveParams
from twr_opt.model.params import RobotParams
from twr_opt.ocp import OptimalProfile, PathDynamics, VelocityProfileProblem
from twr_opt.ocp.spec import auto_scheme
from twr_opt.path.geometry import paper_path
from twr_opt.path.route import Route
from twr_opt.path.tracking import PathTracking
from twr_opt.sweep import SweepDefinition, SweepStore, parse_vary, solve_serial
from twr_opt.sweep.worker import clear_cache

N = 30
DRIVE = "examples/drives/gearmotor_24v_40to1.toml"


def solve(objective, *specs, **kwargs):
    """The sweep solved here, on the fixed mesh (one problem, warm) unless ``mesh`` says otherwise."""
    clear_cache()
    kwargs.setdefault("mesh", "fixed")
    definition = SweepDefinition.create(objective, [parse_vary(s) for s in specs], intervals=N, **kwargs)
    rows = solve_serial(definition)
    clear_cache()
    return definition, rows


def test_a_sweep_over_m4_changes_the_dynamic_loads():
    definition, rows = solve("min-torque", "m4=4,5.67,8", layouts=["dragging"], gamma=0.0)
    rows = sorted(rows, key=lambda r: r["m4"])
    assert [r["m4"] for r in rows] == [4.0, 5.67, 8.0]
    assert all(r["success"] and r["valid"] and r["reasons"] == "" for r in rows)
    for key in ("min_N1", "min_N2", "min_N3"):
        values = [r[key] for r in rows]
        assert len(set(values)) == 3 and values == sorted(values), key  # a heavier chassis loads more
    assert all(r["peak_mu1"] > 0 and r["peak_mu2"] > 0 for r in rows)
    assert all(math.isnan(r["drive_smoothing"]) for r in rows)  # no drive: none
    # N0 follows the masses (the table's rule), though the dynamic loads do not use it.
    assert [r["N0"] for r in rows] == pytest.approx([0.5 * (3.0 + m4) * 10 for m4 in (4.0, 5.67, 8.0)])
    # The parametric re-solve of a design equals a problem built for it.
    params = RobotParams.paper(m4=8.0)
    dyn = PathDynamics(PathTracking(paper_path(), params, "dragging"))
    problem = VelocityProfileProblem(dyn, "min-torque", intervals=N)
    direct = problem.solve(gamma=0.0, duration=problem.paper_guess[0])
    assert rows[-1]["objective"] == pytest.approx(direct.objective, rel=1e-7)
    assert rows[-1]["min_N3"] == pytest.approx(np.min(direct.histories["N3"]), rel=1e-6)


@pytest.mark.parametrize("pinned", [False, True])
def test_paper_loads_follow_n0_which_follows_the_masses_unless_pinned(pinned, tmp_path):
    """Eq. (18) on the level: N1 = N2 = N0 (1 - l2/l) at every instant."""
    if pinned:
        path = tmp_path / "robot.toml"
        path.write_text("N0 = 43.35\n")
        params = RobotParams.from_toml(path)
        assert params.n0_pinned
    else:
        params = RobotParams.paper()
    _, rows = solve("min-torque", "m4=4,8", layouts=["propelling"], gamma=0.0, params=params,
                    wheel_loads="paper")
    rows = sorted(rows, key=lambda r: r["m4"])
    assert all(r["success"] for r in rows)
    expected_N0 = [43.35, 43.35] if pinned else [0.5 * (3.0 + 4.0) * 10, 0.5 * (3.0 + 8.0) * 10]
    assert [r["N0"] for r in rows] == pytest.approx(expected_N0, rel=1e-12)
    for row, N0 in zip(rows, expected_N0, strict=True):
        assert row["min_N1"] == pytest.approx(N0 * (1 - 0.07 / 0.217), rel=1e-9)
        assert row["min_N2"] == pytest.approx(N0 * (1 - 0.07 / 0.217), rel=1e-9)


def test_gear_ratio_sweep_re_solves_one_problem_warm():
    drive = DriveParams.from_toml(DRIVE)
    definition, rows = solve("min-time", "gear_ratio=30,40,50", layouts=["dragging"], gamma=math.pi / 24,
                             drive=drive)
    by_ratio = {r["gear_ratio"]: r for r in rows}
    assert sorted(by_ratio) == [30.0, 40.0, 50.0]
    assert sum(r["build_time"] > 0 for r in rows) == 1  # one problem for every ratio
    assert sorted(r["start"] for r in rows) == ["cold", "warm", "warm"]
    assert all(r["success"] and r["battery_energy"] > 0 for r in rows)
    assert len({r["T"] for r in rows}) == 3
    assert all(r["torque_limit"] is None for r in rows)  # the drive's envelope, not the boxes
    # The file's own ratio, by a problem built for it alone.
    dyn = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), "dragging"))
    direct = VelocityProfileProblem(dyn, "min-time", intervals=N, scheme=auto_scheme("min-time", None),
                                    limits=["friction", "lift_off", "drive"]).solve(
        gamma=math.pi / 24, friction=0.8, lift_off=1.0, drive=drive)
    assert by_ratio[40.0]["T"] == pytest.approx(direct.duration, rel=1e-6)
    assert by_ratio[40.0]["valid"] == direct.valid
    # The drive model's smoothing each point's optimiser used (min-time: not narrowed), in W.
    assert all(r["drive_smoothing"] == pytest.approx(direct.drive_eps, rel=1e-12) for r in rows)


def test_a_sweep_on_a_route_records_its_verdicts():
    route = Route.from_toml("examples/routes/corridor_corner.toml")
    definition, rows = solve("min-torque", "l2=0.05,0.1", layouts=["dragging"], route=route)
    assert definition.describe()["route"]["length"] == pytest.approx(route.length)
    assert all(r["success"] for r in rows)
    for r in rows:  # valid, or invalid with its reasons, never silent
        assert r["valid"] == (r["reasons"] == "")
    assert rows[0]["amplitude"] is None


def test_invalid_points_carry_their_reasons():
    """A duration far too short: solved, invalid, the reasons in the row."""
    _, rows = solve("min-torque", "duration=0.1,19", layouts=["dragging"], gamma=0.0)
    short, long = sorted(rows, key=lambda r: r["duration"])
    assert short["success"] and not short["valid"]
    assert "lift-off" in short["reasons"] and " | " in short["reasons"] and short["min_N1"] < 0
    assert long["success"] and long["valid"] and long["reasons"] == ""


def test_refined_mesh_makes_min_time_points_valid():
    """The fixed mesh's min-time exceeds the wheel-speed limit between its nodes (the
    trapezoidal NLP's zig-zag): invalid. Refined per point, the limits hold and the
    points are valid, on finer grids than the sweep's."""
    specs = ("gamma=0,pi/24",)
    _, fixed = solve("min-time", *specs, layouts=["dragging"], scheme="trapezoidal")
    assert all(r["success"] for r in fixed)
    assert not any(r["valid"] for r in fixed) and all("limit between nodes" in r["reasons"] for r in fixed)
    assert {r["intervals_final"] for r in fixed} == {N}
    _, refined = solve("min-time", *specs, layouts=["dragging"], mesh="refined")
    assert all(r["success"] and r["valid"] for r in refined), [r["reasons"] for r in refined]
    assert all(r["intervals_final"] > N and r["start"] == "cold" for r in refined)
    by_gamma = {r["gamma"]: r for r in fixed}
    for r in refined:  # the same optimum, to the discretisation
        assert r["T"] == pytest.approx(by_gamma[r["gamma"]]["T"], rel=2e-2)


def test_a_solve_stopped_by_ctrl_c_on_a_worker_is_recorded_for_a_retry(monkeypatch, tmp_path):
    """On a worker thread CasADi catches the signal itself and stops IPOPT
    (``User_Requested_Stop``): the row says ``interrupted``, and a resume solves it again."""
    def stopped(self, **kwargs):
        return OptimalProfile(success=False, status="User_Requested_Stop", message="stopped",
                              objective_name="x", scheme="trapezoidal", intervals=N, iterations=3,
                              solve_time=0.1, objective=math.nan, duration=math.nan, gamma=kwargs["gamma"])

    monkeypatch.setattr(VelocityProfileProblem, "solve", stopped)
    definition, rows = solve("min-torque", "l2=0.05,0.1", layouts=["dragging"])
    assert {r["status"] for r in rows} == {"interrupted"} and not any(r["success"] for r in rows)
    with SweepStore(tmp_path / "s", definition) as store:
        for row in rows:
            store.append(row)
    with SweepStore(tmp_path / "s", definition) as store:
        assert store.pending(definition.points()) == definition.points()

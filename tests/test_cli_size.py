"""``twr-opt size``: the verdict table, its files, and what fails."""

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest

from twr_opt.cli import main
from twr_opt.drive import DriveParams
from twr_opt.drive.sizing import RATIO_TOL
from twr_opt.ocp.spec import DEFAULT_TRACTION

DRIVES = Path(__file__).parents[1] / "examples" / "drives"
RMS_FAILURE = DRIVES / "gearmotor_12v_20to1.toml"
COMFORTABLE = DRIVES / "gearmotor_24v_40to1.toml"


def run(tmp_path, *args):
    out = tmp_path / "size"
    code = main(["size", "--intervals", "40", "--out", str(out), *args])
    return code, out


def test_folder_of_drives_writes_one_record_per_drive_and_layout(tmp_path, capsys):
    code, out = run(tmp_path, "--drive", str(DRIVES), "--no-figures")
    summary = json.loads((out / "summary.json").read_text())
    records = summary["records"]
    assert len(records) == 4 * 2 and {r["layout"] for r in records} == {"dragging", "propelling"}
    for r in records:
        assert {"drive", "layout", "pass", "current_peak", "current_continuous", "voltage",
                "no_load_speed", "battery_energy_J", "minimum_time_s"} <= set(r)
        assert r["pass"] == all(r[k] <= 1 + RATIO_TOL for k in ("current_peak", "current_continuous",
                                                                 "voltage", "no_load_speed"))
    by = {(r["drive"], r["layout"]): r for r in records}
    assert not by[("12 V gearmotor 20:1", "dragging")]["pass"]
    assert by[("12 V gearmotor 20:1", "dragging")]["current_continuous"] > 1
    assert by[("24 V gearmotor 40:1", "propelling")]["pass"]
    assert code == 0  # some drive passes on both layouts
    assert "passes on every layout: " in capsys.readouterr().out


def test_a_drive_passes_its_own_fastest_run(tmp_path):
    """Its min-time runs at the drive's voltage, held to 1e-3 between the nodes: it failed
    itself at a voltage ratio of 1.0009 (exit 1)."""
    code, out = run(tmp_path, "--drive", str(COMFORTABLE), "--layout", "dragging", "--duty", "min-time",
                    "--no-figures")
    record = json.loads((out / "summary.json").read_text())["records"][0]
    assert record["voltage"] > 0.99  # it runs at the supply
    assert record["pass"] and code == 0, record


def test_a_route_that_grades_every_segment_takes_no_gamma(tmp_path):
    """size gave its default pi/24 to every solve, which such a route refuses: exit 2 with no
    --gamma given. Now the route's grades; a --gamma given is refused."""
    route = tmp_path / "slope.toml"
    route.write_text('[route]\nstart = [0.0, 0.0]\nheading = 0.0\ngamma = "5 deg"\n'
                     '[[route.segment]]\ntype = "line"\nlength = 2.0\n')
    code, out = run(tmp_path, "--drive", str(COMFORTABLE), "--layout", "dragging", "--route", str(route),
                    "--no-figures")
    assert code == 0 and json.loads((out / "summary.json").read_text())["records"][0]["pass"]
    code, _ = run(tmp_path / "again", "--drive", str(COMFORTABLE), "--layout", "dragging", "--route",
                  str(route), "--gamma", "0.1", "--no-figures")
    assert code == 2


def test_a_drive_over_its_rms_rating_fails_and_the_command_exits_1(tmp_path, capsys):
    code, out = run(tmp_path, "--drive", str(RMS_FAILURE), "--no-figures")
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    assert all(not r["pass"] for r in summary["records"])
    assert any("RMS current" in reason for r in summary["records"] for reason in r["reasons"])


def test_csv_columns_follow_the_drive_formulas(tmp_path):
    code, out = run(tmp_path, "--drive", str(COMFORTABLE), "--layout", "dragging", "--no-figures")
    assert code == 0
    drive = DriveParams.from_toml(COMFORTABLE)
    rows = np.genfromtxt(out / "dragging_24_V_gearmotor_40_1.csv", delimiter=",", names=True)
    n, eta, kt, R = drive.gear_ratio, drive.efficiency, drive.torque_constant, drive.resistance
    for i in (1, 2):
        da, dda, M = rows[f"dalpha{i}"], rows[f"ddalpha{i}"], rows[f"M{i}"]
        factor = np.where(M * da >= 0, 1 / (n * eta), eta / n)
        tau = drive.rotor_inertia * n * dda + M * factor
        np.testing.assert_allclose(rows[f"w{i}"], n * da, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(rows[f"tau{i}"], tau, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(rows[f"I{i}"], tau / kt, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(rows[f"V{i}"], R * tau / kt + kt * n * da, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(rows[f"P{i}"], rows[f"V{i}"] * rows[f"I{i}"], rtol=1e-9, atol=1e-9)
    P = np.column_stack([rows["P1"], rows["P2"]])
    battery = np.sum(np.maximum(P, 0) + drive.regeneration * np.minimum(P, 0), axis=1)
    np.testing.assert_allclose(rows["P_battery"], battery, rtol=1e-9, atol=1e-9)
    # The record's energy is the weighted sum of the CSV's battery power.
    record = json.loads((out / "summary.json").read_text())["records"][0]
    energy = float(np.sum(rows["quadrature_weight"] * rows["P_battery"]))
    assert record["battery_energy_J"] == pytest.approx(energy, rel=1e-9)


def test_min_energy_duty_and_figures(tmp_path):
    code, out = run(tmp_path, "--drive", str(COMFORTABLE), "--layout", "propelling", "--duty", "min-energy")
    summary = json.loads((out / "summary.json").read_text())
    (record,) = summary["records"]
    assert record["duty"] == "min-energy" and record["figure"] and (out / record["figure"]).stat().st_size > 0
    assert record["battery_energy_J"] > 0


@pytest.mark.parametrize("args, message", [
    (["--drive", "nowhere.toml"], "nowhere.toml"),
    (["--drive", str(COMFORTABLE), "--duty", "fastest"], "--duty"),
    (["--drive", str(COMFORTABLE), "--gamma", "x"], "--gamma"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, message):
    code, out = run(tmp_path, *args)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0] and not out.exists()


def test_gear_ratio_grid_and_refined_best(tmp_path):
    code, out = run(tmp_path, "--drive", str(DRIVES / "gearmotor_12v_60to1.toml"), "--layout", "dragging",
                    "--gear-ratio", "30:110:9", "--no-figures")
    assert code == 0
    (study,) = json.loads((out / "summary.json").read_text())["gear_ratio"]
    values = [v for v in study["values"] if v is not None]
    assert study["search_value"] <= min(values) + 1e-9  # the search never does worse than the grid
    assert 40 < study["best_gear_ratio"] < 80 and not study["best_at_edge_of_grid"]
    # The best ratio solved again on a refined mesh: valid (limits held between the nodes),
    # within 2 % of its value on the grid's one mesh (N = 40: the RMS current's integral
    # converges with the mesh too; 1.1 % here).
    assert study["best_valid"] and study["best_reasons"] == [] and study["best_intervals"] > 0
    assert study["best_value"] == pytest.approx(study["search_value"], rel=2e-2)
    rows = (out / "gear_ratio.csv").read_text().splitlines()
    assert rows[0] == "layout,drive,gear_ratio,objective,value,unit,status,valid,reasons"
    assert len(rows) == 1 + 9
    # an invalid grid point says why
    for row in csv.DictReader(io.StringIO("\n".join(rows))):
        assert (row["valid"] == "True") == (row["reasons"] == "") or row["status"] != "Solve_Succeeded", row


def test_refined_gear_ratio_is_a_local_minimum():
    """The golden-section optimum against re-solves 1 % either side of it."""
    import dataclasses

    from twr_opt import RobotParams
    from twr_opt.ocp import PathDynamics, VelocityProfileProblem
    from twr_opt.path import PathTracking, paper_path
    from twr_opt.studies.gear_ratio import gear_ratio_study

    drive = DriveParams.from_toml(DRIVES / "gearmotor_12v_60to1.toml")
    params = RobotParams.paper()
    study = gear_ratio_study(params, paper_path(), "dragging", drive, [40, 60, 80, 100], "min-time",
                             gamma=np.pi / 24, intervals=40)
    # the study's limits: the envelope, the RMS rating and the traction limits
    limits = ["drive", "current_rms", *DEFAULT_TRACTION]
    problem = VelocityProfileProblem(PathDynamics(PathTracking(paper_path(), params, "dragging")),
                                     "min-time", intervals=40, limits=limits)
    for factor in (0.99, 1.01):
        near = problem.solve(gamma=np.pi / 24, **DEFAULT_TRACTION,
                             drive=dataclasses.replace(drive, gear_ratio=study.best_ratio * factor))
        assert near.success and near.duration >= study.search_value - 1e-6


def test_compare_report_gains_a_drives_section(tmp_path):
    out = tmp_path / "compare"
    code = main(["compare", "--quick", "--drive", str(COMFORTABLE), "--out", str(out)])
    assert code == 0
    record = json.loads((out / "comparison.json").read_text())
    rows = record["drives"]
    assert {r["profile"] for r in rows} == {"paper", "min-torque", "min-time"}
    assert all(r["drive"] == "24 V gearmotor 40:1" and "ratios" in r for r in rows)
    # The paper's motion on the slope: the verdict `twr-opt size` gives it (its own samples and
    # quadrature: trapezoid weights on 2001 samples, against the comparison's Simpson weights).
    paper = next(r for r in rows if r["profile"] == "paper" and r["gamma"] > 0 and r["layout"] == "dragging")
    size_code, size_out = run(tmp_path, "--drive", str(COMFORTABLE), "--layout", "dragging", "--no-figures")
    (sized,) = json.loads((size_out / "summary.json").read_text())["records"]
    assert paper["pass"] and sized["pass"] and size_code == 0
    for k in ("current_peak", "current_continuous", "voltage", "no_load_speed"):
        assert paper["ratios"][k] == pytest.approx(sized[k], rel=1e-2), k
    assert "## Drives" in (out / "report.md").read_text()


def test_the_load_model_is_an_option_and_is_recorded(tmp_path):
    """Paper loads (eq. 18) understate the drive-wheel loads, so the RMS current they need is lower."""
    ratios = {}
    for model in ("paper", "dynamic"):
        code, out = run(tmp_path / model, "--drive", str(COMFORTABLE), "--layout", "dragging", "--no-figures",
                        "--wheel-loads", model)
        summary = json.loads((out / "summary.json").read_text())
        assert code == 0 and summary["settings"]["wheel_loads"] == model
        ratios[model] = summary["records"][0]["current_continuous"]
    assert ratios["paper"] < ratios["dynamic"]


def test_drives_whose_names_make_the_same_file_are_refused(tmp_path, capsys):
    """'my motor' and 'my-motor' both wrote dragging_my_motor.csv: the second overwrote the
    first, and both records of summary.json named that one file (battery 74.11 J in the record,
    88.49 J in the file). Now refused before any solving, naming both drives and the file."""
    text = COMFORTABLE.read_text()
    for stem, name in (("a", "my motor"), ("b", "my-motor")):
        named = text.replace('name = "24 V gearmotor 40:1"', f'name = "{name}"')
        (tmp_path / f"{stem}.toml").write_text(named)
    code, out = run(tmp_path, "--drive", str(tmp_path / "a.toml"), "--drive", str(tmp_path / "b.toml"),
                    "--layout", "dragging", "--no-figures")
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and not out.exists()
    assert "'my motor'" in err[0] and "'my-motor'" in err[0] and "dragging_my_motor" in err[0]


def test_a_best_ratio_past_the_last_that_solved_is_at_the_edge():
    """A min-energy study at T = 8 s over 1:400:5 (ideal 24 V drive, 3 m up 10 deg) solved
    n = 100.75 only (67.47 J; 200.5 and above cannot make 8 s); the search found 170.45 (66.54 J)
    beside 170.77, which failed: the energy still falling where the drive stops carrying the
    duty, and the study said the best was not at the edge. Past the ratios that solved is."""
    from twr_opt.studies.gear_ratio import GearRatioStudy

    drive = DriveParams.from_toml(COMFORTABLE)
    nan = float("nan")

    def study(values, best):
        return GearRatioStudy(drive, "dragging", "min-energy", np.array([1.0, 100.75, 200.5, 300.25, 400.0]),
                              np.array(values), ("",) * 5, (True,) * 5, best, 66.54, None)

    assert study([nan, 67.47, nan, nan, nan], 170.45).best_at_edge
    assert study([nan, 67.47, 66.9, nan, nan], 50.3).best_at_edge  # before the first that solved
    assert study([nan, 67.47, 66.9, nan, nan], 200.5).best_at_edge
    assert not study([nan, 67.47, 66.6, 66.9, nan], 210.0).best_at_edge  # between two that solved

"""``twr-opt size``: every duty carries the model's verdict; options that do nothing are refused.

The paper's motion as a duty was never judged: on a 15 deg ramp of friction 0.3 (the motion
needs 0.48), with the caster lifting (l2 = 0, downhill: N3 < 0) and above an arc's speed limit
(0.31 m/s on a 0.2 m/s arc) ``size`` printed ``ok`` and exited 0 where ``paper`` said INVALID.
Now such a duty is INVALID with its reasons, passes no drive, and the command exits 1 after
writing. ``--duration`` with a duty it does not set, ``--gear-objective`` without
``--gear-ratio`` and a drive rated for more continuous than peak current were accepted
silently; ``summary.json`` named no unit of its CSV columns, whose quadrature weight ``w``
sat beside the motor speeds ``w1, w2``.
"""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from twr_opt.cli import main
from twr_opt.drive import DriveParams
from twr_opt.drive.params import DRIVE_FIELDS
from twr_opt.output.sizing_files import SIZING_COLUMNS

DRIVE = Path(__file__).parents[1] / "examples" / "drives" / "gearmotor_24v_40to1.toml"
CSV_NAME = "dragging_24_V_gearmotor_40_1.csv"
RAMP = '[route]\nstart = [0.0, 0.0]\nheading = {heading}\n[[route.segment]]\ntype = "line"\n' \
       'length = 3.0\ngamma = "15 deg"\n{extra}'
ARC = ('[route]\nstart = [0.0, 0.0]\nheading = 0.0\ngamma = 0.0\n'
       '[[route.segment]]\ntype = "line"\nlength = 2.0\n'
       '[[route.segment]]\ntype = "arc"\nradius = 1.0\nangle = "pi/2"\nspeed_limit = {limit}\n'
       '[[route.segment]]\ntype = "line"\nlength = 2.0\n')
SLOPE = '[route]\nstart = [0.0, 0.0]\nheading = 0.0\ngamma = "5 deg"\n[[route.segment]]\ntype = "line"\n' \
        'length = 2.0\n'


def size(tmp_path, name, *args, files=None):
    """Run ``size`` on the dragging layout (fast settings); ``files``: {name: text} written first,
    their paths passed where ``args`` name them as ``{name}``."""
    paths = {}
    for key, text in (files or {}).items():
        paths[key] = tmp_path / f"{name}_{key}.toml"
        paths[key].write_text(text)
    out = tmp_path / name
    argv = ["size", "--intervals", "20", "--layout", "dragging", "--no-figures", "--out", str(out),
            *(a.format(**{k: str(v) for k, v in paths.items()}) for a in args)]
    return main(argv), out


def summary_of(out):
    return json.loads((out / "summary.json").read_text())


def findings(record):
    return [f["check"] for f in record["duty_verdict"]["findings"]]


@pytest.mark.parametrize("case, files, extra_args, check, amount", [
    # the route's own friction, 0.3, against the 0.48 the paper's take-off needs
    ("slip", {"route": RAMP.format(heading="0.0", extra="friction = 0.3\n")}, (), "friction",
     lambda f: f["amount"] > 0.45 and f["limit"] == pytest.approx(0.3)),
    # l2 = 0 downhill: the caster carries a negative load from the start
    ("lift", {"route": RAMP.format(heading='"pi"', extra=""), "params": "l2 = 0.0\n"},
     ("--params", "{params}"), "lift-off", lambda f: f["amount"] < 0 and f["limit"] == 1.0),
    # the paper's 0.3 m/s on an arc limited to 0.2 m/s
    ("slow", {"route": ARC.format(limit=0.2)}, (), "speed limit",
     lambda f: f["amount"] > 0.3 and f["limit"] == pytest.approx(0.2)),
])
def test_an_invalid_paper_duty_passes_no_drive(tmp_path, capsys, case, files, extra_args, check, amount):
    code, out = size(tmp_path, case, "--drive", str(DRIVE), "--route", "{route}", *extra_args, files=files)
    stdout = capsys.readouterr().out
    assert code == 1
    summary = summary_of(out)
    (record,) = summary["records"]
    assert record["duty"] == "paper" and not record["valid"] and not record["pass"]
    assert not summary["all_valid"] and summary["all_layouts_passed_by"] == []
    # the drive itself would carry the motion: the failure is the duty's, and it says so
    assert all(record[k] < 1 for k in ("current_peak", "current_continuous", "voltage", "no_load_speed"))
    assert set(findings(record)) == {check}
    assert all(amount(f) for f in record["duty_verdict"]["findings"]), record["duty_verdict"]
    assert record["reasons"][0].startswith(f"the paper duty is INVALID: {check}: ")
    # the duty's CSV is written for a look, the table marks the row, a line gives the reason
    assert record["csv"] == CSV_NAME and (out / CSV_NAME).stat().st_size > 0
    row = next(line for line in stdout.splitlines() if line.startswith("dragging   24 V gearmotor"))
    assert row.split()[5] == "INV"
    assert f"dragging, 24 V gearmotor 40:1: the paper duty is INVALID: {check}: " in stdout
    assert "passes on every layout: none" in stdout


@pytest.fixture(scope="module")
def valid_run(tmp_path_factory):
    """A duty that holds: the paper's motion up a 5 deg slope, and on the arc limited to 0.5 m/s."""
    tmp = tmp_path_factory.mktemp("valid")
    slope = size(tmp, "slope", "--drive", str(DRIVE), "--route", "{route}", files={"route": SLOPE})
    arc = size(tmp, "arc", "--drive", str(DRIVE), "--route", "{route}",
               files={"route": ARC.format(limit=0.5)})
    return slope, arc


def test_a_valid_paper_duty_stays_valid_and_passes(valid_run):
    for (code, out), checks in zip(valid_run, (["lift-off", "friction"],
                                               ["lift-off", "friction", "speed limit"]), strict=True):
        summary = summary_of(out)
        (record,) = summary["records"]
        assert code == 0 and record["valid"] and record["pass"] and summary["all_valid"]
        assert record["duty_verdict"] == {"valid": True, "reasons": [], "findings": [], "checks": checks}
        assert record["reasons"] == []


def test_an_optimal_duty_carries_its_profiles_verdict(tmp_path):
    code, out = size(tmp_path, "fast", "--drive", str(DRIVE), "--route", "{route}", "--duty", "min-time",
                     files={"route": SLOPE})
    (record,) = summary_of(out)["records"]
    assert code == 0 and record["valid"] and record["pass"]
    checks = set(record["duty_verdict"]["checks"])
    assert {"lift-off", "friction", "limits between nodes", "model error"} <= checks


def test_summary_gives_the_unit_of_every_column_and_field(valid_run):
    (_, out), _ = valid_run
    summary = summary_of(out)
    with open(out / CSV_NAME, newline="") as f:
        header = next(csv.reader(f))
    assert header == summary["columns"] == list(SIZING_COLUMNS)
    assert list(summary["units"]) == header  # every column, in order
    assert "w" not in header and header[-1] == "quadrature_weight"
    assert summary["units"]["quadrature_weight"] == "s" and summary["units"]["w1"] == "rad/s"
    assert summary["units"]["I1"] == "A" and summary["units"]["N3"] == "N" and summary["units"]["mu1"] == "-"
    assert set(summary["settings_units"]) == set(summary["settings"])
    assert summary["settings_units"]["lift_off"] == "N" and summary["settings_units"]["gamma"] == "rad"
    assert tuple(summary["drive_units"]) == DRIVE_FIELDS and summary["drive_units"]["resistance"] == "ohm"
    # the weights are those of the duty's time integrals: they sum to its duration, and weigh
    # the battery power to the record's energy
    rows = np.genfromtxt(out / CSV_NAME, delimiter=",", names=True)
    (record,) = summary["records"]
    assert float(np.sum(rows["quadrature_weight"])) == pytest.approx(record["duration_s"], rel=1e-12)
    assert record["battery_energy_J"] == pytest.approx(float(np.sum(rows["quadrature_weight"]
                                                                    * rows["P_battery"])), rel=1e-9)


@pytest.mark.parametrize("args, words", [
    (["--duration", "5"], ["--duration", "--duty paper"]),
    (["--duty", "min-time", "--duration", "5"], ["--duration", "--duty min-time"]),
    (["--gear-ratio", "30:50:3", "--duration", "5"], ["--duration", "--gear-objective min-time"]),
    (["--gear-objective", "min-energy"], ["--gear-objective", "--gear-ratio"]),
    (["--gear-objective", "min-time"], ["--gear-objective", "--gear-ratio"]),
    (["--gear-ratio", "30:50:3", "--gear-objective", "fastest"], ["--gear-objective", "fastest"]),
])
def test_an_option_without_effect_is_one_line_and_exit_2(tmp_path, capsys, args, words):
    code, out = size(tmp_path, "bad", "--drive", str(DRIVE), *args)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and not out.exists(), err
    assert all(w in err[0] for w in words), err[0]


def test_duration_and_gear_objective_say_where_they_apply(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "1000")  # no line breaks inside the words
    with pytest.raises(SystemExit):
        main(["size", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "only with --duty min-energy or --gear-objective min-energy" in text
    assert "min-energy at --duration); only with --gear-ratio" in text


def test_continuous_current_above_peak_is_refused(tmp_path, capsys):
    fields = {k: getattr(DriveParams.from_toml(DRIVE), k) for k in DRIVE_FIELDS}
    with pytest.raises(ValueError, match=r"current_continuous \(6 A\) must not exceed current_peak \(4 A\)"):
        DriveParams(name="x", **(fields | {"current_continuous": 6.0}))
    equal = DriveParams(name="x", **(fields | {"current_continuous": 4.0}))  # equal ratings: fine
    assert equal.current_continuous == equal.current_peak == 4.0
    text = DRIVE.read_text().replace("current_continuous = 1.5", "current_continuous = 6")
    assert text != DRIVE.read_text()
    bad = tmp_path / "hot.toml"
    bad.write_text(text)
    code, out = size(tmp_path, "hot", "--drive", str(bad))
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and not out.exists()
    assert "hot.toml" in err[0] and "current_continuous" in err[0] and "current_peak" in err[0]

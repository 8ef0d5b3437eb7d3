"""Drive files: the fields, their checks, and loading files and folders."""

import math
from pathlib import Path

import numpy as np
import pytest

from twr_opt.drive import DRIVE_FIELDS, DriveParams, load_drives

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "drives"

GOOD = {"name": "test drive", "gear_ratio": 30.0, "efficiency": 0.85, "torque_constant": 0.02,
        "resistance": 1.2, "voltage": 12.0, "current_peak": 5.0, "current_continuous": 1.5,
        "rotor_inertia": 1.0e-6, "regeneration": 0.0}


def _write(tmp_path, table: dict, name="drive.toml", extra: str = "") -> Path:
    lines = ["[drive]"] + [f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"'
                           for k, v in table.items()]
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n" + extra)
    return path


def test_reads_the_brief_example(tmp_path):
    d = DriveParams.from_toml(_write(tmp_path, GOOD))
    assert d == DriveParams(**GOOD)
    assert d.no_load_speed == pytest.approx(12.0 / 0.02)
    assert d.wheel_no_load_speed == pytest.approx(12.0 / 0.02 / 30.0)
    assert d.stall_current == pytest.approx(10.0)
    np.testing.assert_array_equal(d.vector(), [GOOD[k] for k in DRIVE_FIELDS])
    assert d.describe().startswith("test drive")


@pytest.mark.parametrize("field", [k for k in DRIVE_FIELDS if k not in ("rotor_inertia", "regeneration")])
def test_non_positive_field_names_field_and_file(tmp_path, field):
    path = _write(tmp_path, {**GOOD, field: 0.0})
    with pytest.raises(ValueError, match=rf"drive\.toml: drive\.{field} must be positive"):
        DriveParams.from_toml(path)
    with pytest.raises(ValueError, match=field):
        DriveParams(**{**GOOD, field: -1.0})


@pytest.mark.parametrize("field", DRIVE_FIELDS + ("name",))
def test_missing_field(tmp_path, field):
    table = {k: v for k, v in GOOD.items() if k != field}
    with pytest.raises(ValueError, match=rf"drive\.toml: missing drive\.{field}"):
        DriveParams.from_toml(_write(tmp_path, table))


def test_unknown_key_and_table(tmp_path):
    with pytest.raises(ValueError, match=r"drive\.toml: unknown key drive\.gear_ration"):
        DriveParams.from_toml(_write(tmp_path, {**GOOD, "gear_ration": 3.0}))
    with pytest.raises(ValueError, match=r"unknown table or key motor"):
        DriveParams.from_toml(_write(tmp_path, GOOD, extra="[motor]\nx = 1\n"))
    path = tmp_path / "empty.toml"
    path.write_text("name = 'x'\n")
    with pytest.raises(ValueError, match="empty.toml"):
        DriveParams.from_toml(path)


@pytest.mark.parametrize(("field", "value", "message"), [
    ("efficiency", 1.01, r"efficiency must be in \(0, 1\]"),
    ("efficiency", 0.0, "efficiency must be positive"),
    ("regeneration", 1.5, r"regeneration must be in \[0, 1\]"),
    ("regeneration", -0.1, "regeneration must be >= 0"),
    ("rotor_inertia", -1e-6, "rotor_inertia must be >= 0"),
    ("voltage", math.inf, "voltage must be a finite number"),
    ("voltage", math.nan, "voltage must be a finite number"),
    ("voltage", "12", "voltage must be a number"),
    ("voltage", True, "voltage must be a number"),
    ("name", "", "name must be a non-empty string"),
])
def test_ranges(field, value, message):
    with pytest.raises(ValueError, match=message):
        DriveParams(**{**GOOD, field: value})


def test_boundary_values_accepted():
    d = DriveParams(**{**GOOD, "efficiency": 1, "regeneration": 1, "rotor_inertia": 0})
    assert (d.efficiency, d.regeneration, d.rotor_inertia) == (1.0, 1.0, 0.0)
    assert isinstance(d.efficiency, float)


def test_bad_toml_and_missing_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[drive\n")
    with pytest.raises(ValueError, match="bad.toml: the drive file is not valid TOML"):
        DriveParams.from_toml(path)
    with pytest.raises(ValueError, match="drive file not found: .*nothere.toml"):
        DriveParams.from_toml(tmp_path / "nothere.toml")


def test_load_drives_files_and_folders(tmp_path):
    _write(tmp_path, {**GOOD, "name": "b"}, "b.toml")
    _write(tmp_path, {**GOOD, "name": "a"}, "a.toml")
    (tmp_path / "notes.txt").write_text("not a drive")
    assert [d.name for d in load_drives(tmp_path)] == ["a", "b"]
    assert [d.name for d in load_drives([tmp_path / "b.toml", tmp_path])] == ["b", "a", "b"]
    with pytest.raises(ValueError, match="no such drive file"):
        load_drives(tmp_path / "missing")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="no \\*.toml"):
        load_drives(empty)
    with pytest.raises(ValueError, match="no drive files given"):
        load_drives([])


def test_examples_load():
    drives = load_drives(EXAMPLES)
    assert len(drives) >= 3
    assert len({d.name for d in drives}) == len(drives)
    for path in sorted(EXAMPLES.glob("*.toml")):
        text = path.read_text()
        assert text.lstrip().startswith("#"), f"{path.name}: say where the numbers come from"
        assert "llustrative" in text or "datasheet" in text

"""Tests of the model's command-line commands, ``twr-opt params`` and ``twr-opt audit``.

References
----------
The CLI contract (``twr_opt/cli/__init__.py``): exit code 0 on success, 1
when the audit fails its tolerance, 2 with one line on stderr for an error
the user can fix; ``--help`` exits 0. The printed numbers are checked against
the paper's table and against values computed here.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from twr_opt.cli import main


def test_audit_passes(capsys):
    assert main(["audit", "--states", "300"]) == 0
    out = capsys.readouterr().out
    for layout, eq in (("dragging", "(19)"), ("propelling", "(25)")):
        line = next(line for line in out.splitlines() if line.startswith(layout))
        assert eq in line
        rel, absolute = (float(x) for x in line.split()[-2:])
        assert 0 <= rel <= 1e-9 and absolute >= 0
    assert "PASS" in out


def test_audit_default_states(capsys):
    assert main(["audit"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^dragging\s+\(19\)\s+1000\s", out, re.M)
    assert "PASS" in out


def test_params_table(capsys):
    assert main(["params"]) == 0
    out = capsys.readouterr().out
    table, derived = out.split("derived:")
    rows = {line.split()[0]: line.split() for line in table.splitlines() if line.strip()}
    assert set(rows) >= {"m1", "m2", "m4", "Ix1", "Iz1", "Iz4", "N0", "f1", "l", "l1", "l2",
                         "l3", "l4", "l5", "r", "r3", "hS", "g"}
    # The table's values with their units (Noga, §6).
    for name, value, unit in (("m1", 1.5, "kg"), ("m4", 5.67, "kg"), ("N0", 43.35, "N"),
                              ("l", 0.217, "m"), ("r", 0.0825, "m"), ("hS", 0.1, "m")):
        assert float(rows[name][1]) == pytest.approx(value, rel=1e-6), name
        assert rows[name][2] == unit, name
    assert "kg m^2" in rows["Iz4"][2] + " " + rows["Iz4"][3]
    # Derived quantities.
    assert re.search(r"total mass.*\b8\.67 kg", derived)
    assert re.search(r"h1 = l1 / r\s+1\.9757", derived)                  # 0.163 / 0.0825
    assert re.search(r"static wheel load.*\b29\.366\d* N", derived)    # 43.35 (1 - 0.07/0.217)
    assert re.search(r"N0 source.*table", derived)


def test_params_from_file(tmp_path, capsys):
    path = tmp_path / "robot.toml"
    path.write_text('m4 = 6.5\nn0 = "derived"\n')
    assert main(["params", "--params", str(path)]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.startswith("N0 "))
    assert float(row.split()[1]) == pytest.approx(0.5 * (1.5 + 1.5 + 6.5) * 9.81, rel=1e-6)
    assert "derived" in out


@pytest.mark.parametrize("text", ["mass4 = 6.5\n", "m4 = -1\n", "l2 = 0.3\n", "m1 = = 2\n", None])
@pytest.mark.parametrize("command", ["params", "audit"])
def test_bad_params_file(tmp_path, capsys, text, command):
    path = tmp_path / "bad.toml"
    if text is not None:
        path.write_text(text)
    assert main([command, "--params", str(path)]) == 2
    captured = capsys.readouterr()
    if command == "params":
        assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"twr-opt {command}: error:")


def test_audit_refuses_asymmetric_robot(tmp_path, capsys):
    path = tmp_path / "asym.toml"
    path.write_text("m2 = 2.0\n")
    assert main(["audit", "--params", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "m1 = m2" in err[0]


def test_audit_bad_state_count(capsys):
    assert main(["audit", "--states", "0"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv", [["--help"], ["params", "--help"], ["audit", "--help"]])
def test_help(argv, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert "usage:" in out
    if len(argv) > 1:
        assert "--params" in out


def test_installed_entry_point():
    """The console script runs (the command a user types)."""
    script = Path(sys.executable).parent / "twr-opt"
    if not script.exists():
        pytest.skip("twr-opt console script not installed next to this interpreter")
    result = subprocess.run([str(script), "params"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0
    assert "N0" in result.stdout


@pytest.mark.parametrize("command", ["params", "audit"])
@pytest.mark.parametrize("text, warns", [
    ("N0 = 43.35\nm4 = 6.5\n", True),    # pinned, the masses changed: stale
    ("N0 = 43.35\n", False),             # pinned at the table's masses: as the table has it
    ("m4 = 6.5\n", False),               # N0 follows the masses (0.5 (m1 + m2 + m4) 10)
])
def test_a_pinned_n0_with_other_masses_is_warned_about(tmp_path, capsys, command, text, warns):
    path = tmp_path / "robot.toml"
    path.write_text(text)
    argv = [command, "--params", str(path)] + (["--states", "50"] if command == "audit" else [])
    assert main(argv) == 0
    captured = capsys.readouterr()
    warnings = [line for line in captured.err.splitlines() if "warning" in line]
    if warns:
        assert len(warnings) == 1
        assert warnings[0].startswith(f"twr-opt {command}: warning: N0 = 43.35 N is pinned")
        assert "m1, m2, m4 = 1.5, 1.5, 6.5 kg" in warnings[0] and str(path) in warnings[0]
    else:
        assert warnings == []
    assert captured.out  # the command ran as usual

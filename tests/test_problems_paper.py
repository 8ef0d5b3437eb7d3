"""``problems/paper_case.py`` runs as a script and prints the paper's case."""

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parent.parent / "problems" / "paper_case.py"


def _run(*args, cwd):
    return subprocess.run([sys.executable, str(SCRIPT), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_fast_run_prints_every_case(tmp_path):
    proc = _run("--fast", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].split()[:3] == ["layout", "gamma[deg]", "T[s]"]
    assert sum(line.startswith(("dragging ", "propelling ")) for line in lines) == 4
    assert "lead-in: max |dbeta| = 0 rad/s, max |dpsi| = 0 rad/s (zero)" in proc.stdout
    assert "lead-out" in proc.stdout and "paper's claim" in proc.stdout
    assert "every case valid" in proc.stdout
    assert list(tmp_path.iterdir()) == []  # writes nothing unless asked


def test_run_writes_the_paper_outputs(tmp_path):
    proc = _run("--fast", "--out", "out", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert [(c["layout"], c["samples"]) for c in summary["cases"]] == [
        ("dragging", 501), ("dragging", 501), ("propelling", 501), ("propelling", 501)]
    assert "wrote 18 files" in proc.stderr
    assert summary["wheel_loads"] == "paper" and summary["valid"] is True


def test_script_reads_like_the_mathematics():
    """STYLE.md #10: the banner sections, in order; no sys.path hacks."""
    text = SCRIPT.read_text()
    banners = ["parameters", "model", "variables", "objective", "dynamics", "constraints",
               "boundary conditions", "initial guess", "solve", "post-processing"]
    positions = [text.find(f"# {'-' * 66} {b}\n") for b in banners]
    assert -1 not in positions and positions == sorted(positions)
    assert "sys.path" not in text and "import *" not in text

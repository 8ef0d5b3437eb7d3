"""``problems/paper_min_torque.py`` and ``problems/paper_min_time.py`` run as scripts
(STYLE.md #8): their hand-written Opti problems agree with the package."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
BANNERS = ["parameters", "model", "variables", "objective", "dynamics", "constraints",
           "boundary conditions", "initial guess", "solve", "post-processing"]


def _run(name, *args, cwd):
    return subprocess.run([sys.executable, str(PROBLEMS / name), *args], cwd=cwd, capture_output=True,
                          text=True, timeout=300)


def _table(stdout: str) -> list[list[str]]:
    return [line.split() for line in stdout.splitlines() if line.startswith(("dragging ", "propelling "))]


def test_paper_min_torque_fast(tmp_path):
    proc = _run("paper_min_torque.py", "--fast", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    rows = _table(proc.stdout)
    assert [(r[0], r[1]) for r in rows] == [("dragging", "0.1309"), ("dragging", "0.0000"),
                                            ("propelling", "0.1309"), ("propelling", "0.0000")]
    for r in rows:
        J, J_package, rel, J_tp, J_paper = float(r[2]), float(r[5]), float(r[6]), float(r[7]), float(r[8])
        # Two formulations (collocated heading vs exact beta(p)): they differ by the
        # heading's discretisation, 1.2e-5 at N = 30.
        assert rel < 5e-5 and abs(J - J_package) < 5e-5 * J
        assert J_tp < J_paper  # the optimum beats the paper's profile at its own duration
    assert "Opti and the package agree; every optimum beats the paper's profile." in proc.stdout
    assert list(tmp_path.iterdir()) == []


def test_paper_min_time_fast(tmp_path):
    pytest.importorskip("toppra")
    proc = _run("paper_min_time.py", "--fast", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    rows = _table(proc.stdout)
    assert len(rows) == 4
    for r in rows:
        T, T_package, T_topp = float(r[2]), float(r[5]), float(r[6])
        assert abs(T - T_package) < 5e-5 * T
        assert 1.0 < T / T_topp < 1.03  # N = 30 is coarse; within 0.5 % at N = 100 (test_ocp_toppra)
    assert "Opti and the package agree." in proc.stdout


@pytest.mark.parametrize("name", ["paper_min_torque.py", "paper_min_time.py"])
def test_scripts_read_like_the_mathematics(name):
    """STYLE.md #10: the banner sections in order, casadi as ca, numpy as np, no sys.path hacks."""
    text = (PROBLEMS / name).read_text()
    # Banners in loops are indented further, with shorter rules to keep the width.
    found = [re.search(rf"^ *# -{{40,}} {b}$", text, re.MULTILINE) for b in BANNERS]
    assert all(found), [b for b, m in zip(BANNERS, found, strict=True) if not m]
    positions = [m.start() for m in found]
    assert positions == sorted(positions)
    assert "import casadi as ca\n" in text and "import numpy as np\n" in text
    assert "sys.path" not in text and "import *" not in text

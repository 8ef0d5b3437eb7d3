"""Ctrl-C during a long solve: ``twr-opt optimize`` exits with 130 within seconds and writes nothing.

A real process and a real SIGINT: the command runs a large min-time problem
(8000 intervals: seconds of solver iterations, IPOPT's or the cone
program's), the test waits for the progress line that says the problem is
built (the solve starts right after it) or, where the command prints none
before solving, for its first progress line and a few seconds more, sends
SIGINT and times the exit. The ocp layer stops IPOPT at its next iteration
(``ocp/interrupt.py``; Clarabel by its termination callback) and the command
line turns the ``KeyboardInterrupt`` into 130; the writing is all or nothing,
so no output directory may appear.
"""

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

_MAIN = "import sys; from twr_opt.cli import main; sys.exit(main())"
EXIT_WITHIN = 5.0  # s from the signal
BUILT_WITHIN = 120.0  # s for the build (2 shared cores)
STARTED_WAIT = 8.0  # s after the first progress line, where no "built in" line comes


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process is POSIX")
def test_sigint_during_a_solve_exits_130_and_writes_nothing(tmp_path: Path):
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", _MAIN, "optimize", "--objective", "min-time", "--intervals", "8000",
           "--layout", "dragging", "--gamma", "pi/24", "--no-figures", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=os.environ | {"PYTHONUNBUFFERED": "1"})
    lines: list[str] = []
    built, started = threading.Event(), threading.Event()

    def read_stderr():
        for line in proc.stderr:
            lines.append(line)
            started.set()
            if "built in" in line:
                built.set()

    reader = threading.Thread(target=read_stderr, daemon=True)
    reader.start()
    try:
        clock = time.perf_counter()
        first = None
        while not built.wait(0.2) and proc.poll() is None and time.perf_counter() - clock < BUILT_WITHIN:
            if started.is_set() and first is None:
                first = time.perf_counter()
            if first is not None and time.perf_counter() - first > STARTED_WAIT:
                break
        assert started.is_set(), f"no progress line (exit {proc.poll()}); stderr: {''.join(lines)}"
        time.sleep(1.0)  # inside the solve: the solver iterating
        assert proc.poll() is None, f"the solve ended before the signal; stderr: {''.join(lines)}"
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=30)
        took = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    reader.join(timeout=5)
    stderr = "".join(lines)
    print(f"\nexit {rc} {took:.2f} s after SIGINT; stderr:\n{stderr}")
    assert rc == 130, stderr
    assert took <= EXIT_WITHIN, f"exit took {took:.2f} s"
    assert "interrupted" in stderr
    assert not out.exists(), sorted(p.name for p in out.rglob("*"))


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to the own process is POSIX")
def test_sigint_stops_ipopt_at_its_next_iteration():
    """In-process: a solve that would run for minutes (tolerances IPOPT cannot meet, a
    huge iteration budget) raises ``KeyboardInterrupt`` soon after SIGINT; the handler
    that was there is back, and the next solve is a normal one."""
    from twr_opt import Layout, RobotParams
    from twr_opt.ocp import PathDynamics, VelocityProfileProblem
    from twr_opt.path.geometry import paper_path
    from twr_opt.path.tracking import PathTracking

    dynamics = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), Layout.DRAGGING))
    problem = VelocityProfileProblem(dynamics, "min-torque", intervals=40)
    # Tolerances no iterate meets and no test for tiny steps: ~0.5 ms an iteration for 10^6 of them.
    endless = {"tol": 1e-30, "acceptable_tol": 1e-30, "tiny_step_tol": 0.0, "tiny_step_y_tol": 0.0,
               "max_iter": 10**6, "max_wall_time": 60.0}  # should the stop fail: a failure, not a hang
    before = signal.getsignal(signal.SIGINT)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    clock = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        problem.solve(duration=12.0, ipopt=endless)
    took = time.perf_counter() - clock
    timer.join()
    assert took < 0.5 + EXIT_WITHIN, f"the solve stopped {took:.2f} s after it began"
    assert signal.getsignal(signal.SIGINT) is before
    assert problem.solve(duration=12.0).success

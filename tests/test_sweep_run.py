"""Sweeps that solve: on a LocalCluster, on a scheduler of our own, killed and resumed.

Small on purpose (N = 30, a dozen points or fewer): each test starts a
cluster of its own (a few seconds on two cores) and the machine is shared.
Only loopback addresses are used.

Tolerance of distributed against serial: both sides are IPOPT optima of the
same NLP, reached from different starts (warm from a neighbouring point on
the workers, cold from the paper's profile serially). IPOPT stops at a
scaled KKT error of 1e-9 (``tol``), or 1e-6 when it settles for
"acceptable" (``acceptable_tol``), so the optimal values agree to about that
relative size; measured on this grid: 3e-9 (min-time) and 3e-11 (min-torque).
We allow 1e-6. The peaks are maxima of the primal solution, first order in
its error (measured 7e-8): 1e-5.
"""

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")

from twr_opt.cli import main  # noqa: E402 - after the skip: without Dask there is nothing to test
from twr_opt.sweep import SweepDefinition, parse_vary, read_rows, run_sweep, solve_serial  # noqa: E402
from twr_opt.sweep.worker import clear_cache  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PEAKS = ("peak_M1", "peak_M2", "peak_lam1", "peak_lam2")
OBJECTIVE_RTOL, PEAK_RTOL = 1e-6, 1e-5


def run_cli(argv):
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(argv)
    return code, stdout.getvalue(), stderr.getvalue()


def test_local_cluster_matches_serial(tmp_path):
    definition = SweepDefinition.create("min-torque", [parse_vary("l2=0.02:0.12:3"),
                                                       parse_vary("gamma=0,pi/24")], intervals=30,
                                        mesh="fixed")  # one parametric problem per worker, warm
    lines = []
    outcome = run_sweep(definition, tmp_path / "s", workers=2, report=lines.append, every=0.0)
    clear_cache()
    serial = {r["id"]: r for r in solve_serial(definition, warm=False)}
    clear_cache()
    rows = outcome.rows
    assert outcome.solved == len(rows) == 12 and outcome.counts["succeeded"] == 12
    assert {r["id"] for r in rows} == set(serial)
    for row in rows:
        reference = serial[row["id"]]
        assert row["success"] and reference["success"]
        assert row["duration"] == reference["duration"] > 0  # the paper profile's, on both sides
        np.testing.assert_allclose(row["objective"], reference["objective"], rtol=OBJECTIVE_RTOL)
        np.testing.assert_allclose([row[k] for k in PEAKS], [reference[k] for k in PEAKS], rtol=PEAK_RTOL)
    # Two worker processes, none of them this one; each built a problem once per layout it met,
    # and re-solved it warm for the points after the first.
    workers = {r["worker"] for r in rows}
    assert len(workers) == 2 and not any(w.endswith(f":{os.getpid()}") for w in workers)
    for worker in workers:
        mine = [r for r in rows if r["worker"] == worker]
        built = [r for r in mine if r["build_time"] > 0]
        assert len(built) == len({r["layout"] for r in mine})
        assert sum(r["start"].startswith("warm") for r in mine) == len(mine) - len(built)
    # The CSV holds the same rows, in grid order; the figures are there; progress was shown.
    on_disk = read_rows(tmp_path / "s" / "points.csv")
    assert [r["id"] for r in on_disk] == [r["id"] for r in rows]
    assert [r["index"] for r in on_disk] == list(range(12))
    assert [r["objective"] for r in on_disk] == [r["objective"] for r in rows]
    assert sorted(outcome.figures) == ["layout_difference.png", "objective.png", "peak_torque.png"]
    assert any(line.startswith("12/12 points (0 failed)") and "points/s" in line for line in lines)
    assert json.loads((tmp_path / "s" / "sweep.json").read_text())["state"] == "complete"


def test_one_problem_per_geometry_and_a_refused_geometry_recorded():
    """Serially (``worker.solve_point`` as the workers run it): a track offset the
    path's curvature refuses fails every point of it, with the reason, fast."""
    clear_cache()
    definition = SweepDefinition.create("min-torque", [parse_vary("track_offset=0.27,2.0"),
                                                       parse_vary("gamma=0,0.1")],
                                        layouts=["dragging"], intervals=30, mesh="fixed")
    rows = {(r["track_offset"], r["gamma"]): r for r in solve_serial(definition)}
    clear_cache()
    good = [rows[0.27, 0.0], rows[0.27, 0.1]]
    assert all(r["success"] for r in good)
    assert sum(r["build_time"] > 0 for r in good) == 1 and {r["start"] for r in good} == {"cold", "warm"}
    for gamma in (0.0, 0.1):
        bad = rows[2.0, gamma]
        assert not bad["success"] and bad["status"] == "invalid_geometry"
        assert "the tracked point is too far ahead (d = 2 m)" in bad["message"]
    assert sum(rows[2.0, g]["build_time"] > 0 for g in (0.0, 0.1)) == 1  # tried once


@pytest.fixture
def loopback_cluster(tmp_path):
    """``dask scheduler`` and ``dask worker`` processes on 127.0.0.1, stopped afterwards."""
    scheduler_file = tmp_path / "scheduler.json"
    common = ["--no-dashboard", "--dashboard-address", "127.0.0.1:0"]  # HTTP endpoint: loopback, free port
    procs = []

    def start(args, log):
        procs.append(subprocess.Popen([sys.executable, "-m", "dask", *args], stdout=log,
                                      stderr=subprocess.STDOUT, start_new_session=True))

    log = open(tmp_path / "cluster.log", "w")
    try:
        start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--scheduler-file",
               str(scheduler_file), *common], log)
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() or not scheduler_file.read_text().strip():
            assert time.monotonic() < deadline, "the scheduler did not start"
            assert procs[0].poll() is None, "the scheduler died"
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        start(["worker", "--scheduler-file", str(scheduler_file), "--host", "127.0.0.1",
               "--nworkers", "1", "--nthreads", "1", "--local-directory", str(tmp_path / "w"),
               *common], log)
        yield address
    finally:
        for proc in reversed(procs):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in reversed(procs):
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=5)
        log.close()


def test_sweep_on_an_existing_scheduler_records_a_failed_point(loopback_cluster, tmp_path):
    out = tmp_path / "s"
    code, stdout, stderr = run_cli(["sweep", "--scheduler", loopback_cluster, "--objective", "min-time",
                                    "--layout", "dragging", "--vary", "torque_limit=0.3,2",
                                    "--intervals", "30", "--out", str(out), "--no-figures"])
    assert code == 1, stderr  # written, and the command says a point failed
    assert "1 of 2 point(s) failed or invalid" in stderr.splitlines()[-1]
    assert f"on the Dask scheduler at {loopback_cluster} (1 worker(s))" in stderr
    rows = {r["torque_limit"]: r for r in read_rows(out / "points.csv")}
    assert sorted(rows) == [0.3, 2.0]
    # Below what gravity needs: recorded, with its reason, not dropped.
    weak = rows[0.3]
    assert not weak["success"] and weak["status"] == "infeasible_torque_limit"
    assert "below the" in weak["message"] and "needed to hold the robot at rest" in weak["message"]
    assert np.isnan(weak["objective"])
    strong = rows[2.0]
    assert strong["success"] and strong["valid"] and strong["status"] == "Solved"  # the cone program
    assert strong["T"] == pytest.approx(strong["objective"], rel=1e-12) and strong["T"] > 0
    assert strong["wheel_speed_limit"] == 15.0 and strong["friction"] == 0.8 and strong["lift_off"] == 1.0
    assert max(strong["peak_M1"], strong["peak_M2"]) <= 2.0 + 1e-6
    assert strong["peak_mu1"] <= 0.8 * (1 + 1e-6) and strong["min_N3"] >= 1.0 - 1e-6  # at the nodes
    assert weak["valid"] is False and weak["reasons"].startswith("infeasible_torque_limit: ")
    assert not strong["worker"].endswith(f":{os.getpid()}")
    assert "1/2 solved" in stdout and "failed: 1 x infeasible_torque_limit" in stdout
    manifest = json.loads((out / "sweep.json").read_text())
    assert manifest["counts"] == {"points": 2, "done": 2, "succeeded": 1, "failed": 1,
                                  "invalid": int(not strong["valid"])}


SWEEP = ["sweep", "--objective", "min-torque", "--layout", "dragging", "--vary", "l2=0.0:0.14:8",
         "--vary", "gamma=0,pi/24", "--intervals", "30", "--workers", "1", "--no-figures"]


def sweep_process(out: Path, log) -> subprocess.Popen:
    code = f"import sys; from twr_opt.cli import main; sys.exit(main({SWEEP + ['--out', str(out)]!r}))"
    return subprocess.Popen([sys.executable, "-c", code], stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True, cwd=ROOT)


def test_killed_sweep_resumes_without_redoing_points(tmp_path):
    out = tmp_path / "s"
    csv_path = out / "points.csv"
    with open(tmp_path / "first.log", "w") as log:
        proc = sweep_process(out, log)
        try:
            deadline = time.monotonic() + 90
            while not (csv_path.exists() and len(read_rows(csv_path)) >= 4):
                assert proc.poll() is None, (tmp_path / "first.log").read_text()
                assert time.monotonic() < deadline, "no rows written"
                time.sleep(0.02)
        finally:
            os.killpg(proc.pid, signal.SIGKILL)  # the command and its worker processes
            proc.wait(timeout=10)
    before = {r["id"]: r for r in read_rows(csv_path)}
    assert 4 <= len(before) < 16
    assert json.loads((out / "sweep.json").read_text())["state"] == "running"  # killed: no word

    second = subprocess.run([sys.executable, "-c", f"import sys; from twr_opt.cli import main; "
                             f"sys.exit(main({SWEEP + ['--out', str(out)]!r}))"],
                            capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert second.returncode == 0, second.stderr
    assert f"{len(before)} of 16 points done, {16 - len(before)} to solve" in second.stderr
    after = read_rows(csv_path)
    assert len(after) == 16 and len({r["id"] for r in after}) == 16
    assert [r["index"] for r in after] == list(range(16))
    assert all(r["success"] and r["attempt"] == 1 for r in after)
    by_id = {r["id"]: r for r in after}
    for point_id, row in before.items():  # solved once, by the first run, and kept as it was
        assert by_id[point_id]["finished_at"] == row["finished_at"]
        assert by_id[point_id]["worker"] == row["worker"]
    first_workers = {r["worker"] for r in before.values()}
    assert {r["worker"] for r in after if r["id"] not in before}.isdisjoint(first_workers)
    assert json.loads((out / "sweep.json").read_text())["state"] == "complete"


def test_design_sweep_script_runs_fast(tmp_path):
    result = subprocess.run([sys.executable, str(ROOT / "problems" / "design_sweep.py"), "--fast",
                             "--out", str(tmp_path / "d")], capture_output=True, text=True,
                            timeout=180, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "best l2" in result.stdout
    assert (tmp_path / "d" / "points.csv").exists() and (tmp_path / "d" / "objective.png").exists()


def test_design_sweep_script_reads_like_the_mathematics():
    """STYLE.md #10: the banner sections, in order; no sys.path hacks."""
    text = (ROOT / "problems" / "design_sweep.py").read_text()
    banners = ["parameters", "model", "variables", "objective", "dynamics", "constraints",
               "boundary conditions", "initial guess", "solve", "post-processing"]
    positions = [text.find(f"# {'-' * 66} {b}\n") for b in banners]
    assert -1 not in positions and positions == sorted(positions)
    assert "sys.path" not in text and "import *" not in text


INTERRUPTED = ["sweep", "--objective", "min-time", "--layout", "dragging", "--vary", "l2=0.0:0.14:8",
               "--intervals", "600", "--workers", "1", "--no-figures"]


def test_ctrl_c_leaves_nothing_a_resume_would_trust(tmp_path):
    """SIGINT to the process group (a terminal's Ctrl-C: the command and its worker)
    while points are being solved: exit 130 and one line, no worker's traceback; every row
    on disk is a finished point, whole; the points being solved are not recorded, and the
    resume solves exactly those not on disk, keeping the others as they were."""
    out = tmp_path / "s"
    csv_path = out / "points.csv"
    argv = INTERRUPTED + ["--out", str(out)]
    code = f"import sys; from twr_opt.cli import main; sys.exit(main({argv!r}))"
    with open(tmp_path / "first.log", "w") as log:
        proc = subprocess.Popen([sys.executable, "-c", code], stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True, cwd=ROOT)
        try:
            deadline = time.monotonic() + 120
            while not (csv_path.exists() and len(read_rows(csv_path)) >= 2):
                assert proc.poll() is None, (tmp_path / "first.log").read_text()
                assert time.monotonic() < deadline, "no rows written"
                time.sleep(0.02)
            time.sleep(0.3)  # into the next point's solve
            os.killpg(proc.pid, signal.SIGINT)
            rc = proc.wait(timeout=60)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=10)
    log_text = (tmp_path / "first.log").read_text()
    assert rc == 130, log_text
    assert "twr-opt sweep: interrupted" in log_text
    # the workers ignore the Ctrl-C the terminal sends them too: this process stops them
    assert "Traceback" not in log_text and "KeyboardInterrupt" not in log_text, log_text
    before = {r["id"]: r for r in read_rows(csv_path)}
    assert 2 <= len(before) < 8
    assert all(r["success"] and r["valid"] for r in before.values())
    assert all(r["finished_at"] and r["worker"] for r in before.values())  # whole rows
    manifest = json.loads((out / "sweep.json").read_text())  # it said 'running', 0 done
    assert manifest["state"] == "interrupted" and manifest["counts"]["done"] == len(before)
    second = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                            cwd=ROOT)
    assert second.returncode == 0, second.stderr
    assert f"{len(before)} of 8 points done, {8 - len(before)} to solve" in second.stderr
    after = {r["id"]: r for r in read_rows(csv_path)}
    assert len(after) == 8 and all(r["attempt"] == 1 for r in after.values())
    for point_id, row in before.items():
        assert after[point_id]["finished_at"] == row["finished_at"]

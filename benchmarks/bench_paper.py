"""Benchmark of the paper's case: prints figures, medians of repeats.

1. One inverse-dynamics evaluation over a 4000-sample run of the paper's case
   (``Robot.inverse_dynamics``, one mapped call; target < 5 ms).
2. Samples per second over 10^6 samples, next to a vectorised numpy
   transcription of eq. (19) on the same inputs (target: not slower than numpy).
3. Wall time of the whole ``twr-opt paper`` with its defaults, four cases and
   the figures, as a user runs it (a fresh process; target < 10 s).

The inverse dynamics is timed three ways: CasADi's virtual machine, the
native sample loop (``twr_opt.model.native``, compiled with the shell's C compiler)
and ``Robot.inverse_dynamics`` as users call it (which switches to the native
loop once an evaluator has seen ``MappedEvaluator.NATIVE_AFTER`` samples).

Run: ``python benchmarks/bench_paper.py [--repeats N] [--skip-cli]``.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from twr_opt import Layout, Robot, RobotParams
from twr_opt.model.robot import MappedEvaluator
from twr_opt.path.geometry import paper_path
from twr_opt.path.inverse_kinematics import inverse_kinematics
from twr_opt.path.tracking import PathTracking

GAMMA = math.pi / 24


def median_time(fn, repeats: int) -> float:
    fn()  # warm-up: maps and caches are built here
    times = []
    for _ in range(repeats):
        clock = time.perf_counter()
        fn()
        times.append(time.perf_counter() - clock)
    return statistics.median(times)


def numpy_eq19(p: RobotParams, beta, dbeta, ddbeta, dalpha, ddalpha, gamma):
    """Eq. (19) (dragging, printed form, misprint ``N2 f`` read ``N2 f2``) solved
    for ``M1, M2, lam1, lam2``, vectorised; wheel loads from eq. (18)."""
    m1, m2, m4, r, l1, l2 = p.m1, p.m2, p.m4, p.r, p.l1, p.l2
    h1 = l1 / r
    sb, cb = np.sin(beta), np.cos(beta)
    sg, cg = math.sin(gamma), math.cos(gamma)
    N1 = p.N0 * ((1 - l2 / p.l) * cg - p.hS * sg * (sb / l1 + cb / p.l))
    N2 = p.N0 * ((1 - l2 / p.l) * cg + p.hS * sg * (sb / l1 - cb / p.l))
    mw = (2 * m1 + m4) * r
    db2 = dbeta * dbeta
    dadb = dalpha * dbeta
    lam1 = (m4 * l2 * ddbeta * sb + mw * ddalpha * cb + m4 * l2 * db2 * cb - mw * dadb * sb
            + (m1 + m2 + m4) * p.g * sg)
    lam2 = (-m4 * l2 * ddbeta * cb + mw * ddalpha * sb + m4 * l2 * db2 * sb + mw * dadb * cb)
    inertia = 2 * m1 * l1**2 + m4 * l2**2 + 2 * p.Ix1 + 2 * p.Iz1 * h1**2 + p.Iz4
    diff = (inertia * ddbeta - m4 * l2 * r * dadb + m4 * p.g * l2 * sg * sb) / h1 + N1 * p.f1 - N2 * p.f2
    total = ((2 * m1 + m4 + 2 / r**2 * p.Iz1) * r**2 * ddalpha + m4 * l2 * r * db2
             + (m1 + m2 + m4) * p.g * r * sg * cb + N1 * p.f1 + N2 * p.f2)
    return 0.5 * (total + diff), 0.5 * (total - diff), lam1, lam2


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=51, help="repeats of the fast timings")
    parser.add_argument("--cli-repeats", type=int, default=3, help="runs of twr-opt paper")
    parser.add_argument("--skip-cli", action="store_true")
    args = parser.parse_args()

    # A fresh cache, so that the compile time printed is the cold one.
    cache = tempfile.mkdtemp(prefix="twr_bench_cache_")
    os.environ["TWR_OPT_CACHE_DIR"] = cache
    params = RobotParams.paper()
    robot = Robot(params, Layout.DRAGGING, wheel_loads="paper")  # eq. (19) is on the paper's loads
    tracking = PathTracking(paper_path(), params, Layout.DRAGGING)
    traj, _ = inverse_kinematics(tracking, n=4000)
    r = params.r
    inputs = (traj.beta, traj.dbeta, traj.ddbeta, traj.v_A / r, traj.dv_A / r, GAMMA)
    bound = robot.bound("inverse_dynamics")
    names = bound.name_in()
    vm = MappedEvaluator(bound, native=False)
    clock = time.perf_counter()
    compiled = MappedEvaluator(bound, native=True)
    compiled(names, inputs)
    compile_time = time.perf_counter() - clock
    print(f"native sample loop: {compiled.native_status}; codegen + compile, cold cache: "
          f"{compile_time:.3f} s")

    # ---------------------------------------------------------------- 1. 4000 samples
    t_vm = median_time(lambda: vm(names, inputs), args.repeats)
    t_native = median_time(lambda: compiled(names, inputs), args.repeats)
    # Robot.inverse_dynamics stays on the VM for its first NATIVE_AFTER samples;
    # time it in the steady state after those (the first calls cost t_vm each).
    warm_calls = 0
    while robot._evaluator("inverse_dynamics")._loop is None and warm_calls < 1000:
        robot.inverse_dynamics(*inputs)
        warm_calls += 1
    t_robot = median_time(lambda: robot.inverse_dynamics(*inputs), args.repeats)
    print(f"inverse dynamics, 4000 samples, one mapped call (median of {args.repeats}): "
          f"CasADi VM {t_vm * 1e3:.3f} ms, native loop {t_native * 1e3:.3f} ms, "
          f"Robot.inverse_dynamics as called, after its first {warm_calls} calls on the VM "
          f"{t_robot * 1e3:.3f} ms; target < 5 ms -> "
          f"{'met' if t_robot < 5e-3 else 'MISSED'} ({robot._evaluator('inverse_dynamics').native_status})")
    differences = [float(np.max(np.abs(a - b)))
                   for a, b in zip(vm(names, inputs), compiled(names, inputs), strict=True)]
    print(f"native against VM: largest difference {max(differences):.1e}")

    # ---------------------------------------------------------------- 2. 10^6 samples
    n = 1_000_000
    reps = -(-n // traj.t.size)
    big = [np.tile(a, reps)[:n] for a in inputs[:5]] + [GAMMA]
    ours = robot.inverse_dynamics(*big)
    theirs = numpy_eq19(params, *big)
    worst = max(float(np.max(np.abs(a - b))) for a, b in
                zip((ours.M1, ours.M2, ours.lam1, ours.lam2), theirs, strict=True))
    few = max(5, args.repeats // 5)
    t_ours = median_time(lambda: robot.inverse_dynamics(*big), few)
    t_numpy = median_time(lambda: numpy_eq19(params, *big), few)
    t_vm_big = median_time(lambda: vm(names, big), 3)
    print(f"10^6 samples (median of {few}): Robot.inverse_dynamics {n / t_ours:.3e} samples/s "
          f"({t_ours * 1e3:.1f} ms), numpy eq. (19) {n / t_numpy:.3e} samples/s ({t_numpy * 1e3:.1f} ms), "
          f"ratio {t_numpy / t_ours:.2f} (target >= 1) -> {'met' if t_ours <= t_numpy else 'MISSED'}; "
          f"CasADi VM alone {n / t_vm_big:.3e} samples/s; largest difference to numpy {worst:.2e}")
    shutil.rmtree(cache, ignore_errors=True)

    # ---------------------------------------------------------------- 3. the command
    if not args.skip_cli:
        exe = shutil.which("twr-opt", path=os.path.dirname(sys.executable)) or shutil.which("twr-opt")
        command = [exe] if exe else [sys.executable, "-m", "twr_opt.cli"]
        times = []
        for _ in range(args.cli_repeats):
            with tempfile.TemporaryDirectory() as tmp:
                clock = time.perf_counter()
                subprocess.run([*command, "paper", "--out", os.path.join(tmp, "paper")], check=True,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                times.append(time.perf_counter() - clock)
        wall = statistics.median(times)
        print(f"twr-opt paper (defaults: 4 cases, 2001 samples, round trips, 9 figures): "
              f"{wall:.2f} s wall (median of {args.cli_repeats}; target < 10 s) -> "
              f"{'met' if wall < 10 else 'MISSED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

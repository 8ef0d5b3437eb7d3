"""Benchmark of sweeps: points per second, distributed against serial.

One grid (both layouts x ``l2`` x ``gamma = 0, pi/24``, min-torque by
default) on the fixed mesh (one problem per layout, the design a parameter)
solved three ways:

1. serially in this process, every point cold (from the paper's profile),
   one problem built per layout;
2. serially in this process, warm: each point re-solved from the one before;
3. on the embedded LocalCluster (``--workers``, default 2), warm, as
   ``twr-opt sweep --mesh fixed`` runs it (the command's default refines
   each point, cold).

Printed per way: the wall time and the throughput in points per second,
the points solved and those whose verdict passed (``valid``),
all in (problem builds and, for the cluster, its start-up included), and
without the one-time costs (builds, the warm solver's construction, the
cluster start-up): the median wall and CPU time per point. Then the
ratios: cluster against serial warm (target: close to the number of
workers) and warm against cold per point (target: warm cheaper). The
machine may be shared: the load average after each way is printed, and a
wall time per point well above its CPU time means the workers waited for
a core.

Run: ``python benchmarks/bench_sweep.py [--count K] [--intervals N] [--objective NAME] [--workers W]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time

from twr_opt.sweep import SweepDefinition, parse_vary, run_sweep, solve_serial
from twr_opt.sweep.worker import clear_cache


def serial(definition: SweepDefinition, warm: bool) -> tuple[float, list[dict]]:
    clear_cache()
    clock = time.perf_counter()
    rows = solve_serial(definition, warm=warm)
    elapsed = time.perf_counter() - clock
    clear_cache()
    return elapsed, rows


def steady(rows: list[dict]) -> tuple[float, float]:
    """Median wall and CPU time of a point that built nothing (s)."""
    quiet = [r for r in rows if r["build_time"] == 0]
    return (statistics.median(r["wall_time"] for r in quiet),
            statistics.median(r["cpu_time"] for r in quiet))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=20, help="values of l2 (default 20)")
    parser.add_argument("--intervals", type=int, default=60, help="collocation intervals (default 60)")
    parser.add_argument("--objective", default="min-torque", help="objective (default min-torque)")
    parser.add_argument("--workers", type=int, default=2, help="workers of the cluster (default 2)")
    args = parser.parse_args()

    specs = [parse_vary(f"l2=0.0:0.14:{args.count}"), parse_vary("gamma=0,pi/24")]
    definition = SweepDefinition.create(args.objective, specs, intervals=args.intervals, mesh="fixed")
    n = definition.size
    print(f"{args.objective}, {n} points (2 layouts x {args.count} l2 x 2 gamma), {definition.scheme} N = "
          f"{args.intervals}; {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")

    results = {}
    for name, warm in (("serial, cold", False), ("serial, warm", True)):
        elapsed, rows = serial(definition, warm)
        results[name] = (elapsed, steady(rows), sum(r["success"] for r in rows),
                         sum(r["iterations"] for r in rows), os.getloadavg()[0],
                         sum(r["valid"] for r in rows))
    with tempfile.TemporaryDirectory() as out:
        outcome = run_sweep(definition, os.path.join(out, "s"), workers=args.workers, figures=False,
                            report=lambda _: None)
        rows = outcome.rows
        results[f"cluster, {args.workers} workers"] = (outcome.elapsed, steady(rows),
                                                       sum(r["success"] for r in rows),
                                                       sum(r["iterations"] for r in rows),
                                                       os.getloadavg()[0], sum(r["valid"] for r in rows))
        cluster_busy = outcome.elapsed - outcome.startup

    print(f"{'':<20} {'wall[s]':>8} {'points/s':>9} {'wall/point':>11} {'CPU/point':>10} {'points/s':>9} "
          f"{'solved':>7} {'valid':>6} {'iterations':>10} {'load':>5}")
    print(f"{'':<20} {'(all in)':>8} {'(all in)':>9} {'[ms]':>11} {'[ms]':>10} {'(steady)':>9}")
    for name, (elapsed, (wall, cpu), ok, iterations, load, valid) in results.items():
        workers = args.workers if name.startswith("cluster") else 1
        print(f"{name:<20} {elapsed:>8.2f} {n / elapsed:>9.2f} {wall * 1e3:>11.1f} {cpu * 1e3:>10.1f} "
              f"{workers / wall:>9.2f} {ok:>7d} {valid:>6d} {iterations:>10d} {load:>5.2f}")
    cold, warm = results["serial, cold"], results["serial, warm"]
    cluster = results[f"cluster, {args.workers} workers"]
    print(f"cluster start-up {outcome.startup:.2f} s; throughput after start-up "
          f"{n / cluster_busy:.2f} points/s")
    print(f"cluster / serial warm: all in {warm[0] / cluster[0]:.2f}x, after start-up "
          f"{warm[0] / cluster_busy:.2f}x, steady {args.workers * warm[1][0] / cluster[1][0]:.2f}x "
          f"(target ~{args.workers})")
    print(f"per point on the cluster: CPU {cluster[1][1] / warm[1][1]:.2f} of serial (the worker "
          f"processes' own overhead), wall {cluster[1][0] / cluster[1][1]:.2f} of CPU (above 1: "
          f"waiting for a core)")
    print(f"warm / cold per point (median wall): {warm[1][0] / cold[1][0]:.2f} "
          f"(iterations {warm[3]} / {cold[3]}; target < 1)")
    return 0 if all(r[2] == n for r in results.values()) else 1


if __name__ == "__main__":
    sys.exit(main())

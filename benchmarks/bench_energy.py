"""Min-energy with the example drives: how many solves come back valid, and what the sharpening costs.

The survey: the four drives of examples/drives, both layouts, the paper's
path at gamma = -pi/24, 0 and pi/24, T = 8, 12 and 20 s; min-energy, its
default scheme (hermite-simpson), N = 100, each solved cold. A duration
below the least time must come back unsuccessful and say so. Each case is
solved twice in the same run: by default (the drive model's smoothing
narrowed where it misses the battery energy: ``ocp/drive_smoothing.py``) and with no
sharpening rounds, the smoothing left at ``DRIVE_EPS``.

Prints per case the verdict, the exact model's battery energy, the width the
solve ended with, iterations and wall time; then per variant the counts
(solved, valid, below the least time), the invalid ones' reasons, and the
wall times (median, 90 %, max; downhill apart).

Run: ``python benchmarks/bench_energy.py [--quick]`` (quick: the 12 V 120:1
and 20:1 drives, dragging, T = 12 and 20 s).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from twr_opt import Layout, RobotParams
from twr_opt.drive.params import load_drives
from twr_opt.ocp import PathDynamics, VelocityProfileProblem, drive_smoothing
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

DRIVES = Path(__file__).resolve().parent.parent / "examples" / "drives"
GAMMAS = (-math.pi / 24, 0.0, math.pi / 24)


def cases(quick: bool):
    drives = sorted(DRIVES.glob("*.toml"))
    if quick:
        drives = [d for d in drives if "12v_120" in d.name or "12v_20" in d.name]
    layouts = (Layout.DRAGGING,) if quick else (Layout.DRAGGING, Layout.PROPELLING)
    durations = (12.0, 20.0) if quick else (8.0, 12.0, 20.0)
    return drives, layouts, durations


def spread(values) -> str:
    if not values:
        return "-"
    v = np.asarray(values)
    return f"median {np.median(v):.2f} s, 90 % {np.quantile(v, 0.9):.2f} s, max {v.max():.2f} s"


def solve_case(problem, variant: str, name: str, drive, gamma: float, T: float) -> dict:
    """One solve, printed: its verdict, energy, smoothing width, iterations and wall time."""
    t0 = time.perf_counter()
    r = problem.solve(gamma=gamma, duration=T, drive=drive)
    wall = time.perf_counter() - t0
    short = not r.success and "below the least time" in r.message
    verdict = "valid" if r.valid else "invalid" if r.success else "below least time" if short else "FAILED"
    print(f"{variant:<14} {problem.dynamics.tracking.layout.value:<10} {name:<26} {gamma:>+7.4f} {T:>5.0f} "
          f"{verdict:<17} {r.battery_energy:>8.3f} {r.drive_eps:>8.4g} {r.iterations:>5d} {wall:>7.2f}",
          flush=True)
    why = "; ".join(r.verdict.reasons) if r.success else r.message
    return {"gamma": gamma, "verdict": verdict, "wall": wall, "why": why}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    paths, layouts, durations = cases(args.quick)
    drives = dict(zip(paths, load_drives(paths), strict=True))
    rounds = drive_smoothing.SHARPEN_ROUNDS
    rows = {"default": [], "no sharpening": []}
    print(f"{'variant':<14} {'layout':<10} {'drive':<26} {'gamma':>7} {'T[s]':>5} {'verdict':<17} "
          f"{'E[J]':>8} {'eps[W]':>8} {'iter':>5} {'wall[s]':>7}")
    for layout in layouts:
        dyn = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), layout))
        problem = VelocityProfileProblem(dyn, "min-energy", intervals=100, limits=["drive"])
        for path, drive in drives.items():
            for gamma in GAMMAS:
                for T in durations:
                    for variant, found in rows.items():
                        drive_smoothing.SHARPEN_ROUNDS = rounds if variant == "default" else 0
                        found.append(solve_case(problem, variant, path.stem, drive, gamma, T))
    drive_smoothing.SHARPEN_ROUNDS = rounds
    print()
    for variant, found in rows.items():
        count = {v: sum(r["verdict"] == v for r in found) for v in ("valid", "invalid", "below least time",
                                                                    "FAILED")}
        solved = count["valid"] + count["invalid"]
        print(f"{variant}: {len(found)} cases, {solved} solved, {count['valid']} valid, "
              f"{count['invalid']} invalid, {count['below least time']} below the least time (said), "
              f"{count['FAILED']} failed")
        print(f"   wall: all {spread([r['wall'] for r in found])}; "
              f"downhill {spread([r['wall'] for r in found if r['gamma'] < 0])}; "
              f"total {sum(r['wall'] for r in found):.1f} s")
        reasons = [r["why"][:140] for r in found if r["verdict"] in ("invalid", "FAILED")]
        for why in sorted(set(reasons)):
            print(f"   {reasons.count(why)} x {why}")
    failed = sum(r["verdict"] == "FAILED" for r in rows["default"])
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

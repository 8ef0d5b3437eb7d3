"""Design sweep: where should the centre of mass sit, and does the layout matter?

For both layouts, the minimum-torque velocity profile along the paper's path
(Noga §6: a tangent line, one period of ``A0 sin(2 pi x / L)``, a line) is
solved over a grid of the chassis centre-of-mass position ``l2`` (A to S)
and the inclination ``gamma`` (level and the paper's pi/24), with the
duration fixed to the paper profile's. The grid runs on Dask (an embedded
cluster, one worker per core); the script then reports, per layout and
inclination, the ``l2`` that needs the least torque effort and what the
paper's ``l2 = 0.07 m`` costs against it.

Run: ``python problems/design_sweep.py [--fast] [--out DIR] [--workers N]``
(``--fast``: a 3-value grid at N = 30, as the test suite runs it). The same
sweep from the command line::

    twr-opt sweep --objective min-torque --layout both \\
                  --vary l2=0.0:0.14:15 --vary gamma=0,pi/24 --out results/design_sweep
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from twr_opt.model.layout import Layout
from twr_opt.model.params import RobotParams
from twr_opt.sweep import SweepDefinition, parse_vary, run_sweep


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="a small grid at N = 30 (for the tests)")
    parser.add_argument("--out", default="results/design_sweep", help="output directory")
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default one per core)")
    args = parser.parse_args(argv)

    # ------------------------------------------------------------------ parameters
    params = RobotParams.paper()  # the paper's table; N0 as printed (43.35 N)
    l2_values = "l2=0.0:0.14:3" if args.fast else "l2=0.0:0.14:15"  # m, S from the axle to 0.14 m
    gammas = "gamma=0,pi/24"  # rad: level, and the paper's slope
    intervals = 30 if args.fast else 100  # collocation intervals N (the default scheme)

    # ------------------------------------------------------------------ model
    # Both layouts on the paper's path, the tracked point H at d = l5 = 0.27 m ahead of A
    # (docs/conventions.md): beta(p) is fixed by the geometry, the torques are
    # M = a(p) ddp + b(p) dp^2 + c(p) with the design as a parameter of the NLP; the wheel
    # loads from the robot's dynamics (the sweep's default, wheel_loads="dynamic").
    layouts = tuple(Layout)

    # ------------------------------------------------------------------ variables
    # Per point (twr_opt.ocp.VelocityProfileProblem): states (p, dp/dt, beta), control
    # d2p/dt2, and the interval durations on a fixed grid of p.

    # ------------------------------------------------------------------ objective
    # min int (M1^2 + M2^2) dt at the fixed duration T of the paper's profile
    # (take-off, 0.3 m/s, braking): the default when no duration is given.
    objective = "min-torque"

    # ------------------------------------------------------------------ dynamics
    # dbeta/dt = dp/dt * dbeta_dp(p, beta), the tracking law, collocated with the rest.

    # ------------------------------------------------------------------ constraints
    # None beyond the dynamics for min-torque (no torque or wheel-speed limit given);
    # never backwards (dp/dt >= 0).

    # ------------------------------------------------------------------ boundary conditions
    # At rest at both ends, aligned with the path at the start, H at the end of the path.

    # ------------------------------------------------------------------ initial guess
    # The first point of each worker starts from the paper's profile; every later one warm,
    # from the neighbouring point the same worker solved before.
    definition = SweepDefinition.create(objective, [parse_vary(l2_values), parse_vary(gammas)],
                                        layouts=layouts, params=params, intervals=intervals)

    # ------------------------------------------------------------------ solve
    workers = args.workers if args.workers is not None else (2 if args.fast else None)
    outcome = run_sweep(definition, args.out, workers=workers)

    # ------------------------------------------------------------------ post-processing
    # Only valid points compete for the best: solved, and their verdict passed (no wheel
    # lifts off or slips, the limits hold between the nodes; points.csv says why not).
    rows = outcome.rows
    failed = [r for r in rows if not r["success"]]
    invalid = [r for r in rows if r["success"] and not r["valid"]]
    l2_grid = np.asarray(definition.specs[0].values)
    paper_l2 = l2_grid[np.argmin(np.abs(l2_grid - params.l2))]
    print(f"{'layout':<11} {'gamma[rad]':>10} {'best l2[m]':>10} {'effort':>10} {'|M|max':>8} "
          f"{'effort at l2=' + format(paper_l2, '.3g'):>16}")
    for layout in layouts:
        for gamma in definition.specs[1].values:
            mine = [r for r in rows if r["layout"] == layout.value and r["gamma"] == gamma and r["valid"]]
            if not mine:
                print(f"{layout.value:<11} {gamma:>10.4f} {'(no valid solution)':>10}")
                continue
            best = min(mine, key=lambda r: r["objective"])
            at_paper = [r["objective"] for r in mine if r["l2"] == paper_l2]
            paper_text = f"{at_paper[0]:.4g}" if at_paper else "-"
            print(f"{layout.value:<11} {gamma:>10.4f} {best['l2']:>10.3f} {best['objective']:>10.4g} "
                  f"{max(best['peak_M1'], best['peak_M2']):>8.3f} {paper_text:>16}")
    rate = f", {outcome.rate:.3g} points/s" if outcome.solved else ""
    print(f"best l2 per layout and inclination above; {len(rows)} points, {len(failed)} failed, "
          f"{len(invalid)} invalid{rate}; results in {outcome.out_dir}/")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

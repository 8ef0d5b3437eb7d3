"""The paper's case (Noga §6) as a script: inverse kinematics and dynamics along the sine path.

The tracked point H (a distance d = l5 ahead of the axle) follows a tangent
line, one period of y = A0 sin(2 pi x / L) and another line; the axle
midpoint A takes off, moves at 0.3 m/s and brakes so that H stops at the end
of the path. The motion is prescribed, so there is nothing to optimise: the
"variables" are the time histories the inverse kinematics produces, and the
driving torques and Lagrange multipliers follow from the inverse dynamics
(eqs. 19/25) for gamma = pi/24 and 0, checked by a forward-dynamics round trip.

    python problems/paper_case.py [--fast] [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace

import numpy as np

from twr_opt import Layout, RobotParams
from twr_opt.model.robot import Robot
from twr_opt.output.paper_files import write_results
from twr_opt.paper.case import CaseResult, PaperResults, PaperSettings, case_verdict, check_propelling_claim
from twr_opt.paper.claims import crest_changes, straight_line_rates
from twr_opt.paper.round_trip import RoundTrip
from twr_opt.path.inverse_kinematics import inverse_kinematics
from twr_opt.path.tracking import PathTracking


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="501 samples, no round trip (for the tests)")
    parser.add_argument("--out", metavar="DIR", help="also write the CSV, summary.json and figures here")
    args = parser.parse_args(argv)
    clock = time.perf_counter()

    # ------------------------------------------------------------------ parameters
    params = RobotParams.paper()  # the paper's table; N0 = 43.35 N as printed, g = 9.81
    settings = PaperSettings(samples=501 if args.fast else 2001)  # A0 = 1 m, L = 2.45 m, 0.5 m lines
    gammas = (math.pi / 24, 0.0)  # rad: the paper's two inclinations
    path = settings.path()

    # ------------------------------------------------------------------ model
    # Per layout: the robot (energy, constraints, AD-derived equations of motion)
    # and the tracking geometry, H = A + d e(beta) on the path P(p).
    # The paper's wheel loads, eqs. (18)/(24), as it prints them (twr-opt paper --wheel-loads dynamic
    # takes them from the dynamics).
    robots = {layout: Robot(params, layout, wheel_loads="paper") for layout in Layout}
    trackings = {layout: PathTracking(path, params, layout, settings.track_offset) for layout in Layout}

    # ------------------------------------------------------------------ variables
    # Time histories on a uniform grid: p, x_A, y_A, beta, psi, alpha1..3 and their
    # rates (Trajectory); the torques M1, M2 and multipliers lam1, lam2 (InverseDynamics).

    # ------------------------------------------------------------------ objective
    # None: the motion is the paper's, prescribed (twr_opt.ocp optimises it; twr-opt compare).

    # ------------------------------------------------------------------ dynamics
    # Kinematics (eqs. 1-10): integrated in time from the phase profile v_A(t).
    motions = {layout: inverse_kinematics(trackings[layout], settings.speed, settings.take_off,
                                          settings.braking, n=settings.samples) for layout in Layout}

    # ------------------------------------------------------------------ constraints
    # Rolling without slipping (eq. 14) holds by construction of the kinematics;
    # H on the path is checked after the round trip below.

    # ------------------------------------------------------------------ boundary conditions
    # At rest at both ends; beta(0) = path heading, psi(0) = 0 (docs/conventions.md).
    for layout, (trajectory, _) in motions.items():
        at_rest = trajectory.v_A[0] == 0.0 and abs(trajectory.v_A[-1]) < 1e-12
        aligned = abs(trajectory.beta[0] - trackings[layout].initial_heading) < 1e-15
        if not (at_rest and aligned):
            raise RuntimeError(f"{layout.value}: the motion does not start and end at rest, aligned")

    # ------------------------------------------------------------------ initial guess
    # None needed: the inverse problem is solved directly, not iterated.

    # ------------------------------------------------------------------ solve
    cases = []
    for layout in Layout:
        trajectory, profile = motions[layout]
        checker = None if args.fast else RoundTrip(trackings[layout], profile, trajectory.t,
                                                  settings.round_trip_tol)
        for gamma in gammas:
            # Formative wheel (eq. 6): dalpha = v_A / r; one mapped call over the grid.
            dynamics = robots[layout].inverse_dynamics(trajectory.beta, trajectory.dbeta, trajectory.ddbeta,
                                                       trajectory.v_A / params.r, trajectory.dv_A / params.r,
                                                       gamma)
            check = None if checker is None else checker.run(gamma, trajectory.p)
            case = CaseResult(layout, gamma, trajectory, dynamics, profile, path, trackings[layout].d, check)
            # The verdict: no wheel or caster lifts off, each wheel's friction within 1.0, the round trip.
            cases.append(replace(case, verdict=case_verdict(case)))

    # ------------------------------------------------------------------ post-processing
    print(f"{'layout':<11} {'gamma[deg]':>10} {'T[s]':>7} {'|M1|max':>8} {'|M2|max':>8} {'|lam1|max':>9} "
          f"{'|lam2|max':>9} {'energy[J]':>9} {'round trip[m]':>13}")
    for c in cases:
        pk = c.peaks
        rt = "-" if c.round_trip_error is None else f"{c.round_trip_error:.2e}"
        print(f"{c.layout.value:<11} {math.degrees(c.gamma):>10.4g} {c.duration:>7.3f} {pk['M1']:>8.4f} "
              f"{pk['M2']:>8.4f} {pk['lam1']:>9.4f} {pk['lam2']:>9.4f} {c.energy:>9.3f} {rt:>13}")
    print()
    for c in cases[::2]:  # the kinematic claims: one case per layout
        for line in straight_line_rates(c):
            print(f"{c.layout.value}, {line.segment}: max |dbeta| = {line.max_dbeta:.3g} rad/s, "
                  f"max |dpsi| = {line.max_dpsi:.3g} rad/s ({'zero' if line.holds else 'not zero'})")
        ratio = np.mean([x.concentration for x in crest_changes(c)])
        print(f"{c.layout.value}: the rates change {ratio:.2f} times faster near the crests than on average")
    print(check_propelling_claim(cases).line())
    invalid = [f"{c.layout.value}, gamma = {c.gamma:.4g}: {'; '.join(c.verdict.reasons)}" for c in cases
               if not c.valid]
    print("every case valid" if not invalid else "INVALID: " + " | ".join(invalid))
    if args.out:
        results = PaperResults(params, settings, path, cases[0].track_offset, tuple(cases))
        written = write_results(results, args.out)
        print(f"wrote {len(written)} files to {args.out}/", file=sys.stderr)
    print(f"done in {time.perf_counter() - clock:.2f} s", file=sys.stderr)
    return 1 if invalid else 0


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark of the optimal velocity profiles: prints its figures, medians of repeats.

1. *Paper min-torque*, N = 200 (paper path and parameters, d = l5,
   T = 20 s, gamma = pi/24), each layout, the default scheme (trapezoidal)
   and radau-3 beside it: build time, cold solve (from the paper's profile),
   warm re-solve after a small change of gamma or of T, IPOPT iterations.
   Targets: cold < 100 ms, warm < 25 ms, < 100 iterations.
2. Robustness: 72 instances (both layouts, gamma in {0, pi/24, pi/12},
   T in {12, 20, 30} s, amplitude in {0.5, 1.0} m, d in {l3, l5}), each
   solved cold (``--scheme``, default trapezoidal): success count, iteration
   and time distributions, and how far the solution grid strays outside the
   path's p range.
3. *Paper min-time* (2 N m, 15 rad/s) against TOPP-RA in the same run, each
   layout and gamma in {pi/24, 0}: optimal T of both and their ratio,
   solve times of both and their ratio (TOPP-RA on as many grid points as
   the scheme imposes the limits at: N + 1 for trapezoidal, 3 N + 1 for
   radau-3; its set-up, three inverse-dynamics calls per grid point from
   Python, reported apart).

4. *Min-time solvers beside TOPP-RA*, in one run (paper's slope, each
   layout, N = 200 and 400): TOPP-RA's solve on N + 1 points, the conic
   min-time (``ocp/conic_min_time.py``: the least time alone, ``smoothing=0``,
   and the default, one program of least time plus a small weight on the
   effort), IPOPT trapezoidal and radau-3 (cold), each as a ratio to
   TOPP-RA's solve. Targets for the conic default: 3x at N = 200, 4x at N = 400.
5. *Ratios*: min-torque warm re-solve / cold solve (target <= 0.4) at
   N = 100, 200 and 400, beside IPOPT's own warm re-solve; the whole ``solve()`` call (the result, its dense
   check and verdict) / the solver's call (target <= 1.2), for the NLP
   min-torque (cold and warm), the NLP min-time and the conic min-time, and
   the same with the result's histories read once (they are computed at first use).
6. *Warm sweeps*: min-torque over 20 steps of gamma, and over 15 steps of
   the torque limit (from the free optimum's peak to 0.7 of it), each step
   re-solved warm from the one before, beside cold solves: how many Newton's
   method took (``ocp/warm_newton.py``), the objectives' gap, the times.

The machine's other load makes single timings noisy: every time printed is
a median over ``--repeats`` runs (builds: over ``--build-repeats``).

Run: ``python benchmarks/bench_ocp.py [--repeats N] [--intervals N] [--scheme NAME]
[--skip-robustness] [--skip-toppra] [--skip-solvers] [--only-solvers]`` (parts 4-6: the solvers).
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import time

import numpy as np

from twr_opt import Layout, RobotParams
from twr_opt.ocp import DEFAULT_SCHEME, PathDynamics, Scheme, VelocityProfileProblem
from twr_opt.ocp.warm_newton import NEWTON_STATUS
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking

GAMMA = math.pi / 24
T = 20.0
TORQUE, WHEEL_SPEED = 2.0, 15.0


def median(values) -> float:
    return float(statistics.median(values))


def distribution(values, unit: str = "", scale: float = 1.0, fmt: str = ".0f") -> str:
    v = np.asarray(values, dtype=float) * scale
    if v.size == 0:
        return "-"
    q = np.percentile(v, [0, 50, 90, 100])
    return (f"min {q[0]:{fmt}}{unit}, median {q[1]:{fmt}}{unit}, 90 % {q[2]:{fmt}}{unit}, "
            f"max {q[3]:{fmt}}{unit}")


def limit_points(scheme: str, intervals: int) -> int:
    """How many points a scheme imposes the limits at (evaluation points and the nodes they miss)."""
    sch = Scheme.parse(scheme)
    per_interval = {"trapezoidal": 1, "hermite-simpson": 2, "radau": sch.degree,
                    "legendre": sch.degree + 1}[sch.family]
    return per_interval * intervals + 1


def min_torque(params: RobotParams, intervals: int, repeats: int, build_repeats: int) -> None:
    print(f"1. paper min-torque, N = {intervals}, T = {T:g} s, gamma = pi/24 "
          f"(medians of {repeats}; builds of {build_repeats})")
    print(f"   {'layout':<11} {'scheme':<12} {'build[s]':>8} {'cold[ms]':>9} {'iter':>5} "
          f"{'warm dgamma[ms]':>15} {'iter':>5} {'warm dT[ms]':>11} {'iter':>5} {'objective':>11} "
          f"{'cold call[ms]':>13}")
    for layout, scheme in itertools.product(Layout, dict.fromkeys((DEFAULT_SCHEME, "radau-3"))):
        dyn = PathDynamics(PathTracking(paper_path(), params, layout))
        builds = []
        for _ in range(build_repeats):
            problem = VelocityProfileProblem(dyn, "min-torque", scheme=scheme, intervals=intervals)
            builds.append(problem.build_time)
        cold, walls = [], []
        for _ in range(repeats):
            clock = time.perf_counter()
            cold.append(problem.solve(gamma=GAMMA, duration=T))
            walls.append(time.perf_counter() - clock)
        assert all(r.success for r in cold), [r.message for r in cold if not r.success]
        # Warm: alternate between two nearby values, so that every solve has work to do.
        warm_gamma, warm_T = [], []
        problem.solve(gamma=GAMMA, duration=T)
        for k in range(repeats):
            warm_gamma.append(problem.solve(gamma=GAMMA + (0.01 if k % 2 == 0 else 0.0), duration=T,
                                            warm=True))
        problem.solve(gamma=GAMMA, duration=T)
        for k in range(repeats):
            warm_T.append(problem.solve(gamma=GAMMA, duration=T + (0.5 if k % 2 == 0 else 0.0), warm=True))
        assert all(r.success for r in warm_gamma + warm_T)
        ms = {k: median(r.solve_time for r in v) * 1e3 for k, v in
              (("cold", cold), ("gamma", warm_gamma), ("T", warm_T))}
        it = {k: median(r.iterations for r in v) for k, v in
              (("cold", cold), ("gamma", warm_gamma), ("T", warm_T))}
        print(f"   {layout.value:<11} {scheme:<12} {median(builds):>8.2f} {ms['cold']:>9.0f} "
              f"{it['cold']:>5.0f} {ms['gamma']:>15.1f} {it['gamma']:>5.0f} {ms['T']:>11.1f} {it['T']:>5.0f} "
              f"{cold[0].objective:>11.6f} {median(walls) * 1e3:>13.0f}")
    print(f"   targets ({DEFAULT_SCHEME}, the default): cold < 100 ms, warm < 25 ms, < 100 iterations "
          "(dgamma: pi/24 <-> pi/24 + 0.01 rad; dT: 20 <-> 20.5 s)")
    print("   cold/warm: the solver's call (OptimalProfile.solve_time: IPOPT, a warm one Newton's first); "
          "cold call: the whole solve() a user waits for, histories and dense check included")


def robustness(params: RobotParams, intervals: int, scheme: str) -> None:
    print(f"2. robustness: min-torque, {scheme}, N = {intervals}, "
          "each instance cold from the paper's profile")
    records, failures = [], []
    clock = time.perf_counter()
    for layout, amplitude, (d_name, d) in itertools.product(
            Layout, (0.5, 1.0), (("l3", params.l3), ("l5", params.l5))):
        dyn = PathDynamics(PathTracking(paper_path(amplitude=amplitude), params, layout, d))
        problem = VelocityProfileProblem(dyn, "min-torque", scheme=scheme, intervals=intervals)
        for gamma, duration in itertools.product((0.0, math.pi / 24, math.pi / 12), (12.0, 20.0, 30.0)):
            r = problem.solve(gamma=gamma, duration=duration)
            name = f"{layout.value} A0={amplitude:g} d={d_name} gamma={gamma:.4f} T={duration:g}"
            if not r.success:
                failures.append(f"{name}: {r.status}: {r.message}")
                continue
            p = r.histories["p"]
            records.append({"iterations": r.iterations, "time": r.solve_time,
                            "outside": max(0.0, -float(np.min(p)), float(np.max(p)) - dyn.p_end)})
    total = len(records) + len(failures)
    print(f"   converged: {len(records)} of {total} "
          f"({time.perf_counter() - clock:.0f} s in all, builds included)")
    print(f"   iterations: {distribution([r['iterations'] for r in records])}")
    print(f"   solve time: {distribution([r['time'] for r in records], ' ms', 1e3)}")
    print(f"   solution grid outside [0, p_end]: at most {max(r['outside'] for r in records):.1e} m"
          if records else "")
    for f in failures:
        print(f"   FAILED {f}")


def min_time_vs_toppra(params: RobotParams, intervals: int, repeats: int, scheme: str) -> None:
    from twr_opt.ocp.topp_reference import topp_min_time

    grid = limit_points(scheme, intervals)
    print(f"3. paper min-time ({TORQUE:g} N m, {WHEEL_SPEED:g} rad/s): {scheme}, N = {intervals}, against "
          f"TOPP-RA on {grid} grid points (medians of {repeats})")
    print(f"   {'layout':<11} {'gamma':>7} {'T ours[s]':>9} {'T topp[s]':>9} {'T ratio':>8} "
          f"{'cold[ms]':>8} {'warm[ms]':>8} {'topp solve[ms]':>14} {'topp total[ms]':>14} "
          f"{'time ratio':>10} {'T fine topp':>11}")
    for layout in Layout:
        dyn = PathDynamics(PathTracking(paper_path(), params, layout))
        problem = VelocityProfileProblem(dyn, "min-time", scheme=scheme, intervals=intervals)
        for gamma in (GAMMA, 0.0):
            limits = {"gamma": gamma, "torque_limit": TORQUE, "wheel_speed_limit": WHEEL_SPEED}
            cold = [problem.solve(**limits) for _ in range(repeats)]
            assert all(r.success for r in cold)
            warm = [problem.solve(**(limits | {"gamma": gamma + (0.01 if k % 2 == 0 else 0.0)}), warm=True)
                    for k in range(repeats)]
            topp = [topp_min_time(dyn, gamma, TORQUE, WHEEL_SPEED, gridpoints=grid) for _ in range(repeats)]
            assert all(t.success for t in topp)
            fine = topp_min_time(dyn, gamma, TORQUE, WHEEL_SPEED, gridpoints=8 * grid)
            ours_ms = median(r.solve_time for r in cold) * 1e3
            topp_ms = median(t.solve_time for t in topp) * 1e3
            total_ms = median(t.total_time for t in topp) * 1e3
            print(f"   {layout.value:<11} {gamma:>7.4f} {cold[0].duration:>9.5f} {topp[0].duration:>9.5f} "
                  f"{cold[0].duration / topp[0].duration:>8.5f} {ours_ms:>8.0f} "
                  f"{median(r.solve_time for r in warm) * 1e3:>8.1f} {topp_ms:>14.1f} {total_ms:>14.1f} "
                  f"{ours_ms / total_ms:>10.2f} {fine.duration:>11.5f}")
    print(f"   time ratio: our cold solve / TOPP-RA set-up + solve; "
          f"T fine topp: TOPP-RA on {8 * grid} points")


def _timed(call, repeats: int, histories: bool = False) -> tuple[list, ...]:
    """``repeats`` results of ``call()`` and the wall time of each (s); with ``histories``
    also the time of ``call()`` followed by the first read of the result's histories
    (computed at first use: what writing the CSV adds)."""
    results, walls, with_histories = [], [], []
    for _ in range(repeats):
        clock = time.perf_counter()
        results.append(call())
        walls.append(time.perf_counter() - clock)
        if histories:
            _ = results[-1].histories["M1"]
            with_histories.append(time.perf_counter() - clock)
    return (results, walls, with_histories) if histories else (results, walls)


def min_time_solvers(params: RobotParams, repeats: int) -> None:
    from twr_opt.ocp.conic_min_time import DEFAULT_SMOOTHING, ConicMinTime
    from twr_opt.ocp.topp_reference import topp_min_time

    print(f"4. min-time solvers beside TOPP-RA in the same run, gamma = pi/24 ({TORQUE:g} N m, "
          f"{WHEEL_SPEED:g} rad/s; medians of {repeats}; solve times, ratio to TOPP-RA's solve)")
    print(f"   {'layout':<11} {'N':>4} {'topp[ms]':>8} {'conic T*[ms]':>12} {'ratio':>6} "
          f"{'conic[ms]':>9} {'ratio':>6} {'ipopt trap[ms]':>14} {'ratio':>6} {'radau-3[ms]':>11} "
          f"{'ratio':>6} {'T* conic/ipopt - 1':>18}")
    limits = {"gamma": GAMMA, "torque_limit": TORQUE, "wheel_speed_limit": WHEEL_SPEED}
    for layout in Layout:
        dyn = PathDynamics(PathTracking(paper_path(), params, layout))
        for N in (200, 400):
            conic = ConicMinTime(dyn, intervals=N)
            trap = VelocityProfileProblem(dyn, "min-time", scheme="trapezoidal", intervals=N)
            radau = VelocityProfileProblem(dyn, "min-time", scheme="radau-3", intervals=N)
            topp = [topp_min_time(dyn, GAMMA, TORQUE, WHEEL_SPEED, gridpoints=N + 1) for _ in range(repeats)]
            raw = [conic.solve(**limits, smoothing=0) for _ in range(repeats)]
            smooth = [conic.solve(**limits) for _ in range(repeats)]
            ipopt = [trap.solve(**limits) for _ in range(repeats)]
            rad = [radau.solve(**limits) for _ in range(max(1, repeats // 2))]
            assert all(r.success for r in raw + smooth + ipopt + rad)
            ms = {k: median(r.solve_time for r in v) * 1e3 for k, v in
                  (("topp", topp), ("raw", raw), ("smooth", smooth), ("ipopt", ipopt), ("radau", rad))}
            print(f"   {layout.value:<11} {N:>4} {ms['topp']:>8.1f} {ms['raw']:>12.1f} "
                  f"{ms['raw'] / ms['topp']:>6.2f} {ms['smooth']:>9.1f} {ms['smooth'] / ms['topp']:>6.2f} "
                  f"{ms['ipopt']:>14.1f} "
                  f"{ms['ipopt'] / ms['topp']:>6.2f} {ms['radau']:>11.0f} {ms['radau'] / ms['topp']:>6.1f} "
                  f"{raw[0].duration / ipopt[0].duration - 1:>18.1e}")
    print("   conic T*: the least time alone (smoothing=0); conic: the default (least T + "
          f"{DEFAULT_SMOOTHING:g}-weighted effort, one program); targets for the default: ratio <= 3 "
          "at N = 200, <= 4 at N = 400")


def _alternating_warm(problem: VelocityProfileProblem):
    """A warm re-solve after a change of gamma by 0.01 rad, back and forth."""
    flip = itertools.count()
    return lambda: problem.solve(gamma=GAMMA + (0.01 if next(flip) % 2 == 0 else 0.0), duration=T, warm=True)


def _cold_and_warm(problem: VelocityProfileProblem, repeats: int) -> tuple[list, list, list]:
    """Triples: a cold solve at gamma, then a warm re-solve from it at gamma + 0.01 rad (by
    Newton's method on the last active set, ``ocp/warm_newton.py``, where it applies), and
    IPOPT's own warm re-solve from the same optimum (options of the caller's own keep Newton
    out). In turn, so that the machine's changing load falls alike on all (their ratios are
    the figures)."""
    cold, warm, ipopt = [], [], []
    for _ in range(repeats):
        cold.append(problem.solve(gamma=GAMMA, duration=T))
        warm.append(problem.solve(gamma=GAMMA + 0.01, duration=T, warm=True))
        problem.solve(gamma=GAMMA, duration=T)
        ipopt.append(problem.solve(gamma=GAMMA + 0.01, duration=T, warm=True, ipopt={"tol": 1e-9}))
    return cold, warm, ipopt


def ratios(params: RobotParams, intervals: int, repeats: int) -> None:
    from twr_opt.ocp.conic_min_time import ConicMinTime
    print(f"5. ratios, dragging, gamma = pi/24 (medians of {repeats})")
    dyn = PathDynamics(PathTracking(paper_path(), params, Layout.DRAGGING))
    for N in sorted({100, intervals, 400}):
        cold, warm, ipopt = _cold_and_warm(VelocityProfileProblem(dyn, "min-torque", intervals=N), repeats)
        cold_ms, warm_ms, ipopt_ms = (median(r.solve_time for r in v) * 1e3 for v in (cold, warm, ipopt))
        steps = median(r.iterations for r in warm)
        pairs = median(w.solve_time / c.solve_time for w, c in zip(warm, cold, strict=True))
        by_newton = sum(r.status == NEWTON_STATUS for r in warm)
        iterations = [median(r.iterations for r in v) for v in (ipopt, cold)]
        gap = max(abs(w.objective - i.objective) / i.objective for w, i in zip(warm, ipopt, strict=True))
        print(f"   N = {N}: min-torque warm re-solve / cold: {warm_ms:.1f} / {cold_ms:.1f} ms = "
              f"{warm_ms / cold_ms:.2f}, median of the pairs' ratios {pairs:.2f} (target <= 0.4); "
              f"{by_newton}/{len(warm)} by Newton, {steps:.0f} steps; IPOPT's own warm re-solve "
              f"{ipopt_ms:.1f} ms = {ipopt_ms / cold_ms:.2f} of cold "
              f"({iterations[0]:.0f}/{iterations[1]:.0f} iterations); objectives apart by {gap:.1e} at most")
    print(f"   N = {intervals}: the whole solve() (result, dense check and verdict) / the solver's call "
          "(target <= 1.2); and with the histories read after each call (in a loop of their own)")
    problem = VelocityProfileProblem(dyn, "min-torque", intervals=intervals)
    limits = {"gamma": GAMMA, "torque_limit": TORQUE, "wheel_speed_limit": WHEEL_SPEED}
    nlp_time = VelocityProfileProblem(dyn, "min-time", intervals=intervals)
    conic = ConicMinTime(dyn, intervals=intervals)
    problem.solve(gamma=GAMMA, duration=T)
    cases = (("NLP min-torque, cold", lambda: problem.solve(gamma=GAMMA, duration=T)),
             ("NLP min-torque, warm", _alternating_warm(problem)),
             ("NLP min-time, cold", lambda: nlp_time.solve(**limits)),
             ("conic min-time", lambda: conic.solve(**limits)))
    for name, call in cases:
        call()  # a case's first call builds what it keeps (the paper's guess, the solver): untimed
        # solve() alone, call after call; then each call with its histories read (the CSV's
        # cost), in a loop of its own: that read also leaves the caches colder for the next
        # solve, whose own ratio it would raise (by 0.01-0.05 on this machine). A case of a few
        # milliseconds a call runs for a quarter of a second at least: its median of 9 moved by
        # 0.04 from run to run on this shared machine.
        clock = time.perf_counter()
        call()
        count = max(repeats, min(100, int(0.25 / (time.perf_counter() - clock))))
        results, walls = _timed(call, count)
        solver, wall = (median(v) * 1e3 for v in ([r.solve_time for r in results], walls))
        each = median(w / r.solve_time for w, r in zip(walls, results, strict=True))
        results, _, with_histories = _timed(call, count, histories=True)
        full = median(with_histories) * 1e3 / (median(r.solve_time for r in results) * 1e3)
        print(f"   {name:<22} solver {solver:>7.1f} ms, solve() {wall:>7.1f} ms: ratio {wall / solver:.2f} "
              f"(median of the calls' {each:.2f}, {count} calls); with histories read after each call: "
              f"{full:.2f}")


def _sweep_line(label: str, pairs: list) -> None:
    # A step with no motion (a limit below the torque that holds the robot) is refused alike.
    assert all(w.success == c.success for w, c in pairs), [(w.status, c.status) for w, c in pairs]
    refused = sum(not c.success for _, c in pairs)
    pairs = [(w, c) for w, c in pairs if c.success]
    valid = [sum(r.valid for r in v) for v in zip(*pairs, strict=True)]
    gaps = [(w.objective - c.objective) / c.objective for w, c in pairs]
    by_newton = sum(w.status == NEWTON_STATUS for w, _ in pairs)
    print(f"   {label}: {by_newton}/{len(pairs)} by Newton; warm - cold objective (relative) from "
          f"{min(gaps):.1e} to {max(gaps):.1e}; warm {median(w.solve_time for w, _ in pairs) * 1e3:.1f} ms, "
          f"cold {median(c.solve_time for _, c in pairs) * 1e3:.1f} ms (medians); valid {valid[0]} warm, "
          f"{valid[1]} cold" + (f"; {refused} refused, warm and cold" if refused else ""))


def warm_sweep(params: RobotParams) -> None:
    """Sweeps whose every step is re-solved warm from the one before, beside cold solves: of the
    slope, and of the torque limit (a motor's sizing: the limit starts to bind and tightens)."""
    slopes = np.linspace(0.0, 0.25, 21)
    print(f"6. warm sweeps: min-torque, T = {T:g} s, each step warm from the one before, against a cold "
          f"solve of the same values; gamma from 0 to 0.25 rad in {slopes.size - 1} steps")
    for layout, (scheme, N) in itertools.product(Layout, (("trapezoidal", 100), ("hermite-simpson", 60),
                                                         ("radau-3", 50))):
        dyn = PathDynamics(PathTracking(paper_path(), params, layout))
        warm_problem = VelocityProfileProblem(dyn, "min-torque", scheme=scheme, intervals=N)
        cold_problem = VelocityProfileProblem(dyn, "min-torque", scheme=scheme, intervals=N)
        _sweep_line(f"{layout.value:<11} {scheme:<16} N = {N:>3}",
                    [(warm_problem.solve(gamma=g, duration=T, warm=k > 0),
                      cold_problem.solve(gamma=g, duration=T)) for k, g in enumerate(slopes)][1:])
    shares = np.linspace(1.0, 0.7, 16)
    print(f"   the torque limit from the free optimum's peak down to 0.7 of it in {shares.size - 1} steps, "
          "gamma = pi/24")
    for layout, N in itertools.product(Layout, (100, 200)):
        dyn = PathDynamics(PathTracking(paper_path(), params, layout))
        warm_problem, cold_problem = (VelocityProfileProblem(dyn, "min-torque", intervals=N,
                                                             limits=["torque_limit"]) for _ in range(2))
        free = warm_problem.solve(gamma=GAMMA, duration=T, torque_limit=1e3)
        peak = max(np.abs(free.histories["M1"]).max(), np.abs(free.histories["M2"]).max())
        _sweep_line(f"{layout.value:<11} trapezoidal      N = {N:>3}",
                    [(warm_problem.solve(gamma=GAMMA, duration=T, torque_limit=f * peak, warm=True),
                      cold_problem.solve(gamma=GAMMA, duration=T, torque_limit=f * peak)) for f in shares])
    print("   (a cold solve stops up to ~4e-6 above the optimum along the wait, where it is flat; "
          "invalid: the verdict's, the same physics warm and cold)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="repeats of each timed solve (median)")
    parser.add_argument("--build-repeats", type=int, default=3, help="repeats of each build (median)")
    parser.add_argument("--intervals", type=int, default=200, help="N")
    parser.add_argument("--scheme", default=DEFAULT_SCHEME, help="scheme of parts 2 and 3")
    parser.add_argument("--skip-robustness", action="store_true")
    parser.add_argument("--skip-toppra", action="store_true")
    parser.add_argument("--skip-solvers", action="store_true", help="leave out parts 4 to 6")
    parser.add_argument("--only-solvers", action="store_true", help="parts 4 to 6 only")
    args = parser.parse_args()
    params = RobotParams.paper()
    if args.only_solvers:
        min_time_solvers(params, args.repeats)
        ratios(params, args.intervals, args.repeats)
        warm_sweep(params)
        return 0
    min_torque(params, args.intervals, args.repeats, args.build_repeats)
    if not args.skip_robustness:
        robustness(params, args.intervals, args.scheme)
    if not args.skip_toppra:
        min_time_vs_toppra(params, args.intervals, args.repeats, args.scheme)
    if not args.skip_solvers:
        min_time_solvers(params, args.repeats)
        ratios(params, args.intervals, args.repeats)
        warm_sweep(params)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

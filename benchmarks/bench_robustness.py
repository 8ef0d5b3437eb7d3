"""Robustness of the default solves: instances each solved (and valid) or refused for the right reason.

The defaults a designer gets: min-time by the conic program with its
smoothing (an effort term) and mesh refinement (``ocp.refine.solve_refined``; on a
route with conditions of its own, speed limits or grades, the NLP),
min-torque by the NLP (default scheme) with the same refinement. An instance
is *solved* when the result succeeds, which for a refined result means the
limits hold between the nodes within the tolerance (1e-3 relative); an
instance built to be infeasible must come back unsuccessful, naming the
limit that binds.

The suite: both layouts; the paper's path (and with amplitude 0.5 m, with
1 m lead-in and lead-out), d in {l3, l5}; the corridor corner and the S-bend
routes (examples/routes; a route with grades of its own at gamma = 0), and a sharp
corner (a line into a 0.3 m arc and out, no clothoids: the curvature and the torques
jump at its joints); per robot and path:

- min-time (2 N m, 15 rad/s) at gamma = 0, pi/24 and 0.9 of the steepest
  slope holding anywhere on the path allows (the torque at rest, found by bisection);
- a tight torque limit (1.15 times the holding torque at pi/24), a tight
  wheel-speed limit (4 rad/s), friction 0.5 and 1.1 times the friction
  holding needs (at least 0.1), on pi/24;
- min-torque on pi/24 at T = 1.05, 1.5 and 4 times the least time (with the
  torque and wheel-speed limits), and at 4 times without limits on radau-3 (``compare``'s
  scheme; on the S-bend it crawls mid-path, where holding the robot is cheap);
- infeasible: a torque limit 0.95 times and friction 0.9 times what holding the
  robot at the start needs (uphill, setting off only adds to it; a slope beyond
  what holding anywhere allows is no such instance: a motion may cross the steep
  stretch with speed, and did), min-torque at 0.95 times the least time;
- with the 12 V 60:1 gearmotor of examples/drives (its envelope, friction 0.8,
  no lift-off within 1 N), on the paper's path and its variants with d = l5:
  time-energy at w = 0.01 and 0.1 per J on level ground (where IPOPT's
  default barrier rule cycled at its iteration limit) and min-time on pi/24;
- an 83 m route (40 m line, a 2 m arc through 90 deg, 40 m line), both layouts: min-time
  on pi/24 at 10 intervals per metre (832), with friction 0.8 and no lift-off within 1 N
  (``twr-opt optimize --resolution 10``: the Radau points by its joints, far from p = 0,
  once started four intervals off and every attempt failed in restoration).

Prints the success rate, iterations and times (median, 90 %, max) and every
miss. Run: ``python benchmarks/bench_robustness.py [--quick]``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from twr_opt import Layout, RobotParams
from twr_opt.drive.params import DriveParams
from twr_opt.ocp import PathDynamics
from twr_opt.ocp.conic_program import route_conditions
from twr_opt.ocp.refine import solve_refined
from twr_opt.path.geometry import paper_path
from twr_opt.path.route import Route
from twr_opt.path.tracking import PathTracking

ROUTES = Path(__file__).resolve().parent.parent / "examples" / "routes"
SHARP_CORNER = {"start": [0.0, 0.0], "heading": 0.0,
                "segment": [{"type": "line", "length": 1.5}, {"type": "arc", "radius": 0.3, "angle": "pi/2"},
                            {"type": "line", "length": 1.5}]}
LONG_ROUTE = {"start": [0.0, 0.0], "heading": 0.0,
              "segment": [{"type": "line", "length": 40.0}, {"type": "arc", "radius": 2.0, "angle": "pi/2"},
                          {"type": "line", "length": 40.0}]}
DRIVE = Path(__file__).resolve().parent.parent / "examples" / "drives" / "gearmotor_12v_60to1.toml"
WITH_DRIVE = ("friction", "lift_off", "drive")
TORQUE, WHEEL_SPEED = 2.0, 15.0
BOX = {"torque_limit": TORQUE, "wheel_speed_limit": WHEEL_SPEED}
WITH_FRICTION = ("torque_limit", "wheel_speed_limit", "friction")
TOLERANCE = 1e-3


@dataclass(frozen=True)
class Instance:
    """One solve of the suite and what it must give (``expect``: "solve" or a
    word the refusal's message must contain)."""

    name: str
    robot: str
    objective: str
    values: dict = field(default_factory=dict)
    limits: tuple | None = None
    expect: str = "solve"
    intervals: int | None = None  # the first grid's N (the solver's default where None)
    scheme: str | None = None  # the NLP's (the objective's default where None)


def _holding(dyn: PathDynamics, gamma: float, start: bool = False) -> tuple[float, float]:
    """Torque (N m) and friction coefficient holding the robot at rest needs, the worst along the
    path, or at its start (``start``: where every motion sets off from rest; between the ends it
    may pass a steeper stretch with speed)."""
    p = np.array([0.0]) if start else np.linspace(0.0, dyn.p_end, 401)
    out = dyn.evaluate(p, 0 * p, 0 * p, gamma, dyn.tracking.params.vector())
    torque = float(np.max(np.maximum(np.abs(out["M1"]), np.abs(out["M2"]))))
    if "mu1" in out:  # per wheel
        return torque, float(np.max(np.maximum(out["mu1"], out["mu2"])))
    load = np.maximum(out["N1"] + out["N2"], 1e-12)
    return torque, float(np.max(np.hypot(out["lam1"], out["lam2"]) / load))


def steepest(dyn: PathDynamics, torque: float = TORQUE) -> float:
    """The steepest slope (rad) at which the torque limit still holds the robot at rest anywhere
    on the path (bisection)."""
    lo, hi = 0.0, 1.5
    for _ in range(40):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if _holding(dyn, mid)[0] <= torque else (lo, mid)
    return lo


def robots(quick: bool = False) -> dict[str, PathDynamics]:
    """The robots on their paths of the suite, by name."""
    params = RobotParams.paper()
    paths = {"paper": paper_path(), "A0=0.5": paper_path(amplitude=0.5),
             "lead=1": paper_path(lead_in=1.0, lead_out=1.0)}
    out = {}
    for layout in Layout:
        for path_name, path in paths.items():
            for d_name in ("l5", "l3"):
                if quick and (path_name != "paper" or d_name != "l5"):
                    continue
                out[f"{layout.value} {path_name} d={d_name}"] = PathDynamics(
                    PathTracking(path, params, layout, getattr(params, d_name)))
        for route in ("corridor_corner", "s_bend"):
            if quick and (route != "s_bend" or layout is not Layout.DRAGGING):
                continue
            out[f"{layout.value} {route}"] = PathDynamics(
                PathTracking(Route.from_toml(ROUTES / f"{route}.toml"), params, layout, params.l5))
        if not quick:
            out[f"{layout.value} sharp corner"] = PathDynamics(
                PathTracking(Route.from_dict(SHARP_CORNER), params, layout, params.l5))
            out[f"{layout.value} long route"] = PathDynamics(
                PathTracking(Route.from_dict(LONG_ROUTE), params, layout, params.l5))
    return out


def instances(dyn: PathDynamics, robot: str, quick: bool = False) -> list[Instance]:
    """The instances of one robot on its path (a route has grades of its own: gamma = 0 there)."""
    if robot.endswith("long route"):  # the fine grid is the instance: one solve, not the suite
        n = math.ceil(10 * dyn.tracking.path.length)
        return [Instance(f"min-time gamma=pi/24 friction 0.8 N={n}", robot, "min-time",
                         {"gamma": math.pi / 24, "friction": 0.8, "lift_off": 1.0} | BOX,
                         WITH_FRICTION + ("lift_off",), intervals=n)]
    own_grades = "grades" in route_conditions(dyn.tracking.path)
    slope = 0.0 if own_grades else math.pi / 24
    g_max = steepest(dyn)
    hold_torque, hold_mu = _holding(dyn, slope)  # the worst on the path: 1.15 and 1.1 times it are feasible
    # At the start, uphill, setting off only adds to what holding needs: 0.95 of it sets off no motion.
    start_torque, start_mu = _holding(dyn, slope, start=True)
    least = solve_refined(dyn, "min-time", **_given(dyn, {"gamma": slope}), **BOX)  # the default way
    T = least.duration if least.success else least.final.duration
    out = [
        Instance("min-time gamma=0", robot, "min-time", {"gamma": 0.0} | BOX),
        Instance("min-time gamma=pi/24", robot, "min-time", {"gamma": slope} | BOX),
        Instance(f"min-time gamma=0.9 max ({0.9 * g_max:.3f})", robot, "min-time",
                 {"gamma": 0.9 * g_max} | BOX),
        Instance(f"min-time tight torque {1.15 * hold_torque:.3f}", robot, "min-time",
                 {"gamma": slope, "torque_limit": 1.15 * hold_torque, "wheel_speed_limit": WHEEL_SPEED}),
        Instance("min-time wheel speed 4", robot, "min-time",
                 {"gamma": slope, "torque_limit": TORQUE, "wheel_speed_limit": 4.0}),
        Instance("min-time friction 0.5", robot, "min-time", {"gamma": slope, "friction": 0.5} | BOX,
                 WITH_FRICTION),
        Instance(f"min-time friction {max(1.1 * hold_mu, 0.1):.3f} (tight)", robot, "min-time",
                 {"gamma": slope, "friction": max(1.1 * hold_mu, 0.1)} | BOX, WITH_FRICTION),
        Instance("min-torque T=1.05 T*", robot, "min-torque", {"gamma": slope, "duration": 1.05 * T} | BOX,
                 tuple(BOX)),
        Instance("min-torque T=1.5 T*", robot, "min-torque", {"gamma": slope, "duration": 1.5 * T} | BOX,
                 tuple(BOX)),
        Instance("min-torque T=4 T*", robot, "min-torque", {"gamma": slope, "duration": 4 * T} | BOX,
                 tuple(BOX)),
        # Without limits, a Gauss scheme (compare's): on a slope it may crawl mid-path, held forward.
        Instance("min-torque radau-3 T=4 T*", robot, "min-torque", {"gamma": slope, "duration": 4 * T},
                 scheme="radau-3"),
        Instance(f"infeasible: torque {0.95 * start_torque:.3f} (0.95 x holding at the start)", robot,
                 "min-time", {"gamma": slope, "torque_limit": 0.95 * start_torque,
                              "wheel_speed_limit": WHEEL_SPEED}, expect="torque limit"),
        Instance(f"infeasible: friction {0.9 * start_mu:.3f} (0.9 x holding at the start)", robot, "min-time",
                 {"gamma": slope, "friction": 0.9 * start_mu} | BOX, WITH_FRICTION, expect="friction"),
        Instance("infeasible: min-torque T=0.95 T*", robot, "min-torque",
                 {"gamma": slope, "duration": 0.95 * T} | BOX, tuple(BOX), expect="torque|wheel speed"),
    ]
    if "d=l5" in robot:  # the paper's path and its variants
        traction = {"drive": DriveParams.from_toml(DRIVE), "friction": 0.8, "lift_off": 1.0}
        out += [Instance(f"time-energy drive 60:1 w={w:g} gamma=0", robot, "time-energy",
                         {"gamma": 0.0, "weight": w} | traction, WITH_DRIVE) for w in (0.01, 0.1)]
        out.append(Instance("min-time drive 60:1 gamma=pi/24", robot, "min-time",
                            {"gamma": slope} | traction, WITH_DRIVE))
    if start_mu < 0.05:  # level ground: holding needs no friction, and none is no instance
        out = [i for i in out if "friction" not in i.name or "x holding" not in i.name]
    if own_grades:  # no slopes of ours
        out = [i for i in out if "max" not in i.name and "gamma=" not in i.name]
    if quick:
        keep = ("min-time gamma=pi/24", "min-time friction 0.5", "min-torque T=1.05", "infeasible: torque",
                "time-energy drive 60:1 w=0.1", "min-torque radau-3")
        return [i for i in out if i.name.startswith(keep)]
    return out


def _given(dyn: PathDynamics, values: dict) -> dict:
    """``values`` as a solve takes them: no gamma where the route grades every segment itself."""
    if np.all(np.isfinite(dyn.conditions.grades)):
        return {k: v for k, v in values.items() if k != "gamma"}
    return values


def run(instance: Instance, dyn: PathDynamics) -> dict:
    """Solve one instance the default way; whether it met its expectation, and the figures."""
    clock = time.perf_counter()
    r = solve_refined(dyn, instance.objective, tolerance=TOLERANCE, limits=instance.limits,
                      intervals=instance.intervals, scheme=instance.scheme, **_given(dyn, instance.values))
    wall = time.perf_counter() - clock
    if instance.expect == "solve":
        ok = bool(r.success)
    else:
        ok = not r.success and any(word in r.message for word in instance.expect.split("|"))
    return {"ok": ok, "success": bool(r.success), "status": r.status, "message": r.message,
            "iterations": r.iterations, "solve_time": r.solve_time, "wall": wall,
            "rounds": len(r.rounds), "intervals": r.rounds[-1].intervals,
            "starts": [round_.start for round_ in r.rounds]}


def distribution(values, unit: str = "", scale: float = 1.0, fmt: str = ".0f") -> str:
    v = np.asarray(values, dtype=float) * scale
    if v.size == 0:
        return "-"
    q = np.percentile(v, [50, 90, 100])
    return f"median {q[0]:{fmt}}{unit}, 90 % {q[1]:{fmt}}{unit}, max {q[2]:{fmt}}{unit}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a few instances only")
    args = parser.parse_args(argv)
    clock = time.perf_counter()
    records = []
    for robot, dyn in robots(args.quick).items():
        for inst in instances(dyn, robot, args.quick):
            rec = run(inst, dyn) | {"instance": inst}
            records.append(rec)
            if not rec["ok"]:
                print(f"   MISSED {robot}: {inst.name}: {rec['status']}: {rec['message']}", flush=True)
    feasible = [r for r in records if r["instance"].expect == "solve"]
    infeasible = [r for r in records if r["instance"].expect != "solve"]
    print(f"robustness: {len(records)} instances ({time.perf_counter() - clock:.0f} s in all, builds "
          f"included), tolerance {TOLERANCE:g} between the nodes")
    print(f"   feasible solved: {sum(r['ok'] for r in feasible)} of {len(feasible)} "
          f"({100 * sum(r['ok'] for r in feasible) / max(len(feasible), 1):.1f} %)")
    print(f"   infeasible refused naming the limit: {sum(r['ok'] for r in infeasible)} of {len(infeasible)}")
    for objective, drive in (("min-time", False), ("min-torque", False), ("min-time", True),
                             ("time-energy", True)):
        solved = [r for r in feasible if r["ok"] and r["instance"].objective == objective
                  and ("drive" in r["instance"].values) == drive]
        if not solved:
            continue
        iterations = distribution([r["iterations"] for r in solved])
        retried = sum(any(s not in ("cold", "warm", "warm then cold") for s in r["starts"]) for r in solved)
        print(f"   {objective}{' with the drive' if drive else ''} ({len(solved)} solved, {retried} after "
              f"another attempt, ocp/fallbacks.py): iterations {iterations}")
        print(f"      solver time {distribution([r['solve_time'] for r in solved], ' ms', 1e3)}; "
              f"wall (builds, refinement) {distribution([r['wall'] for r in solved], ' ms', 1e3)}")
        print(f"      solves per instance {distribution([r['rounds'] for r in solved])}; "
              f"final N {distribution([r['intervals'] for r in solved])}")
    return 0 if all(r["ok"] for r in records) else 1


if __name__ == "__main__":
    sys.exit(main())

"""Paper min-time: the fastest rest-to-rest run along the paper's path.

The tracked point H (d = l5 = 0.27 m ahead of the axle midpoint A) moves from
rest to rest along the paper's path; find the motion of least duration T with

    |M1|, |M2| <= 2 N m,    |dalpha1|, |dalpha2| <= 15 rad/s

for each layout and gamma in {pi/24, 0}. Written out in CasADi's Opti from
the package's model and transcription (collocation on a grid of N intervals
evenly spaced in p within each path segment, durations free); post-processing
checks T against ``twr_opt.ocp.VelocityProfileProblem`` and against TOPP-RA
(time-optimal path parameterisation, if ``toppra`` is installed), and
reports how far the limits are exceeded between the collocation points.
The package builds the
problem differently: the exact heading beta(p) instead of the tracking law
collocated as a state, and the dynamics as exact node values and per-interval
polynomials in p (``twr_opt/ocp/path_model.py``) instead of the full model at
every point; the two agree to the heading's discretisation error here
(AGREE, relative).

    python problems/paper_min_time.py [--fast] [--scheme NAME] [--intervals N]

(``--fast``: N = 30, as the test suite runs it.)
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import casadi as ca
import numpy as np

from twr_opt import Layout, RobotParams
from twr_opt.ocp import DEFAULT_LIMITS, PathDynamics, VelocityProfileProblem, make_collocation
from twr_opt.ocp.path_model import path_nodes
from twr_opt.ocp.topp_reference import topp_min_time
from twr_opt.path.geometry import paper_path
from twr_opt.path.inverse_kinematics import inverse_kinematics
from twr_opt.path.tracking import PathTracking

AGREE = 5e-5  # measured: <= 1e-5 at N = 30


def stretched(paper, s: float):
    """The paper's profile slowed down by ``s`` (time t/s, speed s dp, acceleration s^2 ddp)
    as functions of time for ``make_collocation(...).set_initial``: states (3, n), control (1, n)."""
    t = paper.t / s

    def states(tq):
        return np.vstack([np.interp(tq, t, paper.p), np.interp(tq, t, s * paper.dp),
                          np.interp(tq, t, paper.beta)])

    def control(tq):
        return np.interp(tq, t, s**2 * paper.ddp)[None, :]

    return states, control


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="N = 30 (for the tests)")
    parser.add_argument("--scheme", default="radau-3", help="collocation scheme (default radau-3)")
    parser.add_argument("--intervals", type=int, default=None, help="N (default 200, 30 with --fast)")
    args = parser.parse_args(argv)

    # ------------------------------------------------------------------ parameters
    params = RobotParams.paper()  # the paper's table; N0 = 43.35 N as printed, g = 9.81
    path = paper_path()  # A0 = 1 m, L = 2.45 m, 0.5 m tangent lines
    # N m, rad/s: the paper min-time instance, 2 N m and 15 rad/s
    torque_limit, wheel_speed_limit = DEFAULT_LIMITS["torque_limit"], DEFAULT_LIMITS["wheel_speed_limit"]
    gammas = (math.pi / 24, 0.0)  # rad
    N = args.intervals or (30 if args.fast else 200)
    rows = []

    for layout in Layout:
        # -------------------------------------------------------------- model
        # beta(p) by the tracking law dbeta/dt = dp/dt * dbeta_dp(p, beta); torques and wheel
        # rates from the inverse dynamics along the path (eqs. 5/10, 19/25).
        tracking = PathTracking(path, params, layout)  # d = l5
        dynamics = PathDynamics(tracking, wheel_loads="paper")  # as the paper profile it is compared with
        along = dynamics.bound_function(params.vector())  # -> M1, M2, lam1, lam2, N1, N2, da1, da2, ...
        x, u = ca.SX.sym("x", 3), ca.SX.sym("u")  # x = (p, dp/dt, beta), u = d2p/dt2
        ode = ca.Function("ode", [x, u], [ca.vertcat(x[1], u, x[1] * dynamics.heading_rate(x[0], x[2]))],
                          ["x", "u"], ["xdot"])

        # -------------------------------------------------------------- variables
        opti = ca.Opti()
        gamma = opti.parameter()
        h = opti.variable(1, N)  # interval durations (s)
        col = make_collocation(opti, args.scheme, N, ode, h)
        T = ca.sum2(h)

        # -------------------------------------------------------------- objective
        opti.minimize(T)

        # -------------------------------------------------------------- dynamics
        # Collocation imposes dx/dt = ode(x, u) at the scheme's points (make_collocation).

        # -------------------------------------------------------------- constraints
        p_nodes = path_nodes(path.breakpoints, N)  # evenly spaced within each segment
        opti.subject_to(col.X[0, :] == ca.DM(p_nodes).T)  # the grid follows the path
        opti.subject_to(ca.vec(h) >= 1e-4)
        opti.subject_to(ca.vec(col.interior_states()[1, :]) >= 0)  # never backwards
        xs, us = col.x, col.u  # the limits at the scheme's points ...
        extra = col.boundary_points()  # ... and at the nodes they miss (Gauss schemes)
        if extra is not None:
            xs, us = ca.horzcat(xs, extra[0]), ca.horzcat(us, extra[1])
        out = along.map(xs.shape[1])(xs[0, :], xs[1, :], us[0, :], xs[2, :],
                                     dynamics.splines["psi"].map(xs.shape[1])(xs[0, :]), gamma)
        M1, M2, da1, da2 = out[0], out[1], out[6], out[7]
        opti.subject_to(opti.bounded(-torque_limit, ca.vec(ca.horzcat(M1, M2)), torque_limit))
        opti.subject_to(opti.bounded(-wheel_speed_limit, ca.vec(ca.horzcat(da1, da2)), wheel_speed_limit))

        # -------------------------------------------------------------- boundary conditions
        opti.subject_to(col.X[1:, 0] == ca.vertcat(0, tracking.initial_heading))  # at rest, aligned
        opti.subject_to(col.X[1, -1] == 0)  # at rest with H at the end of the path

        # -------------------------------------------------------------- initial guess
        # The paper's profile (take-off, 0.3 m/s, braking), read at the nodes: slow, but
        # physically consistent and within the limits.
        paper, _ = inverse_kinematics(tracking, n=2001)
        t_nodes = np.interp(p_nodes, paper.p, paper.t)
        t_nodes[0], t_nodes[-1] = 0.0, paper.duration
        col.set_initial(opti, *stretched(paper, 1.0), np.diff(t_nodes))
        opti.set_initial(h, np.diff(t_nodes)[None, :])

        # -------------------------------------------------------------- solve
        opti.solver("ipopt", {"expand": True, "print_time": False},
                    {"print_level": 0, "sb": "yes", "tol": 1e-9, "mu_strategy": "adaptive"})
        reference = VelocityProfileProblem(dynamics, "min-time", scheme=args.scheme, intervals=N)
        for g in gammas:
            opti.set_value(gamma, g)
            clock = time.perf_counter()
            sol = opti.solve()
            solve_time = time.perf_counter() - clock
            T_opt = float(sol.value(T))

            # ---------------------------------------------------------- post-processing
            ref = reference.solve(gamma=g, torque_limit=torque_limit, wheel_speed_limit=wheel_speed_limit)
            try:
                topp = topp_min_time(dynamics, g, torque_limit, wheel_speed_limit, gridpoints=3 * N + 1)
                T_topp = topp.duration if topp.success else float("nan")
            except ValueError:  # toppra not installed
                T_topp = float("nan")
            rows.append((layout.value, g, T_opt, sol.stats()["iter_count"], solve_time, ref.duration,
                         T_topp, ref.overshoot.torque, ref.overshoot.wheel_speed))

    print(f"{'layout':<11} {'gamma[rad]':>10} {'T [s]':>9} {'iter':>5} {'solve[s]':>8} {'T package':>9} "
          f"{'T TOPP-RA':>9} {'T/T_topp':>8} {'over M':>8} {'over da':>8}")
    ok = True
    for layout, g, T_opt, it, st, T_ref, T_topp, over_M, over_da in rows:
        ok &= abs(T_opt - T_ref) < AGREE * T_ref
        ratio = T_opt / T_topp if math.isfinite(T_topp) else float("nan")
        print(f"{layout:<11} {g:>10.4f} {T_opt:>9.5f} {it:>5d} {st:>8.3f} {T_ref:>9.5f} {T_topp:>9.5f} "
              f"{ratio:>8.5f} {over_M:>8.1e} {over_da:>8.1e}")
    print(f"|M| <= {torque_limit:g} N m, |dalpha| <= {wheel_speed_limit:g} rad/s, {args.scheme}, N = {N}; "
          f"TOPP-RA on {3 * N + 1} grid points; solve[s] of each layout's first case includes Opti's "
          f"build; over M / over da: the largest excess between the points (N m, rad/s). "
          + ("Opti and the package agree." if ok else "MISMATCH: see the table."))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

"""Paper min-torque: the least-effort speed profile along the paper's path.

The tracked point H (d = l5 = 0.27 m ahead of the axle midpoint A) moves from
rest to rest along the paper's path (a tangent line, one period of
y = A0 sin(2 pi x / L), a line) in T = 20 s; find the motion that minimises

    int_0^T (M1^2 + M2^2) dt

for each layout and gamma in {pi/24, 0}. The robot may wait at rest at either
end (on the slope the optimum waits seconds at the start, where holding it is
cheap); the wait costs the holding torques. The problem is written out here in
CasADi's Opti, from the package's model (the inverse dynamics along the path)
and transcription (direct collocation on a grid of N intervals evenly spaced
in the path parameter p within each path segment, their durations free);
post-processing checks the optimum against
``twr_opt.ocp.VelocityProfileProblem`` and against the paper's own profile.
The package builds the
problem differently: the exact heading beta(p) instead of the tracking law
collocated as a state, and the dynamics as exact node values and per-interval
polynomials in p (``twr_opt/ocp/path_model.py``) instead of the full model at
every point; the two agree to the heading's discretisation error here
(AGREE, relative).

    python problems/paper_min_torque.py [--fast] [--scheme NAME] [--intervals N]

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
from twr_opt.ocp import PathDynamics, VelocityProfileProblem, make_collocation
from twr_opt.ocp.path_model import path_nodes
from twr_opt.paper.case import run_case
from twr_opt.path.geometry import paper_path
from twr_opt.path.inverse_kinematics import inverse_kinematics
from twr_opt.path.tracking import PathTracking

AGREE = 5e-5  # measured: <= 1.2e-5 at N = 30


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
    T = 20.0  # s, the duration
    gammas = (math.pi / 24, 0.0)  # rad
    N = args.intervals or (30 if args.fast else 200)
    rows = []

    for layout in Layout:
        # -------------------------------------------------------------- model
        # H = A + d e(beta) on P(p) fixes the heading by dbeta/dt = dp/dt * dbeta_dp(p, beta);
        # the torques are the inverse dynamics along the path, M = a(p) ddp + b(p) dp^2 + c(p).
        tracking = PathTracking(path, params, layout)  # d = l5
        dynamics = PathDynamics(tracking, wheel_loads="paper")  # as the paper profile it is compared with
        along = dynamics.bound_function(params.vector())  # (p, dp, ddp, beta, psi, gamma) -> M1, M2, ...
        psi = dynamics.splines["psi"]  # the bracket angle of the geometry: where the caster touches
        x, u = ca.SX.sym("x", 3), ca.SX.sym("u")  # x = (p, dp/dt, beta), u = d2p/dt2
        ode = ca.Function("ode", [x, u], [ca.vertcat(x[1], u, x[1] * dynamics.heading_rate(x[0], x[2]))],
                          ["x", "u"], ["xdot"])

        # -------------------------------------------------------------- variables
        opti = ca.Opti()
        gamma = opti.parameter()
        h = opti.variable(1, N)  # interval durations (s)
        wait = opti.variable(2)  # at rest at the start and at the end (s)
        col = make_collocation(opti, args.scheme, N, ode, h)  # states X (3, N+1) and points, controls U

        # -------------------------------------------------------------- objective
        M = along.map(col.n_points)(col.x[0, :], col.x[1, :], col.u[0, :], col.x[2, :],
                                    psi.map(col.n_points)(col.x[0, :]), gamma)
        effort = col.integral(M[0] ** 2 + M[1] ** 2)  # int (M1^2 + M2^2) dt, N^2 m^2 s
        # Waiting at rest costs the torques that hold the robot there (gravity, rolling resistance).
        beta_ends = ca.vertcat(tracking.initial_heading, col.X[2, -1])
        ends = ca.DM([[0.0, path.p_end]])
        hold = along.map(2)(ends, 0, 0, beta_ends.T, psi.map(2)(ends), gamma)
        effort += ca.dot(wait, (hold[0] ** 2 + hold[1] ** 2).T)
        opti.minimize(effort)

        # -------------------------------------------------------------- dynamics
        # Collocation imposes dx/dt = ode(x, u) at the scheme's points (make_collocation).

        # -------------------------------------------------------------- constraints
        p_nodes = path_nodes(path.breakpoints, N)  # evenly spaced within each segment
        opti.subject_to(col.X[0, :] == ca.DM(p_nodes).T)  # the grid follows the path
        opti.subject_to(ca.sum2(h) + ca.sum1(wait) == T)
        opti.subject_to(wait >= 0)
        opti.subject_to(ca.vec(h) >= 1e-4)
        opti.subject_to(ca.vec(col.interior_states()[1, :]) >= 0)  # never backwards

        # -------------------------------------------------------------- boundary conditions
        opti.subject_to(col.X[1:, 0] == ca.vertcat(0, tracking.initial_heading))  # at rest, aligned
        opti.subject_to(col.X[1, -1] == 0)  # at rest with H at the end of the path

        # -------------------------------------------------------------- initial guess
        # The paper's profile (take-off, 0.3 m/s, braking) stretched to T, read at the nodes.
        paper, _ = inverse_kinematics(tracking, n=2001)
        s = paper.duration / T
        t_nodes = np.interp(p_nodes, paper.p, paper.t / s)
        t_nodes[0], t_nodes[-1] = 0.0, T
        col.set_initial(opti, *stretched(paper, s), np.diff(t_nodes))
        opti.set_initial(h, np.diff(t_nodes)[None, :])

        # -------------------------------------------------------------- solve
        opti.solver("ipopt", {"expand": True, "print_time": False},
                    {"print_level": 0, "sb": "yes", "tol": 1e-9, "mu_strategy": "adaptive"})
        reference = VelocityProfileProblem(dynamics, "min-torque", scheme=args.scheme, intervals=N)
        for g in gammas:
            opti.set_value(gamma, g)
            clock = time.perf_counter()
            sol = opti.solve()
            solve_time = time.perf_counter() - clock
            J = float(sol.value(effort))

            # ---------------------------------------------------------- post-processing
            ref = reference.solve(gamma=g, duration=T)
            case = run_case(params, layout, g, round_trip=False)
            ref_paper = reference.solve(gamma=g, duration=case.duration, warm=True)
            paper_cost = case.effort  # int (M1^2 + M2^2) dt of the paper's profile, Simpson's rule
            rows.append((layout.value, g, J, sol.stats()["iter_count"], solve_time, ref.objective,
                         ref_paper.objective, paper_cost, case.duration))

    print(f"{'layout':<11} {'gamma[rad]':>10} {'J [N2m2s]':>11} {'iter':>5} {'solve[s]':>8} "
          f"{'J package':>11} {'|rel diff|':>10} {'J opt(Tp)':>10} {'J paper':>9} {'Tp[s]':>7}")
    ok = True
    for layout, g, J, it, st, J_ref, J_tp, J_paper, Tp in rows:
        rel = abs(J - J_ref) / J_ref
        ok &= rel < AGREE and J_tp < J_paper
        print(f"{layout:<11} {g:>10.4f} {J:>11.6f} {it:>5d} {st:>8.3f} {J_ref:>11.6f} {rel:>10.1e} "
              f"{J_tp:>10.5f} {J_paper:>9.5f} {Tp:>7.3f}")
    print(f"T = {T:g} s, {args.scheme}, N = {N}; solve[s] of each layout's first case includes "
          f"Opti's build; J opt(Tp): the optimum at the paper profile's duration Tp, against that "
          f"profile's own J paper. "
          + ("Opti and the package agree; every optimum beats the paper's profile."
             if ok else "MISMATCH: see the table."))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

"""Lagrangian dynamics with multipliers, Noga eqs. (11)-(25), derived by AD.

The model is built from its ingredients, never from the printed equations:
positions of the bodies (kinematics), kinetic energy ``E`` (eqs. 15/21, here
from the body velocities, so ``m1 != m2`` and ``Iz1 != Iz2`` are allowed),
potential ``V`` (eqs. 16/22), generalised forces ``tau`` with the wheel loads
``N1, N2`` (eqs. 17/23, 18/24) and the constraint matrix ``J`` (eqs. 12, 14).
The Lagrange equations (11) follow by automatic differentiation.

On the constrained motion ``dq = G(q) nu`` with ``nu = (dbeta, dalpha)`` and
``J G = 0``; projecting eq. (11) on ``G`` removes ``lambda`` and gives the
reduced two-degree-of-freedom form

    Mred(beta) dnu + hred(beta, nu) + gred(beta, gamma) = Bred u + fres(beta, gamma),

with ``u = (M1, M2)``; ``lambda`` then follows from eq. (11) itself.
"""

from __future__ import annotations

import casadi as ca

from .kinematics import wheel_spin_angles
from .layout import Layout
from .loads import paper_wheel_loads, traction
from .symbols import e, e_perp, param_symbols, rot

__all__ = ["build_dynamics", "wheel_loads", "world_and_body", "FULL_INPUTS", "FULL_OUTPUTS"]


# The printed loads, kept under their old name for callers that compare transcriptions.
wheel_loads = paper_wheel_loads

# Inputs and outputs of the inverse dynamics with loads and traction (both load models).
FULL_INPUTS = ("beta", "dbeta", "ddbeta", "dalpha", "ddalpha", "gamma", "psi", "params")
# (N m, N m, N, N, N, N, N, -, -, N, N, N, N)
FULL_OUTPUTS = ("M1", "M2", "lam1", "lam2", "N1", "N2", "N3", "mu1", "mu2",
                "F_long1", "F_long2", "F_lat1", "F_lat2")


def world_and_body(name, inputs, outputs, beta, uphill, keep_world=(), options=None,
                   names=FULL_INPUTS):
    """The inverse dynamics in the world frame and, as ``name + "_body"``, in the chassis frame.

    ``outputs`` are expressions of ``beta`` and the up-slope direction
    ``uphill``, ``outputs[2:4]`` the multipliers (a world vector). World:
    ``uphill = (1, 0)``. Body: heading 0 with the slope turned by ``-beta``,
    the multipliers turned back by ``+beta`` (``build_dynamics``, Notes);
    the outputs at ``keep_world`` are taken from the world expressions.
    ``options``: of both ``casadi.Function`` (e.g. ``{"cse": True}``);
    ``names``: of the inputs.
    """
    world_dir = ca.DM([1.0, 0.0])
    world = [ca.substitute(x, uphill, world_dir) for x in outputs]
    body = [ca.substitute(ca.substitute(x, beta, 0), uphill, e(-beta)) for x in outputs]
    lam = ca.mtimes(rot(beta), ca.vertcat(body[2], body[3]))
    body[2], body[3] = lam[0], lam[1]
    for i in keep_world:
        body[i] = world[i]
    names, options = list(names), options or {}
    return (ca.Function(name, inputs, world, names, list(FULL_OUTPUTS), options),
            ca.Function(name + "_body", inputs, body, names, list(FULL_OUTPUTS), options))


def build_dynamics(layout: Layout) -> dict[str, ca.Function]:
    """Named dynamics functions for one layout (all take ``params`` last).

    Returns
    -------
    dict with
    ``inverse_dynamics(beta, dbeta, ddbeta, dalpha, ddalpha, gamma, params)
    -> (M1, M2, lam1, lam2, N1, N2)`` (N m, N);
    ``forward_dynamics(beta, dbeta, dalpha, M1, M2, gamma, params)
    -> (ddbeta, ddalpha, lam1, lam2)``;
    ``reduced(beta, dbeta, dalpha, gamma, params) -> (Mred 2x2, hred 2x1,
    gred 2x1, Bred 2x2, fres 2x1)``;
    ``energy(beta, dbeta, dalpha, params) -> E`` (J), on constrained velocities;
    ``lagrange(q, dq, ddq, M1, M2, lam1, lam2, gamma, params) -> residual 4x1``,
    eq. (11) itself at any (also unconstrained) state;
    ``constraints(q, dq, params) -> J dq`` (2x1), eq. (12);
    ``inverse_dynamics_body``: the same outputs as ``inverse_dynamics``, from
    the model written in the chassis frame (see ``Notes``);
    ``inverse_dynamics_full(beta, dbeta, ddbeta, dalpha, ddalpha, gamma, psi,
    params) -> FULL_OUTPUTS``: the same torques, multipliers and loads (equal
    to ``inverse_dynamics_body``'s to the last bit) plus the caster load
    ``N3 = 2 N0 cos(gamma) - N1 - N2`` (the rest of eqs. 18/24's weight),
    the friction needed ``mu1, mu2`` and the ground forces on the wheels
    (``loads.traction``); ``psi`` does not enter (the paper's caster sits
    at D). ``inverse_dynamics_full_body``: the same in the chassis frame.

    Notes
    -----
    Rotating the motion plane about its normal changes nothing but the
    direction of the slope, so the inverse dynamics at heading ``beta`` is the
    one at heading 0 with the up-slope direction turned by ``-beta``, with
    ``lambda`` turned back by ``+beta``. ``inverse_dynamics_body`` uses this:
    the same derived equations, about half the operations per sample. The
    tests check it against ``inverse_dynamics``.
    """
    layout = Layout.parse(layout)
    params, P = param_symbols()
    sign, side = layout.sign, layout.wheel1_side

    q = ca.SX.sym("q", 4)       # x_A, y_A, beta, alpha (eq. 13)
    dq = ca.SX.sym("dq", 4)
    ddq = ca.SX.sym("ddq", 4)
    gamma = ca.SX.sym("gamma")
    uphill = ca.SX.sym("uphill", 2)  # up-slope direction in the plane; (1, 0) in the world
    M1, M2, lam1, lam2 = (ca.SX.sym(n) for n in ("M1", "M2", "lam1", "lam2"))
    x_A, y_A, beta, alpha = q[0], q[1], q[2], q[3]
    A = ca.vertcat(x_A, y_A)

    # Bodies: wheel centres B (1), C (2) at height r; chassis centre S at hS.
    B = A + side * P.l1 * e_perp(beta)
    C = A - side * P.l1 * e_perp(beta)
    S = A + sign * P.l2 * e(beta)
    alpha1, alpha2 = wheel_spin_angles(layout, alpha, beta, P.l1 / P.r)

    def velocity(expr):
        return ca.jtimes(expr, q, dq)

    dbeta_ = dq[2]
    E = (0.5 * P.m1 * ca.sumsqr(velocity(B)) + 0.5 * P.m2 * ca.sumsqr(velocity(C))
         + 0.5 * P.m4 * ca.sumsqr(velocity(S))
         + 0.5 * (P.Ix1 + P.Ix2 + P.Iz4) * dbeta_**2
         + 0.5 * P.Iz1 * velocity(alpha1)**2 + 0.5 * P.Iz2 * velocity(alpha2)**2)

    # Height above the horizontal: x up the slope, z along the plane normal.
    def height(point, z):
        return ca.dot(uphill, point) * ca.sin(gamma) + z * ca.cos(gamma)

    V = P.g * (P.m1 * height(B, P.r) + P.m2 * height(C, P.r) + P.m4 * height(S, P.hS))

    N1, N2 = paper_wheel_loads(layout, beta, gamma, P, uphill)
    # Virtual work of the drive torques and the rolling resistance (eqs. 17/23).
    tau = (ca.gradient(alpha1, q) * (M1 - N1 * P.f1)
           + ca.gradient(alpha2, q) * (M2 - N2 * P.f2))

    # No slip at the drive wheels: A moves along e(beta) at r*dalpha (eqs. 1, 12, 14).
    constraint = velocity(A) - P.r * dq[3] * e(beta)
    J = ca.jacobian(constraint, dq)

    dE_ddq = ca.gradient(E, dq)
    lhs = (ca.jacobian(dE_ddq, dq) @ ddq + ca.jacobian(dE_ddq, q) @ dq
           - ca.gradient(E, q) + ca.gradient(V, q))
    lam = ca.vertcat(lam1, lam2)
    residual = lhs - tau - J.T @ lam  # eq. (11)

    # Constrained motion: dq = G nu, ddq = G dnu + dG/dt nu. The cyclic
    # coordinates x_A, y_A, alpha do not enter; they are set to zero.
    beta_s, dbeta, dalpha, ddbeta, ddalpha = (
        ca.SX.sym(n) for n in ("beta", "dbeta", "dalpha", "ddbeta", "ddalpha"))
    nu, dnu = ca.vertcat(dbeta, dalpha), ca.vertcat(ddbeta, ddalpha)
    q_c = ca.vertcat(0, 0, beta_s, 0)
    G_q = ca.horzcat(ca.vertcat(0, 0, 1, 0), ca.vertcat(P.r * e(beta), 0, 1))  # J G = 0
    G = ca.substitute(G_q, q, q_c)
    dq_c = G @ nu
    ddq_c = ca.substitute(G_q @ dnu + ca.jacobian(G_q @ nu, q) @ dq_c, q, q_c)

    def at_constrained(expr):
        return ca.substitute(ca.substitute(ca.substitute(expr, q, q_c), dq, dq_c), ddq, ddq_c)

    u = ca.vertcat(M1, M2)
    Gt = G.T
    lhs_c = at_constrained(lhs)
    tau_c = at_constrained(tau)
    Mred = Gt @ ca.substitute(ca.jacobian(lhs, ddq), q, q_c) @ G
    lhs_rest = ca.substitute(lhs_c, dnu, ca.DM.zeros(2))
    gred = Gt @ at_constrained(ca.gradient(V, q))
    hred = Gt @ lhs_rest - gred
    Bred = Gt @ ca.jacobian(tau_c, u)
    fres = Gt @ ca.substitute(tau_c, u, ca.DM.zeros(2))
    N1_c, N2_c = (ca.substitute(n, q, q_c) for n in (N1, N2))

    def multipliers(u_value, lhs_value):
        Jc = ca.substitute(J, q, q_c)
        tau_value = ca.substitute(tau_c, u, u_value)
        return ca.solve(Jc @ Jc.T, Jc @ (lhs_value - tau_value))

    u_inv = ca.solve(Bred, Mred @ dnu + hred + gred - fres)
    lam_inv = multipliers(u_inv, lhs_c)
    world = ca.DM([1.0, 0.0])

    def in_world(*exprs):
        return [ca.substitute(x, uphill, world) for x in exprs]

    inverse_outputs = [u_inv[0], u_inv[1], lam_inv[0], lam_inv[1], N1_c, N2_c]
    inverse_names = (["beta", "dbeta", "ddbeta", "dalpha", "ddalpha", "gamma", "params"],
                     ["M1", "M2", "lam1", "lam2", "N1", "N2"])
    inverse_inputs = [beta_s, dbeta, ddbeta, dalpha, ddalpha, gamma, params]
    inverse = ca.Function("inverse_dynamics", inverse_inputs, in_world(*inverse_outputs),
                          *inverse_names)

    # Chassis frame: heading 0, slope turned by -beta, lambda turned back (Notes).
    at_heading_zero = [ca.substitute(ca.substitute(x, beta_s, 0), uphill, e(-beta_s))
                       for x in inverse_outputs[:4]]
    lam_world = ca.mtimes(rot(beta_s), ca.vertcat(*at_heading_zero[2:]))
    inverse_body = ca.Function(
        "inverse_dynamics_body", inverse_inputs,
        [*at_heading_zero[:2], lam_world[0], lam_world[1], *in_world(N1_c, N2_c)],
        *inverse_names)

    # Loads and traction in the same form as the dynamic load model: the
    # caster takes the rest of eqs. (18)/(24)'s weight 2 N0; the rolling
    # resistance opposes forward rolling (s_i = 1).
    psi = ca.SX.sym("psi")
    N3_c = 2 * P.N0 * ca.cos(gamma) - N1_c - N2_c
    spin_acc = [at_constrained(ca.jtimes(ca.jtimes(a, q, dq), ca.vertcat(q, dq), ca.vertcat(dq, ddq)))
                for a in (alpha1, alpha2)]
    F_long1, F_long2, F_lat1, F_lat2, mu1, mu2 = traction(
        beta_s, lam_inv, u_inv, (N1_c, N2_c), (1, 1), spin_acc, P)
    full, full_body = world_and_body(
        "inverse_dynamics_full", [*inverse_inputs[:6], psi, params],
        [*inverse_outputs, N3_c, mu1, mu2, F_long1, F_long2, F_lat1, F_lat2], beta_s, uphill,
        keep_world=(4, 5))

    dnu_fwd = ca.solve(Mred, Bred @ u + fres - hred - gred)
    lam_fwd = multipliers(u, ca.substitute(lhs_c, dnu, dnu_fwd))
    forward = ca.Function(
        "forward_dynamics", [beta_s, dbeta, dalpha, M1, M2, gamma, params],
        in_world(dnu_fwd[0], dnu_fwd[1], lam_fwd[0], lam_fwd[1]),
        ["beta", "dbeta", "dalpha", "M1", "M2", "gamma", "params"],
        ["ddbeta", "ddalpha", "lam1", "lam2"])

    reduced = ca.Function("reduced", [beta_s, dbeta, dalpha, gamma, params],
                          in_world(Mred, hred, gred, Bred, fres),
                          ["beta", "dbeta", "dalpha", "gamma", "params"],
                          ["Mred", "hred", "gred", "Bred", "fres"])
    energy = ca.Function("energy", [beta_s, dbeta, dalpha, params], [at_constrained(E)],
                         ["beta", "dbeta", "dalpha", "params"], ["E"])
    lagrange = ca.Function("lagrange", [q, dq, ddq, M1, M2, lam1, lam2, gamma, params],
                           in_world(residual),
                           ["q", "dq", "ddq", "M1", "M2", "lam1", "lam2", "gamma", "params"],
                           ["residual"])
    constraints = ca.Function("constraints", [q, dq, params], [J @ dq],
                              ["q", "dq", "params"], ["J_dq"])
    return {"inverse_dynamics": inverse, "inverse_dynamics_body": inverse_body,
            "inverse_dynamics_full": full, "inverse_dynamics_full_body": full_body,
            "forward_dynamics": forward, "reduced": reduced,
            "energy": energy, "lagrange": lagrange, "constraints": constraints}

"""The dynamics with the wheel loads from the dynamics (the "dynamic" load model).

The same Lagrangian construction as ``dynamics.py`` (bodies, energy,
potential, constraints; equations by AD), with three differences
(docs/conventions.md, "Wheel loads"):

- the bracket angle ``psi`` is a fifth coordinate, ``q = (x_A, y_A, beta,
  alpha, psi)``, held by the caster's no-side-slip constraint (from which
  eqs. 4/9 follow) with its own multiplier; the caster is a point mass
  ``m3`` at its centre F, height ``r3``. With ``m3 = 0`` (the default)
  nothing in-plane depends on ``psi`` and the torques and multipliers are
  the paper model's up to the rolling resistance;
- the normal loads ``N1, N2, N3`` (``loads.normal_loads``) come from the
  balance of the whole robot at the motion's accelerations, the caster's at
  its actual contact below F;
- the rolling resistance opposes each wheel's rotation: the moment
  ``N_i f_i s_i`` with ``s_i = tanh(dalpha_i / eps)`` (``loads.ROLLING_EPS``),
  i.e. the normal force acts ``f_i s_i`` ahead of the contact, and it does
  so in the moment balance too.

The loads are affine in the accelerations and do not depend on the torques:
the inverse dynamics evaluates them from the motion, the forward dynamics
solves them with the accelerations in one linear system.
"""

from __future__ import annotations

import casadi as ca

from .dynamics import FULL_INPUTS, world_and_body
from .kinematics import wheel_spin_angles
from .layout import Layout
from .loads import normal_loads, rolling_sign, traction
from .symbols import e, e_perp, param_symbols

__all__ = ["build_dynamic_model"]

# Common subexpressions merged: the AD-built expressions repeat much (a third of the operations).
CSE = {"cse": True}


def build_dynamic_model(layout: Layout) -> dict[str, ca.Function]:
    """Named functions of the dynamic load model for one layout (``params`` last).

    Returns
    -------
    dict with
    ``inverse_dynamics(beta, dbeta, ddbeta, dalpha, ddalpha, gamma, psi, params)
    -> (M1, M2, lam1, lam2, N1, N2, N3, mu1, mu2, F_long1, F_long2, F_lat1,
    F_lat2)`` (N m, N, -, N) and ``inverse_dynamics_body`` (the same, written
    in the chassis frame; ``build_dynamics``, Notes);
    ``forward_dynamics(beta, dbeta, dalpha, M1, M2, gamma, psi, params) ->
    (ddbeta, ddalpha, lam1, lam2, N1, N2, N3)``;
    ``inverse_dynamics_signed(beta, ..., gamma, psi, signs, params)`` and its
    ``_body`` form: ``inverse_dynamics`` with the rolling-resistance sign
    factors ``signs = (s1, s2)`` given instead of ``tanh(dalpha_i / eps)``
    (e.g. functions of the path parameter only, which keeps the torques
    affine in the path acceleration and the squared path speed);
    ``loads(beta, dbeta, ddbeta, dalpha, ddalpha, gamma, psi, params) ->
    (N1, N2, N3)`` (N);
    ``energy(beta, dbeta, dalpha, psi, params) -> E`` (J), the caster's included;
    ``constraints(q, dq, params) -> J dq`` (3x1): the drive axle's two
    (eq. 12) and the caster's lateral velocity at F.
    ``psi`` is the bracket angle (rad, 0: trailing straight).
    """
    layout = Layout.parse(layout)
    params, P = param_symbols()
    sign, side = layout.sign, layout.wheel1_side

    q = ca.SX.sym("q", 5)       # x_A, y_A, beta, alpha, psi
    dq = ca.SX.sym("dq", 5)
    ddq = ca.SX.sym("ddq", 5)
    gamma = ca.SX.sym("gamma")
    uphill = ca.SX.sym("uphill", 2)  # up-slope direction in the plane; (1, 0) in the world
    M1, M2 = ca.SX.sym("M1"), ca.SX.sym("M2")
    x_A, y_A, beta, alpha, psi = ca.vertsplit(q)
    A = ca.vertcat(x_A, y_A)

    # Bodies: wheel centres B (1), C (2) at height r; chassis S at hS; caster F at r3.
    B = A + side * P.l1 * e_perp(beta)
    C = A - side * P.l1 * e_perp(beta)
    S = A + sign * P.l2 * e(beta)
    D = A + sign * P.l * e(beta)
    F = D - P.l4 * e(beta + sign * psi)  # eqs. (3), (8)
    caster_across = e_perp(beta + sign * psi)
    alpha1, alpha2 = wheel_spin_angles(layout, alpha, beta, P.l1 / P.r)
    x, dx = ca.vertcat(q, dq), ca.vertcat(dq, ddq)

    def velocity(expr):
        return ca.jtimes(expr, q, dq)

    def acceleration(expr):
        return ca.jtimes(velocity(expr), x, dx)

    dbeta_ = dq[2]
    rate1, rate2 = velocity(alpha1), velocity(alpha2)
    E = (0.5 * P.m1 * ca.sumsqr(velocity(B)) + 0.5 * P.m2 * ca.sumsqr(velocity(C))
         + 0.5 * P.m4 * ca.sumsqr(velocity(S)) + 0.5 * P.m3 * ca.sumsqr(velocity(F))
         + 0.5 * (P.Ix1 + P.Ix2 + P.Iz4) * dbeta_**2
         + 0.5 * P.Iz1 * rate1**2 + 0.5 * P.Iz2 * rate2**2)

    def height(point, z):  # above the horizontal: x up the slope, z along the plane normal
        return ca.dot(uphill, point) * ca.sin(gamma) + z * ca.cos(gamma)

    V = P.g * (P.m1 * height(B, P.r) + P.m2 * height(C, P.r) + P.m4 * height(S, P.hS)
               + P.m3 * height(F, P.r3))

    # Normal loads from the whole robot (loads.normal_loads): bodies where they are,
    # wheel spin about the axle (whose direction turns with beta), normal forces of
    # the drive wheels f_i s_i ahead of their contacts, the caster's below F.
    # The sign factors as symbols first: inverse_dynamics_signed takes them as inputs.
    signs = ca.SX.sym("signs", 2)
    s1, s2 = signs[0], signs[1]
    normal = ca.DM([0.0, 0.0, 1.0])
    axle = ca.vertcat(e_perp(beta), 0)  # positive spin: rolling forward (docs/conventions.md)
    bodies = [(P.m1, ca.vertcat(B, P.r)), (P.m2, ca.vertcat(C, P.r)),
              (P.m4, ca.vertcat(S, P.hS)), (P.m3, ca.vertcat(F, P.r3))]
    spins = [P.Ix1 * dbeta_ * normal + P.Iz1 * rate1 * axle,
             P.Ix2 * dbeta_ * normal + P.Iz2 * rate2 * axle,
             P.Iz4 * dbeta_ * normal]
    contacts = [B + P.f1 * s1 * e(beta), C + P.f2 * s2 * e(beta), F]
    loads = normal_loads(q, dq, ddq, bodies, spins, contacts, gamma, uphill, P.g)
    N1, N2, N3 = loads[0], loads[1], loads[2]

    # Virtual work of the drive torques and the rolling resistance (eqs. 17/23, signed).
    tau = (ca.gradient(alpha1, q) * (M1 - N1 * P.f1 * s1)
           + ca.gradient(alpha2, q) * (M2 - N2 * P.f2 * s2))

    # No slip: A moves along e(beta) at r*dalpha (eqs. 1, 12, 14); F has no side velocity.
    constraint = ca.vertcat(velocity(A) - P.r * dq[3] * e(beta),
                            ca.dot(velocity(F), caster_across))
    J = ca.jacobian(constraint, dq)

    dE_ddq = ca.gradient(E, dq)
    lhs = (ca.jacobian(dE_ddq, dq) @ ddq + ca.jacobian(dE_ddq, q) @ dq
           - ca.gradient(E, q) + ca.gradient(V, q))

    # Constrained motion: dq = G nu, with dpsi from the caster's constraint.
    beta_s, psi_s, dbeta, dalpha, ddbeta, ddalpha = (
        ca.SX.sym(n) for n in ("beta", "psi", "dbeta", "dalpha", "ddbeta", "ddalpha"))
    nu, dnu = ca.vertcat(dbeta, dalpha), ca.vertcat(ddbeta, ddalpha)
    dpsi = ca.SX.sym("dpsi")
    moving = ca.vertcat(P.r * dalpha * e(beta), dbeta, dalpha, dpsi)
    side_slip = ca.substitute(constraint[2], dq, moving)
    dpsi_of_nu = -ca.substitute(side_slip, dpsi, 0) / ca.jacobian(side_slip, dpsi)
    G_q = ca.jacobian(ca.substitute(moving, dpsi, dpsi_of_nu), nu)  # J G = 0
    q_c = ca.vertcat(0, 0, beta_s, 0, psi_s)  # x_A, y_A, alpha are cyclic
    G = ca.substitute(G_q, q, q_c)
    dq_c = G @ nu
    ddq_c = ca.substitute(G_q @ dnu + ca.jacobian(G_q @ nu, q) @ dq_c, q, q_c)

    def at_constrained(*exprs):
        return ca.substitute(list(exprs), [q, dq, ddq], [q_c, dq_c, ddq_c])

    u = ca.vertcat(M1, M2)
    lhs_c, tau_c, J_c = at_constrained(lhs, tau, J)
    reduced = G.T @ (lhs_c - tau_c)  # affine in u and in dnu (the loads are affine in dnu)

    def multipliers(residual_value):
        return ca.solve(J_c @ J_c.T, J_c @ residual_value)

    u_inv = ca.solve(ca.jacobian(reduced, u), -ca.substitute(reduced, u, ca.DM.zeros(2)))
    lam_inv = multipliers(ca.substitute(lhs_c - tau_c, u, u_inv))
    N_c = at_constrained(N1, N2, N3)
    signs_c = at_constrained(rolling_sign(rate1), rolling_sign(rate2))
    spin_acc = at_constrained(acceleration(alpha1), acceleration(alpha2))
    F_long1, F_long2, F_lat1, F_lat2, mu1, mu2 = traction(
        beta_s, lam_inv[:2], u_inv, N_c[:2], (s1, s2), spin_acc, P)

    inputs = [beta_s, dbeta, ddbeta, dalpha, ddalpha, gamma, psi_s, params]
    signed_outputs = [u_inv[0], u_inv[1], lam_inv[0], lam_inv[1], *N_c,
                      mu1, mu2, F_long1, F_long2, F_lat1, F_lat2]
    signed, signed_body = world_and_body(
        "inverse_dynamics_signed", [*inputs[:7], signs, params], signed_outputs, beta_s, uphill,
        options=CSE, names=(*FULL_INPUTS[:7], "signs", "params"))
    outputs = ca.substitute(signed_outputs, [signs], [ca.vertcat(*signs_c)])
    N_c = ca.substitute(N_c, [signs], [ca.vertcat(*signs_c)])
    inverse, inverse_body = world_and_body("inverse_dynamics", inputs, outputs, beta_s, uphill,
                                           options=CSE)
    world = ca.DM([1.0, 0.0])

    def in_world(*exprs):
        return [ca.substitute(v, uphill, world) for v in exprs]

    loads_function = ca.Function("loads", inputs, in_world(*N_c), list(FULL_INPUTS),
                                 ["N1", "N2", "N3"], CSE)

    # Forward: the same reduced equations, solved for dnu with u given.
    reduced, lhs_c, tau_c = ca.substitute([reduced, lhs_c, tau_c], [signs], [ca.vertcat(*signs_c)])
    dnu_fwd = ca.solve(ca.jacobian(reduced, dnu), -ca.substitute(reduced, dnu, ca.DM.zeros(2)))

    def at_forward(expr):
        return ca.substitute(expr, dnu, dnu_fwd)

    lam_fwd = at_forward(multipliers(lhs_c - tau_c))
    forward_inputs = [beta_s, dbeta, dalpha, M1, M2, gamma, psi_s, params]
    forward = ca.Function(
        "forward_dynamics", forward_inputs,
        in_world(dnu_fwd[0], dnu_fwd[1], lam_fwd[0], lam_fwd[1], *(at_forward(n) for n in N_c)),
        ["beta", "dbeta", "dalpha", "M1", "M2", "gamma", "psi", "params"],
        ["ddbeta", "ddalpha", "lam1", "lam2", "N1", "N2", "N3"], CSE)

    energy = ca.Function("energy", [beta_s, dbeta, dalpha, psi_s, params], at_constrained(E),
                         ["beta", "dbeta", "dalpha", "psi", "params"], ["E"])
    constraints = ca.Function("constraints", [q, dq, params], [J @ dq],
                              ["q", "dq", "params"], ["J_dq"])
    return {"inverse_dynamics": inverse, "inverse_dynamics_body": inverse_body,
            "inverse_dynamics_full": inverse, "inverse_dynamics_full_body": inverse_body,
            "inverse_dynamics_signed": signed, "inverse_dynamics_signed_body": signed_body,
            "forward_dynamics": forward, "loads": loads_function,
            "energy": energy, "constraints": constraints}

"""Kinematics of both layouts, Noga eqs. (1)-(10), as named CasADi functions.

Conventions (docs/conventions.md): ``A`` is the axle midpoint, ``beta`` the heading in the
direction of travel, ``psi`` the bracket angle to the chassis axis. The
dragging system has ``D``, ``S`` behind ``A`` and wheel 1 on the right; the
propelling system has them ahead and wheel 1 on the left.
"""

from __future__ import annotations

import casadi as ca

from .layout import Layout
from .symbols import e, e_perp, param_symbols

__all__ = ["build_kinematics", "wheel_spin_angles"]


def wheel_spin_angles(layout: Layout, alpha, beta, h1):
    """Spin angles of wheels 1 and 2 from the formative wheel ``alpha``.

    From eqs. (5)/(10) with ``v_A = r*dalpha`` and eq. (6): wheel 1 on the
    right (dragging) turns faster when the robot turns left.
    """
    s = layout.wheel1_side  # +1: wheel 1 on the left
    return alpha - s * h1 * beta, alpha + s * h1 * beta


def build_kinematics(layout: Layout) -> dict[str, ca.Function]:
    """Named functions ``points`` and ``rates`` for one layout.

    ``points(x_A, y_A, beta, psi, d, params) -> (A, B, C, D, F, S, H)``, each 2x1 (m):
    wheel centres ``B`` (wheel 1) and ``C`` (wheel 2), bracket joint ``D``,
    caster centre ``F`` (eqs. 3/8), centre of mass ``S``, tracked point
    ``H = A + d e(beta)``.

    ``rates(beta, dbeta, v_A, psi, params) -> (dpsi, dalpha1, dalpha2, dalpha3, dalpha)``
    (rad/s): eqs. (4)/(9), (5)/(10) and (6).
    """
    layout = Layout.parse(layout)
    params, P = param_symbols()
    x_A, y_A, beta, psi, d = (ca.SX.sym(n) for n in ("x_A", "y_A", "beta", "psi", "d"))
    sign, side = layout.sign, layout.wheel1_side
    A = ca.vertcat(x_A, y_A)
    B = A + side * P.l1 * e_perp(beta)
    C = A - side * P.l1 * e_perp(beta)
    D = A + sign * P.l * e(beta)
    F = D - P.l4 * e(beta + sign * psi)  # eqs. (3), (8)
    S = A + sign * P.l2 * e(beta)
    H = A + d * e(beta)
    points = ca.Function("points", [x_A, y_A, beta, psi, d, params], [A, B, C, D, F, S, H],
                         ["x_A", "y_A", "beta", "psi", "d", "params"],
                         ["A", "B", "C", "D", "F", "S", "H"])

    dbeta, v_A = ca.SX.sym("dbeta"), ca.SX.sym("v_A")
    if layout is Layout.DRAGGING:
        dpsi = (dbeta * (P.l * ca.cos(psi) + P.l4) - v_A * ca.sin(psi)) / P.l4  # eq. (4)
    else:
        dpsi = (dbeta * (P.l * ca.cos(psi) - P.l4) - v_A * ca.sin(psi)) / P.l4  # eq. (9)
    dalpha1 = v_A / P.r - side * dbeta * P.l1 / P.r  # eqs. (5), (10)
    dalpha2 = v_A / P.r + side * dbeta * P.l1 / P.r
    dalpha3 = v_A / P.r3 * ca.cos(psi) + dbeta * P.l / P.r3 * ca.sin(psi)
    dalpha = 0.5 * (dalpha1 + dalpha2)  # eq. (6)
    rates = ca.Function("rates", [beta, dbeta, v_A, psi, params],
                        [dpsi, dalpha1, dalpha2, dalpha3, dalpha],
                        ["beta", "dbeta", "v_A", "psi", "params"],
                        ["dpsi", "dalpha1", "dalpha2", "dalpha3", "dalpha"])
    return {"points": points, "rates": rates}

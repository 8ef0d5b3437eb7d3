"""The paper's printed equations of motion, eqs. (19) and (25), verbatim.

They exist to audit the derived model (``dynamics.py``), never as the model.
Typed as printed, with the misprint of eq. (19), third line, read as
``N2 f2`` (docs/conventions.md). They hold for the symmetric robot only
(``m1 = m2``, ``Iz1 = Iz2``, ``Ix1 = Ix2``, ``f1 = f2``). The first two lines
define ``lambda1, lambda2``; the fourth has the multipliers eliminated.
"""

from __future__ import annotations

import casadi as ca

from ..model.dynamics import wheel_loads
from ..model.layout import Layout
from ..model.symbols import param_symbols

__all__ = ["build_paper_residuals"]


def build_paper_residuals(layout: Layout) -> ca.Function:
    """``paper_residuals(beta, dbeta, ddbeta, dalpha, ddalpha, gamma, M1, M2, lam1, lam2, params)
    -> residual`` (4x1; N, N, N m, N m): left minus right side of eq. (19)
    (dragging) or eq. (25) (propelling), line by line.

    The wheel loads are eqs. (18)/(24).
    """
    layout = Layout.parse(layout)
    params, P = param_symbols()
    names = ("beta", "dbeta", "ddbeta", "dalpha", "ddalpha", "gamma", "M1", "M2", "lam1", "lam2")
    b, db, ddb, da, dda, gamma, M1, M2, lam1, lam2 = (ca.SX.sym(n) for n in names)
    m1, m2, m4, r, l1, l2 = P.m1, P.m2, P.m4, P.r, P.l1, P.l2
    Ix1, Iz1, Iz4, f1, f2, g = P.Ix1, P.Iz1, P.Iz4, P.f1, P.f2, P.g
    h1 = l1 / r
    sin, cos = ca.sin, ca.cos
    N1, N2 = _printed_loads(layout, b, gamma, P)
    inertia = 2 * m1 * l1**2 + m4 * l2**2 + 2 * Ix1 + 2 * Iz1 * h1**2 + Iz4
    if layout is Layout.DRAGGING:  # eq. (19)
        res = ca.vertcat(
            m4 * l2 * ddb * sin(b) + (2 * m1 + m4) * r * dda * cos(b) + m4 * l2 * db**2 * cos(b)
            - (2 * m1 + m4) * r * da * db * sin(b) + (m1 + m2 + m4) * g * sin(gamma) - lam1,
            -m4 * l2 * ddb * cos(b) + (2 * m1 + m4) * r * dda * sin(b) + m4 * l2 * db**2 * sin(b)
            + (2 * m1 + m4) * r * da * db * cos(b) - lam2,
            inertia * ddb - m4 * l2 * r * da * db + m4 * g * l2 * sin(gamma) * sin(b)
            - (M1 - M2 - N1 * f1 + N2 * f2) * h1,
            (2 * m1 + m4 + 2 / r**2 * Iz1) * r**2 * dda + m4 * l2 * r * db**2
            + (m1 + m2 + m4) * g * r * sin(gamma) * cos(b) - (M1 + M2 - N1 * f1 - N2 * f2))
    else:  # eq. (25)
        res = ca.vertcat(
            -m4 * l2 * ddb * sin(b) + (2 * m1 + m4) * r * dda * cos(b) - m4 * l2 * db**2 * cos(b)
            - (2 * m1 + m4) * r * da * db * sin(b) + (m1 + m2 + m4) * g * sin(gamma) - lam1,
            m4 * l2 * ddb * cos(b) + (2 * m1 + m4) * r * dda * sin(b) - m4 * l2 * db**2 * sin(b)
            + (2 * m1 + m4) * r * da * db * cos(b) - lam2,
            inertia * ddb + m4 * l2 * r * da * db - m4 * g * l2 * sin(gamma) * sin(b)
            - (-M1 + M2 + N1 * f1 - N2 * f2) * h1,
            (2 * m1 + m4 + 2 / r**2 * Iz1) * r**2 * dda - m4 * l2 * r * db**2
            + (m1 + m2 + m4) * g * r * sin(gamma) * cos(b) - (M1 + M2 - N1 * f1 - N2 * f2))
    return ca.Function("paper_residuals", [b, db, ddb, da, dda, gamma, M1, M2, lam1, lam2, params],
                       [res], [*names, "params"], ["residual"])


def _printed_loads(layout, b, gamma, P):
    """Eqs. (18)/(24) as printed (a second, literal transcription)."""
    N0, l, l1, l2, hS = P.N0, P.l, P.l1, P.l2, P.hS
    sin, cos = ca.sin, ca.cos
    s = -1 if layout is Layout.DRAGGING else 1
    N1 = N0 * ((1 - l2 / l) * cos(gamma) + s * hS * sin(gamma) * (sin(b) / l1 + cos(b) / l))
    N2 = N0 * ((1 - l2 / l) * cos(gamma) - s * hS * sin(gamma) * (sin(b) / l1 - cos(b) / l))
    return N1, N2


# wheel_loads is imported for callers that compare the two transcriptions.
_ = wheel_loads

"""Normal loads, rolling resistance and traction of the drive wheels.

Two load models (docs/conventions.md, "Wheel loads"):

- ``"paper"``: eqs. (18)/(24) as printed, ``paper_wheel_loads``: the weight
  ``2 N0`` at S, the caster at D, no load transfer from accelerations; the
  rolling resistance ``N_i f_i`` always opposes forward rolling.
- ``"dynamic"``: ``normal_loads``, the balance of the forces normal to the
  plane and of the moments about the two in-plane axes for the whole robot,
  with each body's weight and inertial force where it is and the rate of
  change of the wheels' angular momentum; the rolling resistance opposes
  each wheel's rotation, ``rolling_sign``.

``traction`` splits the drive axle's ground force between the two wheels and
gives the friction each wheel needs.
"""

from __future__ import annotations

import casadi as ca

from .layout import Layout
from .symbols import e, e_perp

__all__ = ["LOAD_MODELS", "ROLLING_EPS", "parse_load_model", "paper_wheel_loads", "rolling_sign",
           "normal_loads", "traction"]

# The load models a ``Robot`` accepts (``wheel_loads``).
LOAD_MODELS = ("paper", "dynamic")

ROLLING_EPS = 0.01
"""Smoothing rate of the rolling-resistance sign (rad/s): ``tanh(dalpha_i / eps)``.

A wheel rim speed of ``r eps = 0.8 mm/s``. Where ``|dalpha_i| >= 10 eps`` the
smoothed sign differs from the sign by less than ``2 exp(-20) = 4e-9``; below,
the rolling-resistance moment is ``N_i f_i`` times a factor in ``(-1, 1)``
instead of a jump (a wheel at rest feels none).
"""


def parse_load_model(value: str) -> str:
    """``"paper"`` or ``"dynamic"``; anything else is a ValueError naming ``wheel_loads``."""
    if isinstance(value, str) and value.strip().lower() in LOAD_MODELS:
        return value.strip().lower()
    raise ValueError(f"wheel_loads must be one of {LOAD_MODELS}, got {value!r}")


def paper_wheel_loads(layout: Layout, beta, gamma, P, uphill=(1.0, 0.0)):
    """Axial loads ``N1, N2`` (N), eqs. (18)/(24), as printed.

    Static load sharing between the wheels and the caster, plus the transfer
    caused by the in-plane weight component acting at height ``hS``:
    sideways over the track ``2*l1`` and lengthwise over the base ``l``.
    ``uphill`` is the up-slope direction in the plane (``x``, docs/conventions.md).
    """
    sign, side = layout.sign, layout.wheel1_side
    uphill = ca.vertcat(*uphill) if isinstance(uphill, tuple) else uphill
    lateral = -ca.sin(gamma) * ca.dot(uphill, e_perp(beta))  # weight component to the left / W
    lengthwise = -ca.sin(gamma) * ca.dot(uphill, e(beta))    # weight component ahead / W
    base = (1 - P.l2 / P.l) * ca.cos(gamma)
    # Load moves to the downhill side; a backward pull moves it to the rear,
    # which is the caster end for dragging (sign = -1), the axle for propelling.
    shift_long = -sign * lengthwise / P.l
    N1 = P.N0 * (base + P.hS * (side * lateral / P.l1 + shift_long))
    N2 = P.N0 * (base + P.hS * (-side * lateral / P.l1 + shift_long))
    return N1, N2


def rolling_sign(rate, eps: float = ROLLING_EPS):
    """Smoothed sign of a wheel's spin rate, ``tanh(rate / eps)`` (rate in rad/s)."""
    return ca.tanh(rate / eps)


def normal_loads(q, dq, ddq, bodies, spins, contacts, gamma, uphill, g):
    """Normal forces at three contacts from the whole robot's balance (N), 3x1.

    Parameters
    ----------
    q, dq, ddq : SX column
        Generalised coordinates and their first two time derivatives; every
        expression below is a function of ``q`` (positions) or ``(q, dq)``
        (angular momenta), differentiated along ``dq``, ``ddq`` by AD.
    bodies : sequence of (mass, point)
        Mass (kg) and centre of mass (3x1, m; in-plane ``x, y`` and the
        height ``z`` above the plane) of each body.
    spins : sequence of SX 3x1
        Angular momentum of each rigid body about its own centre of mass
        (kg m^2/s).
    contacts : sequence of three SX 2x1
        Points of the plane (``z = 0``) where the normal forces act, offset
        for rolling resistance (m).
    gamma, uphill, g
        Inclination (rad), up-slope direction in the plane (2x1), gravity
        (m/s^2).

    Notes
    -----
    With the angular momentum about a point O fixed in the plane,
    ``L = sum(p_k x m_k dp_k/dt) + sum(H_k)``, Euler's law
    ``dL/dt = sum(r x F)`` has in-plane components in which only the normal
    forces and the weights appear: the in-plane contact forces act in the
    plane ``z = 0`` through O, so their moment about O is normal to the
    plane. With the normal force balance, three linear equations in
    ``N1, N2, N3``; they are solvable while the contacts are not collinear.
    """
    x, dx = ca.vertcat(q, dq), ca.vertcat(dq, ddq)
    g_vec = -g * ca.vertcat(ca.sin(gamma) * uphill[0], ca.sin(gamma) * uphill[1], ca.cos(gamma))
    L = sum(m * ca.cross(p, ca.jtimes(p, q, dq)) for m, p in bodies) + sum(spins)
    dL = ca.jtimes(L, x, dx)
    # Normal force balance: sum N + sum m g_z = sum m a_z (a_z by AD; zero here).
    vertical = sum(m * (ca.jtimes(ca.jtimes(p, q, dq), x, dx)[2] - g_vec[2]) for m, p in bodies)
    weight_moment = sum(ca.cross(p, m * g_vec) for m, p in bodies)
    # Moment of N z at (c_x, c_y, 0): N (c_y, -c_x, 0).
    matrix = ca.vertcat(ca.horzcat(*[1 for _ in contacts]),
                        ca.horzcat(*[c[1] for c in contacts]),
                        ca.horzcat(*[-c[0] for c in contacts]))
    rhs = ca.vertcat(vertical, dL[0] - weight_moment[0], dL[1] - weight_moment[1])
    return ca.solve(matrix, rhs)


def traction(beta, lam, M, N, resistance, spin_acc, P):
    """In-plane ground force on each drive wheel and the friction it needs.

    Parameters
    ----------
    beta : heading (rad).
    lam : SX 2x1, the constraint reaction, the ground force on the drive axle (N).
    M : (M1, M2) drive torques (N m).
    N : (N1, N2) normal loads (N).
    resistance : (s1, s2) the sign factor of each wheel's rolling resistance.
    spin_acc : (ddalpha1, ddalpha2) spin accelerations (rad/s^2).
    P : parameter namespace (``r, f1, f2, Iz1, Iz2``).

    Returns
    -------
    F_long1, F_long2, F_lat1, F_lat2, mu1, mu2
        Ground force on wheel i along the heading and across it (N); the
        friction coefficient it needs, ``|F_i| / N_i`` (negative where
        ``N_i < 0``: the wheel would lift, no friction can hold it).

    Notes
    -----
    Longitudinal: the wheel's spin equation about its axle,
    ``Iz_i ddalpha_i = M_i - N_i f_i s_i - r F_long_i``. Lateral: the axle
    carries ``lam . e_perp(beta)`` across the heading; the two wheels on one
    rigid axle share it in proportion to their normal loads, the split of a
    Coulomb contact at impending slip (equal ``|F_lat_i| / N_i``).
    """
    f, Iz = (P.f1, P.f2), (P.Iz1, P.Iz2)
    F_long = [(M[i] - N[i] * f[i] * resistance[i] - Iz[i] * spin_acc[i]) / P.r for i in range(2)]
    across = ca.dot(lam, e_perp(beta))
    F_lat = [N[i] / (N[0] + N[1]) * across for i in range(2)]
    mu = [ca.sqrt(F_long[i] ** 2 + F_lat[i] ** 2) / N[i] for i in range(2)]
    return (*F_long, *F_lat, *mu)

"""Tests of ``twr_opt.model.kinematics``: the points and rates of eqs. (1)-(10).

References
----------
- Geometry (docs/conventions.md): distances ``|AD| = l``, ``|DF| = l4``, ``|AS| = l2``,
  track ``|BC| = 2 l1``, ``H = A + d e(beta)``; D and S behind A for the
  dragging system, ahead for the propelling one; wheel 1 on the right
  (dragging) or left (propelling). Eqs. (3)/(8) typed in numpy.
- Rolling without slipping, applied to velocities obtained by automatic
  differentiation of the ``points`` function along the motion
  ``(dx_A, dy_A) = v_A e(beta)`` (eqs. 1):

  * a drive wheel's centre moves along the heading at ``r`` times its spin
    rate and has no lateral velocity (checks eqs. 5/10);
  * the caster centre F has no velocity across its heading
    ``beta -/+ psi`` (checks eqs. 4/9) and moves along it at ``r3 dalpha3``;
  * the formative wheel: ``dalpha = (dalpha1 + dalpha2)/2 = v_A/r`` (eq. 6).

Random states: 300 per layout, ``beta`` and ``psi`` over the full circle.
Tolerances: the quantities are O(1) m/s evaluated in double precision by a
few dozen operations, so 1e-12 absolute is about 1e4 ulp.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from twr_opt.model.kinematics import build_kinematics, wheel_spin_angles
from twr_opt.model.layout import Layout
from twr_opt.model.params import RobotParams
from twr_opt.model.robot import Robot

N = 300
ATOL = 1e-12
LAYOUTS = list(Layout)


@pytest.fixture(scope="module")
def params():
    # Not the table: distinct lengths make a swapped l, l2, l4 visible.
    return RobotParams.paper(l=0.25, l1=0.17, l2=0.06, l4=0.031, r=0.09, r3=0.04)


def states(n, seed):
    rng = np.random.default_rng(seed)
    return dict(x_A=rng.uniform(-2, 2, n), y_A=rng.uniform(-2, 2, n),
                beta=rng.uniform(-np.pi, np.pi, n), psi=rng.uniform(-np.pi, np.pi, n),
                dbeta=rng.uniform(-3, 3, n), v_A=rng.uniform(-0.8, 0.8, n),
                d=rng.uniform(0.05, 0.4, n))


def e(theta):
    return np.array([np.cos(theta), np.sin(theta)])


def e_perp(theta):
    return np.array([-np.sin(theta), np.cos(theta)])


def call_mapped(function, n, *args):
    """Evaluate ``function`` at ``n`` samples; the last input (params) is shared."""
    fmap = function.map(function.name(), "serial", n, [function.n_in() - 1], [])
    rows = [np.broadcast_to(np.asarray(a, dtype=float), (n,))[None, :] for a in args[:-1]]
    out = fmap(*rows, args[-1])
    out = out if isinstance(out, (list, tuple)) else [out]
    return [np.asarray(o) for o in out]


def points_np(function, s, params):
    """Points A, B, C, D, F, S, H as arrays of shape (2, n)."""
    return call_mapped(function, N, s["x_A"], s["y_A"], s["beta"], s["psi"], s["d"], params.vector())


def rates_np(function, s, params, v_A=None):
    out = call_mapped(function, N, s["beta"], s["dbeta"], s["v_A"] if v_A is None else v_A,
                      s["psi"], params.vector())
    return dict(zip(("dpsi", "dalpha1", "dalpha2", "dalpha3", "dalpha"), (o.ravel() for o in out),
                    strict=True))


def point_velocity_function(layout, index):
    """Velocity of point ``index`` of ``points`` by AD along (dx_A, dy_A, dbeta, dpsi).

    ``vel(x_A, y_A, beta, psi, dx_A, dy_A, dbeta, dpsi, params) -> 2x1``.
    """
    points = build_kinematics(layout)["points"]
    q = ca.SX.sym("q", 4)     # x_A, y_A, beta, psi
    dq = ca.SX.sym("dq", 4)
    params = ca.SX.sym("params", points.sparsity_in(5).numel())
    position = points(q[0], q[1], q[2], q[3], 0, params)[index]
    velocity = ca.jtimes(position, q, dq)
    return ca.Function("vel", [q[0], q[1], q[2], q[3], dq[0], dq[1], dq[2], dq[3], params],
                       [velocity])


@pytest.mark.parametrize("layout", LAYOUTS)
def test_geometry(layout, params):
    s = states(N, 1)
    A, B, C, D, F, S, H = points_np(build_kinematics(layout)["points"], s, params)
    b, psi = s["beta"], s["psi"]
    ahead = 1 if layout is Layout.PROPELLING else -1
    wheel1_left = 1 if layout is Layout.PROPELLING else -1
    np.testing.assert_allclose(A, np.vstack([s["x_A"], s["y_A"]]), atol=ATOL)
    # Wheels: B (wheel 1) on the stated side, track 2 l1, axle through A normal to the heading.
    np.testing.assert_allclose(np.sum((B - A) * e_perp(b), axis=0), wheel1_left * params.l1, atol=ATOL)
    np.testing.assert_allclose(np.sum((C - A) * e_perp(b), axis=0), -wheel1_left * params.l1, atol=ATOL)
    np.testing.assert_allclose(np.sum((B - A) * e(b), axis=0), 0, atol=ATOL)
    np.testing.assert_allclose(np.linalg.norm(B - C, axis=0), 2 * params.l1, atol=ATOL)
    # D, S on the chassis axis, behind (dragging) or ahead (propelling).
    np.testing.assert_allclose(D - A, ahead * params.l * e(b), atol=ATOL)
    np.testing.assert_allclose(S - A, ahead * params.l2 * e(b), atol=ATOL)
    np.testing.assert_allclose(np.linalg.norm(F - D, axis=0), params.l4, atol=ATOL)
    # H ahead of A in the direction of travel for both layouts.
    np.testing.assert_allclose(H - A, s["d"] * e(b), atol=ATOL)
    # Eqs. (3) and (8), as printed.
    if layout is Layout.DRAGGING:
        x_F = s["x_A"] - params.l * np.cos(b) - params.l4 * np.cos(b - psi)
        y_F = s["y_A"] - params.l * np.sin(b) - params.l4 * np.sin(b - psi)
    else:
        x_F = s["x_A"] + params.l * np.cos(b) - params.l4 * np.cos(b + psi)
        y_F = s["y_A"] + params.l * np.sin(b) - params.l4 * np.sin(b + psi)
    np.testing.assert_allclose(F, np.vstack([x_F, y_F]), atol=ATOL)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_printed_rates(layout, params):
    """Eqs. (4)/(9), (5)/(10), (6) typed as printed, against the ``rates`` function."""
    s = states(N, 2)
    got = rates_np(build_kinematics(layout)["rates"], s, params)
    b, db, v, psi = s["beta"], s["dbeta"], s["v_A"], s["psi"]
    p = params
    if layout is Layout.DRAGGING:
        dpsi = (db * (p.l * np.cos(psi) + p.l4) - v * np.sin(psi)) / p.l4      # eq. (4)
        da1, da2 = v / p.r + db * p.l1 / p.r, v / p.r - db * p.l1 / p.r         # eq. (5)
    else:
        dpsi = (db * (p.l * np.cos(psi) - p.l4) - v * np.sin(psi)) / p.l4      # eq. (9)
        da1, da2 = v / p.r - db * p.l1 / p.r, v / p.r + db * p.l1 / p.r         # eq. (10)
    da3 = v / p.r3 * np.cos(psi) + db * p.l / p.r3 * np.sin(psi)
    np.testing.assert_allclose(got["dpsi"], dpsi, rtol=1e-13, atol=ATOL)
    np.testing.assert_allclose(got["dalpha1"], da1, rtol=1e-13, atol=ATOL)
    np.testing.assert_allclose(got["dalpha2"], da2, rtol=1e-13, atol=ATOL)
    np.testing.assert_allclose(got["dalpha3"], da3, rtol=1e-13, atol=ATOL)
    np.testing.assert_allclose(got["dalpha"], 0.5 * (da1 + da2), rtol=1e-13, atol=ATOL)  # eq. (6)
    np.testing.assert_allclose(got["dalpha"], v / p.r, rtol=1e-13, atol=ATOL)
    # b does not enter the rates: rotating the whole motion changes nothing.
    shifted = rates_np(build_kinematics(layout)["rates"], s | {"beta": b + 1.0}, params)
    for key in got:
        np.testing.assert_allclose(shifted[key], got[key], atol=ATOL)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_drive_wheels_roll_without_slipping(layout, params):
    """Eqs. (5)/(10) against the AD velocities of the wheel centres B, C."""
    s = states(N, 3)
    rates = rates_np(build_kinematics(layout)["rates"], s, params)
    b = s["beta"]
    dx, dy = s["v_A"] * np.cos(b), s["v_A"] * np.sin(b)
    for index, spin in ((1, rates["dalpha1"]), (2, rates["dalpha2"])):
        vel = call_mapped(point_velocity_function(layout, index), N, s["x_A"], s["y_A"], b, s["psi"],
                          dx, dy, s["dbeta"], rates["dpsi"], params.vector())[0]
        along = np.sum(vel * e(b), axis=0)
        lateral = np.sum(vel * e_perp(b), axis=0)
        np.testing.assert_allclose(along, params.r * spin, atol=ATOL)
        np.testing.assert_allclose(lateral, 0.0, atol=ATOL)
        # The other wheel's rate does not fit (dbeta != 0 at these states).
        other = rates["dalpha2"] if index == 1 else rates["dalpha1"]
        assert np.max(np.abs(along - params.r * other)) > 1e-3


@pytest.mark.parametrize("layout", LAYOUTS)
def test_caster_has_no_side_slip(layout, params):
    """Eqs. (4)/(9): F moves along its heading beta -/+ psi, at r3 dalpha3."""
    s = states(N, 4)
    rates = rates_np(build_kinematics(layout)["rates"], s, params)
    b, psi = s["beta"], s["psi"]
    heading = b - psi if layout is Layout.DRAGGING else b + psi
    dx, dy = s["v_A"] * np.cos(b), s["v_A"] * np.sin(b)
    vel_F = point_velocity_function(layout, 4)

    def velocity(dpsi):
        return call_mapped(vel_F, N, s["x_A"], s["y_A"], b, psi, dx, dy, s["dbeta"], dpsi,
                           params.vector())[0]

    v = velocity(rates["dpsi"])
    np.testing.assert_allclose(np.sum(v * e_perp(heading), axis=0), 0.0, atol=ATOL)
    np.testing.assert_allclose(np.sum(v * e(heading), axis=0), params.r3 * rates["dalpha3"], atol=ATOL)
    # A wrong bracket rate leaves a lateral velocity l4 * (error) at F.
    error = 0.1
    lateral = np.sum(velocity(rates["dpsi"] + error) * e_perp(heading), axis=0)
    np.testing.assert_allclose(np.abs(lateral), params.l4 * error, rtol=1e-10)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_straight_line_keeps_bracket_still(layout, params):
    """The paper (§6.1): on a straight line dbeta = dpsi = 0 (with psi = 0)."""
    s = states(N, 5) | {"dbeta": np.zeros(N), "psi": np.zeros(N)}
    rates = rates_np(build_kinematics(layout)["rates"], s, params)
    np.testing.assert_allclose(rates["dpsi"], 0.0, atol=ATOL)
    np.testing.assert_allclose(rates["dalpha1"], rates["dalpha2"], atol=ATOL)
    np.testing.assert_allclose(rates["dalpha3"], s["v_A"] / params.r3, atol=ATOL)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_wheel_spin_angles_integrate_rates(layout, params):
    """``wheel_spin_angles`` differentiated along the motion gives eqs. (5)/(10)."""
    alpha, beta, dalpha, dbeta = (ca.SX.sym(n) for n in ("alpha", "beta", "dalpha", "dbeta"))
    a1, a2 = wheel_spin_angles(Layout.parse(layout), alpha, beta, params.h1)
    q, dq = ca.vertcat(alpha, beta), ca.vertcat(dalpha, dbeta)
    f = ca.Function("f", [alpha, beta, dalpha, dbeta], [ca.jtimes(a1, q, dq), ca.jtimes(a2, q, dq),
                                                        (a1 + a2) / 2])
    rates = build_kinematics(layout)["rates"]
    rng = np.random.default_rng(6)
    for _ in range(20):
        al, be, da, db = rng.uniform(-3, 3, 4)
        da1, da2, mean = (float(x) for x in f(al, be, da, db))
        ref = rates(be, db, params.r * da, 0.3, params.vector())
        assert da1 == pytest.approx(float(ref[1]), abs=ATOL)
        assert da2 == pytest.approx(float(ref[2]), abs=ATOL)
        assert mean == pytest.approx(al, abs=ATOL)  # eq. (6) for the angles


@pytest.mark.parametrize("layout", LAYOUTS)
def test_robot_rates_match_function(layout, params):
    s = states(N, 7)
    robot = Robot(params, layout)
    got = robot.rates(s["beta"], s["dbeta"], s["v_A"], s["psi"])
    ref = rates_np(build_kinematics(layout)["rates"], s, params)
    for key, value in ref.items():
        np.testing.assert_allclose(got[key], value, rtol=1e-13, atol=ATOL)

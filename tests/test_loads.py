"""Tests of the dynamic load model (``twr_opt.model.loads``, ``dynamic_model``) and of traction.

References, none of them the implementation:

- a hand-written numpy Newton-Euler formulation of the whole robot
  (``newton_euler_np``): body accelerations from rigid-body kinematics
  typed here (no AD), the caster's rate from "no side velocity at F", the
  wheels' angular momentum ``Ix dbeta z + Iz dalpha_i axle`` differentiated
  by hand (gyroscopic term included); normal loads from the force and
  moment balance, the drive wheels' ground forces from the in-plane force
  balance and the yaw balance, the torques from each wheel's spin equation;
- closed forms typed by hand: the statics at rest on the slope, the load
  transfer of a constant acceleration on a straight line;
- physical identities: the normal loads carry the weight, the wheels' ground
  forces add up to lambda, the power balance of the torques;
- the paper model's outputs as they were before the dynamic model existed
  (numbers recorded from the previous implementation).

Random states as in ``test_dynamics``; ``psi`` over +-1 rad. Loads and forces
are compared relative to the total weight (N), torques to 1 N m.
"""

from __future__ import annotations

import numpy as np
import pytest

from twr_opt.model.layout import Layout
from twr_opt.model.loads import ROLLING_EPS
from twr_opt.model.params import RobotParams
from twr_opt.model.robot import Robot, model_functions

LAYOUTS = list(Layout)
N = 200
TABLE = RobotParams.paper()
# Everything asymmetric, a heavy chassis, a caster with mass, stronger rolling resistance.
CHANGED = RobotParams.paper(m1=1.2, m2=1.9, m4=12.0, m3=0.4, Iz1=0.0046, Iz2=0.0068, Ix1=0.0021,
                            Ix2=0.0033, Iz4=0.25, f1=0.015, f2=0.022, hS=0.14, l2=0.09)
PARAMS = {"table": TABLE, "changed": CHANGED}


def random_states(n, seed):
    rng = np.random.default_rng(seed)
    return dict(beta=rng.uniform(-np.pi, np.pi, n), dbeta=rng.uniform(-3, 3, n),
                ddbeta=rng.uniform(-10, 10, n), dalpha=rng.uniform(-10, 10, n),
                ddalpha=rng.uniform(-20, 20, n), gamma=rng.uniform(-np.pi / 6, np.pi / 6, n),
                psi=rng.uniform(-1, 1, n))


def cross_z(a, b):
    return a[0] * b[1] - a[1] * b[0]


def newton_euler_np(layout, p, s, sign_of=lambda rate: np.tanh(rate / ROLLING_EPS)):
    """Loads, ground forces and torques of the whole robot by Newton-Euler, numpy.

    World frame, z along the plane normal, moments about the point of the
    plane under A. Each drive wheel: centre at (A + w_i n, r), spin rate
    dalpha_i = (v - w_i dbeta)/r (rolling, the centre's speed along e);
    the chassis at (A + u_S e, hS); the caster a point mass at (F, r3). The
    caster's force on the ground: ``m3 ((a_F - g) . n_F) n_F`` across its
    wheel (its bracket turns freely about D and rolls freely).
    """
    lay = Layout.parse(layout)
    k, side = lay.sign, lay.wheel1_side
    b, db, ddb, da, dda, gm, psi = (s[n] for n in ("beta", "dbeta", "ddbeta", "dalpha", "ddalpha",
                                                    "gamma", "psi"))
    e, n = np.array([np.cos(b), np.sin(b)]), np.array([-np.sin(b), np.cos(b)])
    v, dv = p.r * da, p.r * dda
    a_A = dv * e + v * db * n

    def body_point(u, w):  # position relative to A and acceleration of a chassis point
        return u * e + w * n, a_A + ddb * (u * n - w * e) - db**2 * (u * e + w * n)

    w1, w2 = side * p.l1, -side * p.l1
    (rB, aB), (rC, aC), (rS, aS) = body_point(0, w1), body_point(0, w2), body_point(k * p.l2, 0)
    rD, aD = body_point(k * p.l, 0)
    vD = v * e + db * k * p.l * n
    theta = b + k * psi
    t, tn = np.array([np.cos(theta), np.sin(theta)]), np.array([-np.sin(theta), np.cos(theta)])
    dtheta = np.sum(vD * tn, axis=0) / p.l4                       # v_F . t_perp = 0
    ddtheta = (np.sum(aD * tn, axis=0) - dtheta * np.sum(vD * t, axis=0)) / p.l4
    rF = rD - p.l4 * t
    aF = aD - p.l4 * (ddtheta * tn - dtheta**2 * t)
    rate = [(v - w1 * db) / p.r, (v - w2 * db) / p.r]
    spin_acc = [(dv - w1 * ddb) / p.r, (dv - w2 * ddb) / p.r]
    sg = [sign_of(rate[0]), sign_of(rate[1])]

    g_ip = -p.g * np.sin(gm) * np.array([np.ones_like(b), np.zeros_like(b)])  # x up the slope
    g_z = -p.g * np.cos(gm)
    bodies = [(p.m1, rB, p.r, aB), (p.m2, rC, p.r, aC), (p.m4, rS, p.hS, aS), (p.m3, rF, p.r3, aF)]
    # In-plane moment components of r x m (g - a) for r = (x, y, h), force (Fx, Fy, Fz):
    # (y Fz - h Fy, h Fx - x Fz).
    Mx = sum(m * (r[1] * g_z - h * (g_ip[1] - a[1])) for m, r, h, a in bodies)
    My = sum(m * (h * (g_ip[0] - a[0]) - r[0] * g_z) for m, r, h, a in bodies)
    # Wheel angular momentum rate, in-plane: Iz (ddalpha_i n - dalpha_i dbeta e).
    for Iz, ra, acc in ((p.Iz1, rate[0], spin_acc[0]), (p.Iz2, rate[1], spin_acc[1])):
        dH = Iz * (acc * n - ra * db * e)
        Mx, My = Mx - dH[0], My - dH[1]
    contacts = [rB + p.f1 * sg[0] * e, rC + p.f2 * sg[1] * e, rF]
    size = b.size
    matrix = np.zeros((size, 3, 3))
    for j, c in enumerate(contacts):
        matrix[:, 0, j], matrix[:, 1, j], matrix[:, 2, j] = 1.0, c[1], -c[0]
    weight_n = -g_z * (p.m1 + p.m2 + p.m4 + p.m3)
    rhs = np.stack([weight_n * np.ones(size), -Mx, -My], axis=1)
    N1, N2, N3 = np.linalg.solve(matrix, rhs[..., None])[..., 0].T

    # In-plane: the caster's ground force, lambda, and the yaw balance for F_long1 - F_long2.
    F3 = p.m3 * np.sum((aF - g_ip) * tn, axis=0) * tn
    lam = sum(m * (a - g_ip) for m, _, _, a in bodies) - F3
    along, across = np.sum(lam * e, axis=0), np.sum(lam * n, axis=0)
    yaw = (sum(m * cross_z(r, a - g_ip) for m, r, _, a in bodies)
           + (p.Ix1 + p.Ix2 + p.Iz4) * ddb - cross_z(rF, F3))
    difference = -yaw / w1                                # -w1 F1 - w2 F2 = yaw, w2 = -w1
    F_long = [(along + difference) / 2, (along - difference) / 2]
    Nw = [N1, N2]
    M = [p.r * F_long[i] + Nw[i] * (p.f1, p.f2)[i] * sg[i] + (p.Iz1, p.Iz2)[i] * spin_acc[i]
         for i in range(2)]
    F_lat = [Nw[i] / (N1 + N2) * across for i in range(2)]
    mu = [np.hypot(F_long[i], F_lat[i]) / Nw[i] for i in range(2)]
    return dict(M1=M[0], M2=M[1], lam1=lam[0], lam2=lam[1], N1=N1, N2=N2, N3=N3,
                mu1=mu[0], mu2=mu[1], F_long1=F_long[0], F_long2=F_long[1],
                F_lat1=F_lat[0], F_lat2=F_lat[1], rate1=rate[0], rate2=rate[1],
                spin_acc1=spin_acc[0], spin_acc2=spin_acc[1], aF=aF, vD=vD, dtheta=dtheta, tn=tn)


def weight(p):
    return p.total_mass * p.g


def outputs(layout, params, s, wheel_loads="dynamic"):
    return Robot(params, layout, wheel_loads).inverse_dynamics(**s)


# ----------------------------------------------------------------------------- Newton-Euler
@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", list(PARAMS))
def test_against_newton_euler(layout, name):
    """Every output of the dynamic model against the numpy Newton-Euler, 1e-9."""
    p = PARAMS[name]
    s = random_states(N, seed=1)
    got, ref = outputs(layout, p, s), newton_euler_np(layout, p, s)
    for key in ("N1", "N2", "N3", "lam1", "lam2", "F_long1", "F_long2", "F_lat1", "F_lat2"):
        assert np.max(np.abs(getattr(got, key) - ref[key])) <= 1e-9 * weight(p), key
    for key in ("M1", "M2"):
        assert np.max(np.abs(getattr(got, key) - ref[key])) <= 1e-9, key
    mask = (np.abs(ref["N1"]) > 1.0) & (np.abs(ref["N2"]) > 1.0)  # mu divides by N_i
    for key in ("mu1", "mu2"):
        np.testing.assert_allclose(getattr(got, key)[mask], ref[key][mask], rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_newton_euler_reference_is_sensitive(layout):
    """The comparison can fail: dropping the gyroscopic term or the offsets moves the loads."""
    s = random_states(N, seed=2)
    got = outputs(layout, TABLE, s)
    no_spin = newton_euler_np(layout, TABLE.replace(Iz1=1e-9, Iz2=1e-9), s)
    assert np.max(np.abs(got.N1 - no_spin["N1"])) > 1e-3
    no_offset = newton_euler_np(layout, TABLE, s, sign_of=np.zeros_like)
    assert np.max(np.abs(got.N3 - no_offset["N3"])) > 1e-2


# ----------------------------------------------------------------------------- statics by hand
@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", list(PARAMS))
def test_statics_at_rest_closed_form(layout, name):
    """At rest on the slope, any heading and bracket angle: the lever rule in the chassis frame.

    Contacts: wheels at (0, w_i), caster at u3 = k l - l4 cos(psi),
    w3 = -k l4 sin(psi) (k = +1 ahead). Pitch about the axle, roll about
    the chassis axis, normal balance (docs/conventions.md).
    """
    p = PARAMS[name]
    k, side = Layout.parse(layout).sign, Layout.parse(layout).wheel1_side
    rng = np.random.default_rng(3)
    beta, gamma, psi = rng.uniform(-np.pi, np.pi, N), rng.uniform(-0.5, 0.5, N), rng.uniform(-1, 1, N)
    zeros = np.zeros(N)
    got = Robot(p, layout).inverse_dynamics(beta, zeros, zeros, zeros, zeros, gamma, psi=psi)
    u3, w3 = k * p.l - p.l4 * np.cos(psi), -k * p.l4 * np.sin(psi)
    c, sn = p.g * np.cos(gamma), p.g * np.sin(gamma)
    heights = p.r * (p.m1 + p.m2) + p.hS * p.m4 + p.r3 * p.m3
    N3 = (c * (p.m4 * k * p.l2 + p.m3 * u3) - sn * np.cos(beta) * heights) / u3
    difference = (c * (side * p.l1 * (p.m1 - p.m2) + p.m3 * w3) + sn * np.sin(beta) * heights
                  - w3 * N3) / (side * p.l1)
    total = c * p.total_mass - N3
    np.testing.assert_allclose(got.N3, N3, rtol=0, atol=1e-11 * weight(p))
    np.testing.assert_allclose(got.N1, (total + difference) / 2, rtol=0, atol=1e-11 * weight(p))
    np.testing.assert_allclose(got.N2, (total - difference) / 2, rtol=0, atol=1e-11 * weight(p))
    # The normal loads carry the weight's normal component.
    np.testing.assert_allclose(got.N1 + got.N2 + got.N3, weight(p) * np.cos(gamma), rtol=1e-13)
    # The ground holds the robot against the slope's pull; the caster's wheel takes the
    # part of its own weight across it (theta its direction of rolling).
    theta = beta + k * psi
    np.testing.assert_allclose(got.lam1, sn * (p.mass + p.m3 * np.cos(theta)**2), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got.lam2, sn * p.m3 * np.cos(theta) * np.sin(theta), rtol=1e-12,
                               atol=1e-12)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_level_ground_at_rest_is_the_lever_rule(layout):
    p = TABLE
    beta = np.linspace(-np.pi, np.pi, 9)
    zeros = np.zeros_like(beta)
    got = Robot(p, layout).inverse_dynamics(beta, zeros, zeros, zeros, zeros, zeros)
    # Chassis weight at l2 from the axle; the caster's contact at |k l - l4| (F trails D
    # by l4 along the direction of travel: l + l4 behind the axle, or l - l4 ahead).
    k = Layout.parse(layout).sign
    share = p.m4 * p.l2 / abs(k * p.l - p.l4)
    np.testing.assert_allclose(got.N3, p.g * share, rtol=1e-13)
    np.testing.assert_allclose(got.N1, p.g * (p.m1 + 0.5 * (p.m4 - share)), rtol=1e-13)
    np.testing.assert_allclose(got.N2, got.N1, rtol=1e-13)


# ----------------------------------------------------------------------------- load transfer
@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", list(PARAMS))
@pytest.mark.parametrize("gamma, beta", [(0.0, 0.3), (np.pi / 12, 0.0), (np.pi / 12, np.pi / 2),
                                         (np.pi / 12, 2.4)])
def test_straight_line_acceleration_closed_form(layout, name, gamma, beta):
    """dbeta = 0, dv/dt = a, psi = 0: each body's inertial force -m a at its height,
    the wheels' spin inertia (Iz1 + Iz2) a / r, the normal forces f s ahead.

    Pitch: f1 s N1 + f2 s N2 + u3 N3 = sum m_k (g u_k cos(gamma) - h_k (g sin(gamma) cos(beta) + a))
    - (Iz1 + Iz2) a / r; roll: side l1 (N1 - N2) = g ((m1 - m2) side l1 cos(gamma)
    + sin(gamma) sin(beta) sum m_k h_k).
    """
    p = PARAMS[name]
    k, side = Layout.parse(layout).sign, Layout.parse(layout).wheel1_side
    a = np.linspace(-2.0, 2.0, 9)
    dalpha = np.full_like(a, 3.0)  # 0.25 m/s forward
    zeros = np.zeros_like(a)
    got = Robot(p, layout).inverse_dynamics(beta, zeros, zeros, dalpha, a / p.r, gamma)
    s = np.tanh(3.0 / ROLLING_EPS)
    u3 = k * p.l - p.l4
    c, sn = p.g * np.cos(gamma), p.g * np.sin(gamma)
    mh = p.r * (p.m1 + p.m2) + p.hS * p.m4 + p.r3 * p.m3
    pitch = (c * (p.m4 * k * p.l2 + p.m3 * u3) - sn * np.cos(beta) * mh - a * mh
             - (p.Iz1 + p.Iz2) * a / p.r)
    difference = c * (p.m1 - p.m2) + sn * np.sin(beta) * mh / (side * p.l1)
    total_n = c * p.total_mass
    # N1 = (T - N3 + d)/2, N2 = (T - N3 - d)/2 into the pitch equation:
    fm, fd = s * (p.f1 + p.f2) / 2, s * (p.f1 - p.f2) / 2
    N3 = (pitch - fm * total_n - fd * difference) / (u3 - fm)
    np.testing.assert_allclose(got.N3, N3, rtol=0, atol=1e-11 * weight(p))
    np.testing.assert_allclose(got.N1, (total_n - N3 + difference) / 2, rtol=0, atol=1e-11 * weight(p))
    np.testing.assert_allclose(got.N2, (total_n - N3 - difference) / 2, rtol=0, atol=1e-11 * weight(p))
    # The transfer itself: accelerating forward unloads the front.
    front = got.N3 if k > 0 else got.N1 + got.N2
    assert np.all(np.diff(front) < 0)


# ----------------------------------------------------------------------------- identities
@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", list(PARAMS))
def test_wheel_forces_add_up_to_lambda(layout, name):
    """F_1 + F_2 = lambda (in-plane), the lateral split by load, mu = |F_i| / N_i; both load models."""
    s = random_states(N, seed=4)
    for wheel_loads in ("dynamic", "paper"):
        if wheel_loads == "paper" and PARAMS[name].m3 > 0:
            continue
        got = outputs(layout, PARAMS[name], s, wheel_loads)
        e = np.array([np.cos(s["beta"]), np.sin(s["beta"])])
        n = np.array([-np.sin(s["beta"]), np.cos(s["beta"])])
        total = (got.F_long1 + got.F_long2) * e + (got.F_lat1 + got.F_lat2) * n
        scale = np.maximum(1.0, np.hypot(got.lam1, got.lam2))
        assert np.max(np.abs(total - np.array([got.lam1, got.lam2])) / scale) <= 1e-12
        np.testing.assert_allclose(got.F_lat1 * got.N2, got.F_lat2 * got.N1, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(got.mu1 * got.N1, np.hypot(got.F_long1, got.F_lat1),
                                   rtol=1e-12)


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", list(PARAMS))
def test_power_balance(layout, name):
    """sum (M_i - N_i f_i s_i) dalpha_i = d(E + V)/dt, the caster's share in E and V; by hand."""
    p = PARAMS[name]
    s = random_states(N, seed=5)
    got, ref = outputs(layout, p, s), newton_euler_np(layout, p, s)
    b, db, ddb, gm = s["beta"], s["dbeta"], s["ddbeta"], s["gamma"]
    lay = Layout.parse(layout)
    e, n = np.array([np.cos(b), np.sin(b)]), np.array([-np.sin(b), np.cos(b)])
    v, dv = p.r * s["dalpha"], p.r * s["ddalpha"]
    power_in = 0.0
    dE = (p.Ix1 + p.Ix2 + p.Iz4) * db * ddb
    dV = 0.0
    for m, u, w in ((p.m1, 0, lay.wheel1_side * p.l1), (p.m2, 0, -lay.wheel1_side * p.l1),
                    (p.m4, lay.sign * p.l2, 0)):
        vel = v * e + db * (u * n - w * e)
        acc = dv * e + v * db * n + ddb * (u * n - w * e) - db**2 * (u * e + w * n)
        dE, dV = dE + m * np.sum(vel * acc, axis=0), dV + m * p.g * np.sin(gm) * vel[0]
    vF = ref["vD"] - p.l4 * ref["dtheta"] * ref["tn"]
    dE, dV = dE + p.m3 * np.sum(vF * ref["aF"], axis=0), dV + p.m3 * p.g * np.sin(gm) * vF[0]
    for i, (Iz, f) in enumerate(((p.Iz1, p.f1), (p.Iz2, p.f2)), start=1):
        rate = ref[f"rate{i}"]
        dE = dE + Iz * rate * ref[f"spin_acc{i}"]
        resistance = getattr(got, f"N{i}") * f * np.tanh(rate / ROLLING_EPS)
        power_in = power_in + (getattr(got, f"M{i}") - resistance) * rate
    assert np.max(np.abs(power_in - dE - dV) / np.maximum(1.0, np.abs(dE + dV))) <= 1e-10


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", list(PARAMS))
def test_forward_of_inverse(layout, name):
    """The forward dynamics solves loads and accelerations together and returns the motion."""
    p = PARAMS[name]
    s = random_states(N, seed=6)
    robot = Robot(p, layout)
    inv = robot.inverse_dynamics(**s)
    fwd = robot.forward_dynamics(s["beta"], s["dbeta"], s["dalpha"], inv.M1, inv.M2, s["gamma"],
                                 psi=s["psi"])
    for key in ("ddbeta", "ddalpha"):
        assert np.max(np.abs(getattr(fwd, key) - s[key]) / np.maximum(1, np.abs(s[key]))) <= 1e-9
    loads = model_functions(layout, "dynamic")["forward_dynamics"]
    N3 = np.asarray(loads.map(N)(s["beta"], s["dbeta"], s["dalpha"], inv.M1, inv.M2, s["gamma"],
                                 s["psi"], np.tile(p.vector()[:, None], N))[6]).ravel()
    assert np.max(np.abs(N3 - inv.N3)) <= 1e-9 * weight(p)


# ----------------------------------------------------------------------------- rolling resistance
@pytest.mark.parametrize("layout", LAYOUTS)
def test_smoothing_of_the_rolling_sign_is_bounded(layout):
    """Against the exact sign: equal (1e-9) where |dalpha_i| >= 10 eps; near zero the
    torque moves by at most N_i f_i (the sign factor stays in [-1, 1])."""
    p = CHANGED
    s = random_states(N, seed=7)
    got, exact = outputs(layout, p, s), newton_euler_np(layout, p, s, sign_of=np.sign)
    far = (np.abs(exact["rate1"]) >= 10 * ROLLING_EPS) & (np.abs(exact["rate2"]) >= 10 * ROLLING_EPS)
    assert far.sum() > 0.9 * N
    # 1 - tanh(10) < 2 exp(-20): the moment N_i f_i moves by less than that fraction.
    tol = 1e-10 + 2 * np.exp(-20) * weight(p) * max(p.f1, p.f2)
    for key in ("M1", "M2", "N1", "N2", "N3"):
        assert np.max(np.abs(getattr(got, key)[far] - exact[key][far])) <= tol, key
    # Turning on the spot slowly: |dalpha_i| <= 3 eps, the smoothing acts.
    near = s | {"dalpha": np.zeros(N), "dbeta": np.linspace(-3, 3, N) * ROLLING_EPS * p.r / p.l1}
    got, exact = outputs(layout, p, near), newton_euler_np(layout, p, near, sign_of=np.sign)
    bound = np.abs(got.N1) * p.f1 + np.abs(got.N2) * p.f2
    assert np.all(np.abs(got.M1 - exact["M1"]) <= 1.01 * bound + 1e-12)
    assert np.max(np.abs(got.M1 - exact["M1"])) > 0.1 * np.min(bound)


# ----------------------------------------------------------------------------- masses and modes
@pytest.mark.parametrize("layout", LAYOUTS)
def test_mass_changes_move_the_loads(layout):
    s = random_states(20, seed=8) | {"gamma": np.full(20, np.pi / 24)}
    base, heavy = outputs(layout, TABLE, s), outputs(layout, TABLE.replace(m4=12.0), s)
    assert np.min(np.abs(heavy.N1 + heavy.N2 + heavy.N3 - base.N1 - base.N2 - base.N3)) > 50.0
    # The paper model: N0 follows the masses (the table's g = 10) unless it is set.
    paper, paper_heavy = (outputs(layout, q, s, "paper") for q in (TABLE, TABLE.replace(m4=12.0)))
    np.testing.assert_allclose(paper_heavy.N1 / paper.N1, (3.0 + 12.0) / (3.0 + 5.67), rtol=1e-13)
    pinned = TABLE.replace(N0=43.35)
    assert not pinned.n0_stale and pinned.replace(m4=12.0).n0_stale and not TABLE.replace(m4=12.0).n0_stale
    np.testing.assert_array_equal(outputs(layout, pinned.replace(m4=12.0), s, "paper").N1, paper.N1)


# The paper model before the dynamic one existed (recorded at four random states).
STATES = {"beta": [1.104780879345718, -1.794960264581879, -1.197248199877064, 1.8816009792540518],
          "dbeta": [2.9748125931928007, -2.146609108319689, -2.527646797428006, -1.9150571178188722],
          "ddbeta": [-2.8070621662129813, -6.607615005859033, 1.7751863107946022, 2.3361502764755606],
          "dalpha": [-7.892286405032487, 1.3146210205166113, -9.907407133432285, -0.6976160118235537],
          "ddalpha": [19.024887905141505, 11.977137538059878, 3.8728946681647436, -6.9860137966911005],
          "gamma": [-0.30751593689104373, -0.05997764588655674, -0.23243450265718613,
                    0.39265493198214707]}
BEFORE = {
    "dragging": {
        "M1": [0.415476215298082, 0.38019274423113975, 0.3306853927393114, 0.13457951367087012],
        "M2": [0.8507693864645509, 1.2740693658021942, 0.16184834593040104, -0.7297381004402712],
        "lam1": [-4.044843120450094, -6.820147612394543, -1.634407812677832, 33.600799459350355],
        "lam2": [8.249658431326925, -10.27001408939673, 1.3393660393640707, -3.380317088868944],
        "N1": [37.897260987988226, 27.492872348331115, 24.55202446133618, 19.780156037751457],
        "N2": [23.513853125526268, 30.60141144840275, 35.95930462714556, 39.15783956312639]},
    "propelling": {
        "M1": [0.36285909699144187, 1.290448969429675, -0.07333112087239164, -0.20078384326245702],
        "M2": [0.2151637850755041, 0.07269400586805008, 0.0802895494142923, -0.7280595790158171],
        "lam1": [-5.210632772436044, -11.120949315876107, -2.1731710254695296, 32.72553590755064],
        "lam2": [0.9727771799651883, -5.537809594765308, 6.575434348649622, -6.719183742736542],
        "N1": [18.079773806637778, 31.133778075831998, 32.60083498580865, 34.48236733628425],
        "N2": [32.46318166909973, 28.02523897576036, 21.193554819999267, 15.104683810909316]}}


@pytest.mark.parametrize("layout", LAYOUTS)
def test_paper_mode_unchanged(layout):
    """Bit for bit the previous outputs; ``inverse_dynamics_full`` agrees with the old function."""
    s = {k: np.array(v) for k, v in STATES.items()}
    got = outputs(layout, TABLE, s, "paper")
    for key, values in BEFORE[layout].items():
        np.testing.assert_array_equal(getattr(got, key), values, err_msg=key)
    old = Robot(TABLE, layout, "paper").bound("inverse_dynamics")
    assert old.n_in() == 6 and old.n_out() == 6  # the callers' signature
    np.testing.assert_allclose(got.N3, 2 * TABLE.N0 * np.cos(s["gamma"]) - got.N1 - got.N2, rtol=1e-14)


def test_bad_load_model_and_caster_mass():
    with pytest.raises(ValueError, match="wheel_loads"):
        Robot(TABLE, "dragging", wheel_loads="static")
    with pytest.raises(ValueError, match="m3"):
        Robot(CHANGED, "dragging", wheel_loads="paper")
    with pytest.raises(ValueError, match="'m3'"):
        RobotParams.paper(m3=-0.1)

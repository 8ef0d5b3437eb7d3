"""Tests of ``twr_opt.model.dynamics`` and ``Robot``: the AD-derived equations of motion.

Every check compares the derived model with a reference built here, not with
the implementation:

- the paper's printed eqs. (19)/(25) (``paper_equations``, and a second,
  numpy transcription below) at random states;
- forward dynamics of inverse dynamics returns the accelerations, also for
  an asymmetric robot that the printed equations do not cover;
- Lagrange's eq. (11) itself (the ``lagrange`` residual) on the constrained
  motion, and the constraint matrix against eq. (14);
- Newton's law for the linear momentum: the multipliers are the in-plane
  contact force, ``lambda = sum(m_i a_i) + m g sin(gamma) x``, with the body
  accelerations from AD of the kinematic ``points``;
- the kinetic energy typed from eqs. (15)/(21) and from the body velocities,
  the reduced mass matrix as its Hessian; power balance
  ``d(E + V)/dt = sum((M_i - N_i f_i) dalpha_i)`` pointwise and integrated
  by CVODES;
- the wheel loads against a static force and moment balance solved in 3-D;
- AD Jacobians against central finite differences.

Random states: beta over the full circle, |dbeta| <= 3 rad/s, |ddbeta| <=
10 rad/s^2, |dalpha| <= 10 rad/s (|v_A| <= 0.83 m/s), |ddalpha| <= 20 rad/s^2,
|gamma| <= pi/6. Relative errors divide by the largest torque or multiplier
of the state, at least 1 (N, N m).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from twr_opt.model.kinematics import build_kinematics
from twr_opt.model.layout import Layout
from twr_opt.model.params import RobotParams
from twr_opt.model.robot import Robot, model_functions
from twr_opt.paper.equations import build_paper_residuals

LAYOUTS = list(Layout)
N = 300
SYMMETRIC = RobotParams.paper()
# Wheel 2 differs from wheel 1 in mass, both inertias and rolling resistance.
ASYMMETRIC = RobotParams.paper(m2=2.1, Iz2=0.0073, Ix2=0.0031, f2=0.014)
DERIVED = RobotParams.paper(n0="derived")
PARAM_SETS = {"symmetric": SYMMETRIC, "asymmetric": ASYMMETRIC, "derived": DERIVED}
STATE_NAMES = ("beta", "dbeta", "ddbeta", "dalpha", "ddalpha", "gamma")


# ----------------------------------------------------------------------------- helpers
def random_states(n, seed):
    rng = np.random.default_rng(seed)
    return dict(beta=rng.uniform(-np.pi, np.pi, n), dbeta=rng.uniform(-3, 3, n),
                ddbeta=rng.uniform(-10, 10, n), dalpha=rng.uniform(-10, 10, n),
                ddalpha=rng.uniform(-20, 20, n), gamma=rng.uniform(-np.pi / 6, np.pi / 6, n))


def call_mapped(function, *args):
    """``function`` at n samples (1-D arrays); the last input (params) is shared.

    Returns one array per output, of shape (n,) or (rows, n).
    """
    n = max(np.size(a) for a in args[:-1])
    fmap = function.map(function.name(), "serial", n, [function.n_in() - 1], [])
    rows = [np.broadcast_to(np.asarray(a, dtype=float), (n,))[None, :] for a in args[:-1]]
    out = fmap(*rows, np.asarray(args[-1], dtype=float))
    out = out if isinstance(out, (list, tuple)) else [out]
    return [np.asarray(o).ravel() if o.shape[0] == 1 else np.asarray(o) for o in out]


def functions(layout):
    return model_functions(Layout.parse(layout))


def inverse(layout, params, s, name="inverse_dynamics"):
    out = call_mapped(functions(layout)[name], *(s[k] for k in STATE_NAMES), params.vector())
    return dict(zip(("M1", "M2", "lam1", "lam2", "N1", "N2"), out, strict=True))


def scale_of(out):
    return np.maximum(1.0, np.max(np.abs([out["M1"], out["M2"], out["lam1"], out["lam2"]]), axis=0))


def wheel_speeds(layout, params, dbeta, dalpha):
    """Speeds of the wheel centres along the heading (m/s), by docs/conventions.md.

    Turning left (dbeta > 0) the right wheel is the outer one. Wheel 1 is on
    the right of the dragging robot, on the left of the propelling one.
    """
    v_A = params.r * dalpha
    right, left = v_A + params.l1 * dbeta, v_A - params.l1 * dbeta
    return (right, left) if Layout.parse(layout) is Layout.DRAGGING else (left, right)


def kinetic_energy_np(layout, params, dbeta, dalpha):
    """Kinetic energy (J) summed over the bodies, from their velocities.

    Wheels: translation of the centre plus spin (Iz) and steer (Ix, rate
    dbeta); chassis: |v_S|^2 = v_A^2 + (l2 dbeta)^2 since S lies on the axis.
    """
    p = params
    v1, v2 = wheel_speeds(layout, p, dbeta, dalpha)
    v_A = p.r * dalpha
    return (0.5 * p.m1 * v1**2 + 0.5 * p.m2 * v2**2 + 0.5 * p.m4 * (v_A**2 + (p.l2 * dbeta)**2)
            + 0.5 * (p.Ix1 + p.Ix2 + p.Iz4) * dbeta**2
            + 0.5 * p.Iz1 * (v1 / p.r)**2 + 0.5 * p.Iz2 * (v2 / p.r)**2)


def mass_matrix_np(layout, params):
    """Hessian of ``kinetic_energy_np`` in (dbeta, dalpha), by polarisation."""
    def E(db, da):
        return kinetic_energy_np(layout, params, db, da)
    m11, m22 = 2 * E(1.0, 0.0), 2 * E(0.0, 1.0)
    m12 = E(1.0, 1.0) - E(1.0, 0.0) - E(0.0, 1.0)
    return np.array([[m11, m12], [m12, m22]])


def static_loads_np(layout, params, beta, gamma):
    """Wheel and caster loads (N) from a static balance of the whole robot, solved in 3-D.

    The weight ``W = 2 N0`` acts at S, at height hS; the drive wheels touch
    the plane below B and C, the caster below D (eqs. 18/24 neglect the
    trail l4). Unknowns N1, N2, N3 along the plane normal; equations: the
    normal force balance and the two in-plane components of the moment
    balance about A. The in-plane contact forces act in the plane through A
    and have no in-plane moment about A.
    """
    n = beta.size
    points = build_kinematics(layout)["points"]
    A, B, C, D, _, S, _ = call_mapped(points, np.zeros(n), np.zeros(n), beta, np.zeros(n),
                                      np.zeros(n), params.vector())
    W = 2 * params.N0
    normal = np.array([0.0, 0.0, 1.0])

    def lift(p, height):
        return np.vstack([p - A, np.full(n, height)]).T  # (n, 3), relative to A

    contacts = [lift(B, 0.0), lift(C, 0.0), lift(D, 0.0)]
    r_S = lift(S, params.hS)
    weight = -W * np.stack([np.sin(gamma), np.zeros(n), np.cos(gamma)], axis=1)  # x up the slope
    matrix = np.zeros((n, 3, 3))
    rhs = np.zeros((n, 3))
    for j, r_c in enumerate(contacts):
        moment = np.cross(r_c, normal)
        matrix[:, 0, j] = 1.0
        matrix[:, 1, j], matrix[:, 2, j] = moment[:, 0], moment[:, 1]
    rhs[:, 0] = -weight[:, 2]
    moment_weight = np.cross(r_S, weight)
    rhs[:, 1], rhs[:, 2] = -moment_weight[:, 0], -moment_weight[:, 1]
    return np.linalg.solve(matrix, rhs[..., None])[..., 0].T  # N1, N2, N3


def paper_inverse_np(layout, p, s):
    """Eqs. (19)/(25) and (18)/(24) typed in numpy, solved for M1, M2, lambda1, lambda2.

    Lines 1, 2 give the multipliers; lines 3 and 4 give M1 - M2 and M1 + M2.
    Symmetric robot only (the printed equations use 2 m1 and Iz1 for both wheels).
    """
    b, db, ddb, da, dda, gm = (s[k] for k in STATE_NAMES)
    sin, cos = np.sin, np.cos
    h1 = p.l1 / p.r
    m = p.m1 + p.m2 + p.m4
    inertia = 2 * p.m1 * p.l1**2 + p.m4 * p.l2**2 + 2 * p.Ix1 + 2 * p.Iz1 * h1**2 + p.Iz4
    k = 1.0 if Layout.parse(layout) is Layout.DRAGGING else -1.0  # the printed sign pattern
    lam1 = (k * p.m4 * p.l2 * ddb * sin(b) + (2 * p.m1 + p.m4) * p.r * dda * cos(b)
            + k * p.m4 * p.l2 * db**2 * cos(b) - (2 * p.m1 + p.m4) * p.r * da * db * sin(b)
            + m * p.g * sin(gm))
    lam2 = (-k * p.m4 * p.l2 * ddb * cos(b) + (2 * p.m1 + p.m4) * p.r * dda * sin(b)
            + k * p.m4 * p.l2 * db**2 * sin(b) + (2 * p.m1 + p.m4) * p.r * da * db * cos(b))
    line3 = inertia * ddb - k * p.m4 * p.l2 * p.r * da * db + k * p.m4 * p.g * p.l2 * sin(gm) * sin(b)
    line4 = ((2 * p.m1 + p.m4 + 2 / p.r**2 * p.Iz1) * p.r**2 * dda + k * p.m4 * p.l2 * p.r * db**2
             + m * p.g * p.r * sin(gm) * cos(b))
    base = (1 - p.l2 / p.l) * cos(gm)
    if k > 0:   # eq. (18)
        N1 = p.N0 * (base - p.hS * sin(gm) * (sin(b) / p.l1 + cos(b) / p.l))
        N2 = p.N0 * (base + p.hS * sin(gm) * (sin(b) / p.l1 - cos(b) / p.l))
        diff = line3 / h1 + N1 * p.f1 - N2 * p.f2      # M1 - M2
    else:       # eq. (24)
        N1 = p.N0 * (base + p.hS * sin(gm) * (sin(b) / p.l1 + cos(b) / p.l))
        N2 = p.N0 * (base - p.hS * sin(gm) * (sin(b) / p.l1 - cos(b) / p.l))
        diff = -line3 / h1 + N1 * p.f1 - N2 * p.f2
    total = line4 + N1 * p.f1 + N2 * p.f2              # M1 + M2
    return dict(M1=0.5 * (total + diff), M2=0.5 * (total - diff), lam1=lam1, lam2=lam2, N1=N1, N2=N2)


def constrained_motion(params, s, seed=0):
    """q, dq, ddq (4, n) on the constrained motion; x_A, y_A, alpha arbitrary."""
    rng = np.random.default_rng(seed)
    n = s["beta"].size
    b, db, ddb, da, dda = (s[k] for k in STATE_NAMES[:5])
    r = params.r
    q = np.vstack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), b, rng.uniform(-10, 10, n)])
    dq = np.vstack([r * da * np.cos(b), r * da * np.sin(b), db, da])
    ddq = np.vstack([r * dda * np.cos(b) - r * da * db * np.sin(b),
                     r * dda * np.sin(b) + r * da * db * np.cos(b), ddb, dda])
    return q, dq, ddq


def call_mapped_columns(function, *args):
    """Like ``call_mapped`` for inputs of shape (rows, n); the last input is shared."""
    n = max(np.shape(a)[-1] if np.ndim(a) else 1 for a in args[:-1])
    fmap = function.map(function.name(), "serial", n, [function.n_in() - 1], [])
    rows = [np.broadcast_to(np.asarray(a, dtype=float), (n,))[None, :] if np.ndim(a) <= 1
            else np.asarray(a, dtype=float) for a in args[:-1]]
    out = fmap(*rows, np.asarray(args[-1], dtype=float))
    return [np.asarray(o) for o in (out if isinstance(out, (list, tuple)) else [out])]


# ----------------------------------------------------------------------------- 1. printed equations
@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("params", [SYMMETRIC, DERIVED, SYMMETRIC.replace(hS=0.2, l2=0.1, f1=0.03, f2=0.03)],
                         ids=["table", "derived", "modified"])
def test_paper_equations_hold(layout, params):
    """Eqs. (19)/(25) at the derived inverse dynamics: relative residual <= 1e-9."""
    s = random_states(N, seed=11)
    out = inverse(layout, params, s)
    residual_fn = build_paper_residuals(layout)
    args = [s[k] for k in STATE_NAMES] + [out[k] for k in ("M1", "M2", "lam1", "lam2")]
    res = call_mapped(residual_fn, *args, params.vector())[0]
    assert res.shape == (4, N)
    relative = np.max(np.abs(res) / scale_of(out))
    assert relative <= 1e-9
    # The check is sensitive: 1e-4 N m on M1 violates lines 3 and 4.
    args[6] = out["M1"] + 1e-4
    res = call_mapped(residual_fn, *args, params.vector())[0]
    assert np.min(np.max(np.abs(res[2:]), axis=0)) > 1e-5


@pytest.mark.parametrize("layout", LAYOUTS)
def test_asymmetric_robot_leaves_printed_equations(layout):
    """The printed equations assume m1 = m2, Iz1 = Iz2: the derived model does not."""
    s = random_states(N, seed=12)
    out = inverse(layout, ASYMMETRIC, s)
    args = [s[k] for k in STATE_NAMES] + [out[k] for k in ("M1", "M2", "lam1", "lam2")]
    res = call_mapped(build_paper_residuals(layout), *args, ASYMMETRIC.vector())[0]
    assert np.max(np.abs(res) / scale_of(out)) > 1e-3


# ----------------------------------------------------------------------------- 2. forward of inverse
@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", list(PARAM_SETS))
def test_forward_of_inverse(layout, name):
    params = PARAM_SETS[name]
    s = random_states(N, seed=21)
    out = inverse(layout, params, s)
    ddbeta, ddalpha, lam1, lam2 = call_mapped(
        functions(layout)["forward_dynamics"], s["beta"], s["dbeta"], s["dalpha"],
        out["M1"], out["M2"], s["gamma"], params.vector())
    acc_scale = np.maximum(1.0, np.maximum(np.abs(s["ddbeta"]), np.abs(s["ddalpha"])))
    assert np.max(np.abs(ddbeta - s["ddbeta"]) / acc_scale) <= 1e-10
    assert np.max(np.abs(ddalpha - s["ddalpha"]) / acc_scale) <= 1e-10
    assert np.max(np.abs(lam1 - out["lam1"]) / scale_of(out)) <= 1e-10
    assert np.max(np.abs(lam2 - out["lam2"]) / scale_of(out)) <= 1e-10


@pytest.mark.parametrize("layout", LAYOUTS)
def test_asymmetry_changes_the_torques(layout):
    s = random_states(N, seed=22)
    a, b = inverse(layout, SYMMETRIC, s), inverse(layout, ASYMMETRIC, s)
    assert np.max(np.abs(a["M1"] - b["M1"]) + np.abs(a["M2"] - b["M2"])) > 1e-2


# ----------------------------------------------------------------------------- eq. (11), eq. (14)
@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", list(PARAM_SETS))
def test_lagrange_equations_hold(layout, name):
    """The ``lagrange`` residual (eq. 11) vanishes at the inverse dynamics on the constrained motion."""
    params = PARAM_SETS[name]
    s = random_states(N, seed=31)
    out = inverse(layout, params, s)
    q, dq, ddq = constrained_motion(params, s)
    res = call_mapped_columns(functions(layout)["lagrange"], q, dq, ddq, out["M1"], out["M2"],
                              out["lam1"], out["lam2"], s["gamma"], params.vector())[0]
    assert np.max(np.abs(res) / scale_of(out)) <= 1e-10
    # A wrong multiplier shows in the x row.
    res = call_mapped_columns(functions(layout)["lagrange"], q, dq, ddq, out["M1"], out["M2"],
                              out["lam1"] + 1e-3, out["lam2"], s["gamma"], params.vector())[0]
    np.testing.assert_allclose(res[0], -1e-3, rtol=1e-6)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_constraints(layout):
    """J(q) dq = 0 on the constrained velocities; J is eq. (14); a side slip w gives J dq = w e_perp."""
    params = ASYMMETRIC
    s = random_states(N, seed=32)
    q, dq, _ = constrained_motion(params, s)
    constraints = functions(layout)["constraints"]
    Jdq = call_mapped_columns(constraints, q, dq, params.vector())[0]
    assert np.max(np.abs(Jdq)) <= 1e-14
    w = np.random.default_rng(33).uniform(-1, 1, N)
    b = s["beta"]
    slipping = dq + np.vstack([-w * np.sin(b), w * np.cos(b), 0 * w, 0 * w])
    Jdq = call_mapped_columns(constraints, q, slipping, params.vector())[0]
    np.testing.assert_allclose(Jdq, np.vstack([-w * np.sin(b), w * np.cos(b)]), atol=1e-14)
    # The matrix itself, eq. (14).
    qs, dqs, ps = ca.SX.sym("q", 4), ca.SX.sym("dq", 4), ca.SX.sym("p", params.vector().size)
    J = ca.Function("J", [qs, ps], [ca.jacobian(constraints(qs, dqs, ps), dqs)])
    for beta in (-2.5, 0.0, 0.7, 3.0):
        expected = [[1, 0, 0, -params.r * np.cos(beta)], [0, 1, 0, -params.r * np.sin(beta)]]
        np.testing.assert_allclose(np.asarray(J([0.3, -0.2, beta, 1.1], params.vector())), expected,
                                   atol=1e-15)


# ----------------------------------------------------------------------------- Newton: lambda
def body_accelerations_function(layout):
    """Accelerations of B, C, S (2x1 each) by AD of ``points`` along q = (x_A, y_A, beta)."""
    points = build_kinematics(layout)["points"]
    q, dq, ddq = ca.SX.sym("q", 3), ca.SX.sym("dq", 3), ca.SX.sym("ddq", 3)
    params = ca.SX.sym("params", points.sparsity_in(5).numel())
    positions = points(q[0], q[1], q[2], 0, 0, params)
    accelerations = []
    for index in (1, 2, 5):  # B, C, S
        x = positions[index]
        v = ca.jtimes(x, q, dq)
        accelerations.append(ca.jtimes(x, q, ddq) + ca.jtimes(v, q, dq))
    return ca.Function("acc", [q, dq, ddq, params], accelerations)


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", ["symmetric", "asymmetric"])
def test_multipliers_are_the_contact_force(layout, name):
    """lambda = m1 a_B + m2 a_C + m4 a_S - (in-plane weight), the linear momentum theorem."""
    params = PARAM_SETS[name]
    s = random_states(N, seed=41)
    out = inverse(layout, params, s)
    q, dq, ddq = constrained_motion(params, s)
    a_B, a_C, a_S = call_mapped_columns(body_accelerations_function(layout), q[:3], dq[:3], ddq[:3],
                                        params.vector())
    momentum_rate = params.m1 * a_B + params.m2 * a_C + params.m4 * a_S
    weight_x = -params.mass * params.g * np.sin(s["gamma"])  # x points up the slope
    expected = momentum_rate - np.vstack([weight_x, 0 * weight_x])
    got = np.vstack([out["lam1"], out["lam2"]])
    assert np.max(np.abs(got - expected) / scale_of(out)) <= 1e-10


# ----------------------------------------------------------------------------- energy
def test_hand_energy_matches_printed_energy():
    """Our body-by-body energy against eq. (15) (asymmetric) and eq. (21) (symmetric)."""
    rng = np.random.default_rng(51)
    b, db, da = rng.uniform(-np.pi, np.pi, 50), rng.uniform(-3, 3, 50), rng.uniform(-10, 10, 50)
    for params, layout in ((ASYMMETRIC, Layout.DRAGGING), (SYMMETRIC, Layout.PROPELLING)):
        p = params
        xd, yd = p.r * da * np.cos(b), p.r * da * np.sin(b)
        m, h1 = p.mass, p.h1
        common = (0.5 * m * xd**2 + 0.5 * m * yd**2 + 0.5 * (p.Iz1 + p.Iz2) * h1**2 * db**2
                  + 0.5 * (p.m1 * p.l1**2 + p.m2 * p.l1**2 + p.m4 * p.l2**2 + p.Ix1 + p.Ix2 + p.Iz4) * db**2
                  + 0.5 * (p.Iz1 + p.Iz2) * da**2)
        if layout is Layout.DRAGGING:  # eq. (15)
            printed = (common + (p.m1 - p.m2) * p.l1 * db * (xd * np.cos(b) + yd * np.sin(b))
                       + p.m4 * p.l2 * db * (xd * np.sin(b) - yd * np.cos(b))
                       + (p.Iz1 - p.Iz2) * h1 * da * db)
        else:  # eq. (21)
            printed = common + p.m4 * p.l2 * db * (-xd * np.sin(b) + yd * np.cos(b))
        np.testing.assert_allclose(kinetic_energy_np(layout, p, db, da), printed, rtol=1e-13)


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", ["symmetric", "asymmetric"])
def test_energy_function(layout, name):
    params = PARAM_SETS[name]
    s = random_states(N, seed=52)
    E = call_mapped(functions(layout)["energy"], s["beta"], s["dbeta"], s["dalpha"], params.vector())[0]
    np.testing.assert_allclose(E, kinetic_energy_np(layout, params, s["dbeta"], s["dalpha"]), rtol=1e-13)
    robot = Robot(params, layout, "paper")
    np.testing.assert_allclose(robot.energy(s["beta"], s["dbeta"], s["dalpha"]), E, rtol=1e-13)


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", ["symmetric", "asymmetric"])
def test_reduced_mass_matrix(layout, name):
    """Mred: symmetric positive definite, independent of beta, the Hessian of E in (dbeta, dalpha)."""
    params = PARAM_SETS[name]
    reduced = functions(layout)["reduced"]
    reference = mass_matrix_np(layout, params)
    for beta in np.linspace(-np.pi, np.pi, 9):
        for gamma in (0.0, 0.4):
            Mred = np.asarray(reduced(beta, 1.3, -4.0, gamma, params.vector())[0])
            size = np.max(np.abs(reference))
            np.testing.assert_allclose(Mred, Mred.T, rtol=0, atol=1e-15 * size)
            assert np.all(np.linalg.eigvalsh(Mred) > 0)
            np.testing.assert_allclose(Mred, reference, rtol=1e-12, atol=1e-14 * size)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_level_ground_dynamics_independent_of_heading(layout):
    """On level ground nothing depends on beta (rotation invariance of the plane)."""
    reduced = functions(layout)["reduced"]
    params = ASYMMETRIC
    ref = [np.asarray(x) for x in reduced(0.0, 1.3, -4.0, 0.0, params.vector())]
    for beta in np.linspace(-np.pi, np.pi, 7):
        got = [np.asarray(x) for x in reduced(beta, 1.3, -4.0, 0.0, params.vector())]
        for a, b in zip(got, ref, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def power_balance_terms(layout, params, s):
    """d(E + V)/dt and the power of the generalised forces, by hand (arrays of shape (n,))."""
    b, db, ddb, da, dda, gm = (s[k] for k in STATE_NAMES)
    M = mass_matrix_np(layout, params)
    dE = (M[0, 0] * db * ddb + M[0, 1] * (db * dda + da * ddb) + M[1, 1] * da * dda)
    v1, v2 = wheel_speeds(layout, params, db, da)
    ahead = 1.0 if Layout.parse(layout) is Layout.PROPELLING else -1.0
    vS_x = params.r * da * np.cos(b) - ahead * params.l2 * db * np.sin(b)
    # Heights x sin(gamma) + z cos(gamma) with z constant: only the x velocities count.
    dV = params.g * np.sin(gm) * (params.m1 * v1 * np.cos(b) + params.m2 * v2 * np.cos(b)
                                  + params.m4 * vS_x)
    return dE + dV, v1 / params.r, v2 / params.r


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", list(PARAM_SETS))
def test_power_balance(layout, name):
    """d(E + V)/dt = (M1 - N1 f1) dalpha1 + (M2 - N2 f2) dalpha2; the constraint forces do no work."""
    params = PARAM_SETS[name]
    s = random_states(N, seed=53)
    out = inverse(layout, params, s)
    dEV, da1, da2 = power_balance_terms(layout, params, s)
    N1, N2, _ = static_loads_np(layout, params, s["beta"], s["gamma"])
    power = (out["M1"] - N1 * params.f1) * da1 + (out["M2"] - N2 * params.f2) * da2
    scale = np.maximum(1.0, np.abs(dEV))
    assert np.max(np.abs(power - dEV) / scale) <= 1e-10


def integrate(layout, params, gamma, torques, x0, t_end, n_out=31):
    """CVODES on (x_A, beta, dbeta, dalpha, work) under constant torques.

    ``work`` integrates the power of the torques and the rolling resistance,
    with the wheel rates from the kinematic ``rates`` and loads from the
    static balance written out below (the formula ``static_loads_np``
    checks). Returns the states at ``n_out`` times, shape (5, n_out).
    """
    p = params
    fwd = functions(layout)["forward_dynamics"]
    rates = functions(layout)["rates"]
    x = ca.SX.sym("x", 5)
    beta, dbeta, dalpha = x[1], x[2], x[3]  # x[0] = x_A
    ddbeta, ddalpha = fwd(beta, dbeta, dalpha, torques[0], torques[1], gamma, p.vector())[:2]
    _, da1, da2, _, _ = rates(beta, dbeta, p.r * dalpha, 0, p.vector())
    ahead = 1.0 if Layout.parse(layout) is Layout.PROPELLING else -1.0
    left = ahead  # wheel 1 on the left exactly when S is ahead (docs/conventions.md)
    base = (1 - p.l2 / p.l) * np.cos(gamma)
    along = ahead * p.hS * np.sin(gamma) * ca.cos(beta) / p.l
    across = left * p.hS * np.sin(gamma) * ca.sin(beta) / p.l1
    N1, N2 = p.N0 * (base + along + across), p.N0 * (base + along - across)
    power = (torques[0] - N1 * p.f1) * da1 + (torques[1] - N2 * p.f2) * da2
    ode = ca.vertcat(p.r * dalpha * ca.cos(beta), dbeta, ddbeta, ddalpha, power)
    times = np.linspace(0.0, t_end, n_out)
    integrator = ca.integrator("F", "cvodes", {"x": x, "ode": ode}, 0.0, times[1:],
                               {"abstol": 1e-13, "reltol": 1e-13, "max_num_steps": 100000})
    xf = np.asarray(integrator(x0=x0)["xf"])
    return np.hstack([np.asarray(x0, dtype=float)[:, None], xf])


def mechanical_energy(layout, params, gamma, X):
    """E from the ``energy`` function plus V from the heights of B, C, S (``points``)."""
    p = params
    n = X.shape[1]
    E = call_mapped(functions(layout)["energy"], X[1], X[2], X[3], p.vector())[0]
    _, B, C, _, _, S, _ = call_mapped(build_kinematics(layout)["points"], X[0], np.zeros(n), X[1],
                                      np.zeros(n), np.zeros(n), p.vector())
    def height(x, z):
        return x * np.sin(gamma) + z * np.cos(gamma)
    V = p.g * (p.m1 * height(B[0], p.r) + p.m2 * height(C[0], p.r) + p.m4 * height(S[0], p.hS))
    return E, V


X0 = [0.0, 0.4, 1.5, 6.0, 0.0]  # x_A (m), beta (rad), dbeta (rad/s), dalpha (rad/s), work (J)


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", ["symmetric", "asymmetric"])
def test_energy_conserved_on_level_ground(layout, name):
    params = PARAM_SETS[name].replace(f1=0.0, f2=0.0)
    X = integrate(layout, params, 0.0, (0.0, 0.0), X0, 3.0)
    E, _ = mechanical_energy(layout, params, 0.0, X)
    assert np.max(np.abs(E - E[0])) / E[0] <= 1e-8
    assert np.ptp(X[2]) > 0.1  # the motion is not trivial: dbeta changes


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", ["symmetric", "asymmetric"])
def test_energy_conserved_on_slope(layout, name):
    gamma = np.pi / 12
    params = PARAM_SETS[name].replace(f1=0.0, f2=0.0)
    X = integrate(layout, params, gamma, (0.0, 0.0), X0, 3.0)
    E, V = mechanical_energy(layout, params, gamma, X)
    assert np.max(np.abs(E + V - E[0] - V[0])) / E[0] <= 1e-8
    assert np.ptp(V) > 0.5 * E[0]  # energy is exchanged between E and V


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", ["symmetric", "asymmetric"])
def test_work_energy_theorem(layout, name):
    """With torques and rolling resistance, E + V changes by the work done."""
    gamma = np.pi / 24
    params = PARAM_SETS[name].replace(f1=0.02, f2=0.01)
    X = integrate(layout, params, gamma, (0.35, -0.15), X0, 2.0)
    E, V = mechanical_energy(layout, params, gamma, X)
    work = X[4]
    assert np.max(np.abs(work)) > 0.1 * E[0]
    assert np.max(np.abs(E + V - E[0] - V[0] - work)) / E[0] <= 1e-8


# ----------------------------------------------------------------------------- wheel loads
@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", ["symmetric", "derived"])
def test_wheel_loads_static_balance(layout, name):
    """N1, N2 of eqs. (18)/(24) are the static balance with the weight 2 N0 at S."""
    params = PARAM_SETS[name].replace(hS=0.15)
    s = random_states(N, seed=61)
    got = Robot(params, layout, "paper").inverse_dynamics(**s)
    N1, N2, N3 = static_loads_np(layout, params, s["beta"], s["gamma"])
    np.testing.assert_allclose(got.N1, N1, rtol=1e-12)
    np.testing.assert_allclose(got.N2, N2, rtol=1e-12)
    # The loads do not depend on the rates or accelerations.
    still = {k: (np.zeros(N) if k not in ("beta", "gamma") else v) for k, v in s.items()}
    at_rest = Robot(params, layout, "paper").inverse_dynamics(**still)
    np.testing.assert_allclose(at_rest.N1, got.N1, rtol=1e-14)
    np.testing.assert_allclose(at_rest.N2, got.N2, rtol=1e-14)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_wheel_loads_level_ground(layout):
    beta = np.linspace(-np.pi, np.pi, 13)
    zeros = np.zeros_like(beta)
    for params in (SYMMETRIC, DERIVED, DERIVED.replace(m2=2.0)):
        out = Robot(params, layout, "paper").inverse_dynamics(beta, zeros, zeros, zeros, zeros, zeros)
        expected = params.N0 * (1 - params.l2 / params.l)
        np.testing.assert_allclose(out.N1, expected, rtol=1e-14)
        np.testing.assert_allclose(out.N2, expected, rtol=1e-14)
        assert params.static_wheel_load == pytest.approx(expected, rel=1e-15)
        N1, N2, N3 = static_loads_np(layout, params, beta, zeros)
        np.testing.assert_allclose(N3, 2 * params.N0 * params.l2 / params.l, rtol=1e-12)
        if params.n0_derived:
            assert params.N0 == pytest.approx(0.5 * (params.m1 + params.m2 + params.m4) * params.g,
                                              rel=1e-15)
            np.testing.assert_allclose(N1 + N2 + N3, params.mass * params.g, rtol=1e-12)


# ----------------------------------------------------------------------------- numpy eqs. (19)/(25)
@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", ["symmetric", "derived"])
def test_numpy_paper_equations(layout, name):
    params = PARAM_SETS[name].replace(f1=0.02, f2=0.02, hS=0.12)
    s = random_states(N, seed=71)
    got = Robot(params, layout, "paper").inverse_dynamics(**s)
    ref = paper_inverse_np(layout, params, s)
    scale = scale_of(ref)
    for key in ("M1", "M2", "lam1", "lam2", "N1", "N2"):
        assert np.max(np.abs(getattr(got, key) - ref[key]) / scale) <= 1e-9, key


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("name", list(PARAM_SETS))
def test_body_frame_equals_world_frame(layout, name):
    params = PARAM_SETS[name]
    s = random_states(N, seed=72)
    world = inverse(layout, params, s)
    body = inverse(layout, params, s, name="inverse_dynamics_body")
    scale = scale_of(world)
    for key in world:
        assert np.max(np.abs(body[key] - world[key]) / scale) <= 1e-10, key


# ----------------------------------------------------------------------------- 5. AD against FD
@pytest.mark.parametrize("layout", LAYOUTS)
def test_jacobian_against_finite_differences(layout):
    """AD Jacobian of ``inverse_dynamics`` against central differences.

    Step h = 1e-5 (relative for the parameters). The outputs are smooth
    (trigonometric in beta, gamma, polynomial in the rates), so the central
    difference has truncation error ~ h^2/6 |f'''| ~ 2e-11 |f| and round-off
    ~ eps |f| / h ~ 2e-11 |f|: 1e-6 relative to the output scale is a floor
    with a margin of four orders.
    """
    inv = functions(layout)["inverse_dynamics"]
    params = ASYMMETRIC.replace(f1=0.02)
    x = ca.SX.sym("x", 6)
    p = ca.SX.sym("p", params.vector().size)
    y = ca.vertcat(*inv(*ca.vertsplit(x), p))
    f = ca.Function("f", [x, p], [y])
    jac = ca.Function("jacobians", [x, p], [ca.jacobian(y, x), ca.jacobian(y, p)])
    rng = np.random.default_rng(81)
    h = 1e-5
    pv = params.vector()
    worst = 0.0
    for _ in range(20):
        s = random_states(1, int(rng.integers(1 << 30)))
        xv = np.array([s[k][0] for k in STATE_NAMES])
        Jx, Jp = (np.asarray(J) for J in jac(xv, pv))
        scale = max(1.0, float(np.max(np.abs(np.asarray(f(xv, pv))))))
        for j in range(6):
            step = np.zeros(6)
            step[j] = h
            fd = (np.asarray(f(xv + step, pv)) - np.asarray(f(xv - step, pv))).ravel() / (2 * h)
            worst = max(worst, np.max(np.abs(fd - Jx[:, j])) / scale)
        for j in range(pv.size):
            step = np.zeros(pv.size)
            step[j] = h * pv[j]
            fd = (np.asarray(f(xv, pv + step)) - np.asarray(f(xv, pv - step))).ravel() / 2
            # Sensitivity to a relative change of the parameter, p_j d/dp_j.
            worst = max(worst, np.max(np.abs(fd / h - Jp[:, j] * pv[j])) / scale)
    assert worst <= 1e-6


# ----------------------------------------------------------------------------- 9. Robot arrays
@pytest.mark.parametrize("layout", LAYOUTS)
def test_robot_arrays_equal_scalar_calls(layout):
    robot = Robot(ASYMMETRIC, layout, "paper")
    s = random_states(25, seed=91)
    out = robot.inverse_dynamics(**s)
    fwd = robot.forward_dynamics(s["beta"], s["dbeta"], s["dalpha"], out.M1, out.M2, s["gamma"])
    for i in range(25):
        one = robot.inverse_dynamics(**{k: float(v[i]) for k, v in s.items()})
        for key in ("M1", "M2", "lam1", "lam2", "N1", "N2"):
            value = getattr(one, key)
            assert isinstance(value, float)
            assert value == pytest.approx(getattr(out, key)[i], rel=1e-14, abs=1e-14)
        f1 = robot.forward_dynamics(s["beta"][i], s["dbeta"][i], s["dalpha"][i], out.M1[i],
                                    out.M2[i], s["gamma"][i])
        assert f1.ddbeta == pytest.approx(fwd.ddbeta[i], rel=1e-14, abs=1e-14)
    # A scalar broadcasts against the arrays.
    level = robot.inverse_dynamics(**(s | {"gamma": 0.0}))
    ref = robot.inverse_dynamics(**(s | {"gamma": np.zeros(25)}))
    np.testing.assert_array_equal(level.M1, ref.M1)
    assert level.M1.shape == (25,)


def test_robot_inverse_matches_function():
    s = random_states(N, seed=92)
    for layout in LAYOUTS:
        out = Robot(SYMMETRIC, layout, "paper").inverse_dynamics(**s)
        ref = inverse(layout, SYMMETRIC, s)
        for key, value in ref.items():
            np.testing.assert_allclose(getattr(out, key), value, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("bad, message", [
    (dict(beta=np.zeros(3), dbeta=np.zeros(4)), "equal lengths"),        # mismatched lengths
    (dict(beta=np.zeros((1, 3)), dbeta=np.zeros((1, 3))), "1-D"),        # 2-D
    (dict(beta=np.zeros((2, 3)), dbeta=np.zeros((2, 3))), "1-D"),
    (dict(dalpha=np.array([0.0, np.nan, 1.0])), "dalpha.*non-finite"),   # NaN
    (dict(gamma=np.inf), "gamma.*non-finite"),                           # infinite
])
def test_robot_rejects_bad_arrays(bad, message):
    args = dict(beta=np.zeros(3), dbeta=np.zeros(3), ddbeta=np.zeros(3), dalpha=np.zeros(3),
                ddalpha=np.zeros(3), gamma=np.zeros(3)) | bad
    robot = Robot(SYMMETRIC, Layout.DRAGGING, "paper")
    with pytest.raises(ValueError, match=message):
        robot.inverse_dynamics(**args)
    with pytest.raises(ValueError, match=message):
        robot.forward_dynamics(args["beta"], args["dbeta"], args["dalpha"], 0.0, 0.0, args["gamma"])


def test_robot_rejects_bad_params():
    with pytest.raises(ValueError, match="RobotParams"):
        Robot({"m1": 1.5}, Layout.DRAGGING)


# ----------------------------------------------------------------------------- dynamic load model
DYNAMIC_INPUTS = STATE_NAMES + ("psi",)


def dynamic_states(n, seed):
    return random_states(n, seed) | {"psi": np.random.default_rng(seed + 1).uniform(-1, 1, n)}


@pytest.mark.parametrize("layout", LAYOUTS)
def test_dynamic_body_frame_equals_world_frame(layout):
    params = ASYMMETRIC.replace(m3=0.3)
    s = dynamic_states(N, seed=101)
    f = model_functions(layout, "dynamic")
    world = call_mapped(f["inverse_dynamics"], *(s[k] for k in DYNAMIC_INPUTS), params.vector())
    body = call_mapped(f["inverse_dynamics_body"], *(s[k] for k in DYNAMIC_INPUTS), params.vector())
    scale = np.maximum(1.0, np.max(np.abs(world[:4]), axis=0))
    for name, a, b in zip(f["inverse_dynamics"].name_out(), world, body, strict=True):
        assert np.max(np.abs(a - b) / (scale if name[0] in "MlF" else 1.0)) <= 1e-10, name


@pytest.mark.parametrize("layout", LAYOUTS)
def test_dynamic_jacobian_against_finite_differences(layout):
    """AD Jacobian of the dynamic ``inverse_dynamics`` against central differences (as above).

    The states keep |dalpha_i| >= 0.5 rad/s = 50 eps, where the rolling
    sign tanh(dalpha_i / eps) has derivatives below 1e-40: smooth.
    """
    inv = model_functions(layout, "dynamic")["inverse_dynamics"]
    params = ASYMMETRIC.replace(m3=0.3, f1=0.02)
    x = ca.SX.sym("x", 7)
    p = ca.SX.sym("p", params.vector().size)
    y = ca.vertcat(*inv(*ca.vertsplit(x), p))[:7]  # torques, multipliers, loads
    f = ca.Function("f", [x, p], [y])
    jac = ca.Function("jacobian", [x, p], [ca.jacobian(y, x)])
    rng = np.random.default_rng(102)
    h, pv, worst, tested = 1e-5, params.vector(), 0.0, 0
    while tested < 20:
        s = dynamic_states(1, int(rng.integers(1 << 30)))
        xv = np.array([s[k][0] for k in DYNAMIC_INPUTS])
        rates = np.array(wheel_speeds(layout, params, xv[1], xv[3])) / params.r
        if np.min(np.abs(rates)) < 0.5:
            continue
        tested += 1
        Jx = np.asarray(jac(xv, pv))
        scale = max(1.0, float(np.max(np.abs(np.asarray(f(xv, pv))))))
        for j in range(7):
            step = np.zeros(7)
            step[j] = h
            fd = (np.asarray(f(xv + step, pv)) - np.asarray(f(xv - step, pv))).ravel() / (2 * h)
            worst = max(worst, np.max(np.abs(fd - Jx[:, j])) / scale)
    assert worst <= 1e-6


@pytest.mark.parametrize("layout", LAYOUTS)
def test_dynamic_signed_form(layout):
    """``inverse_dynamics_signed`` at the smoothed signs is ``inverse_dynamics``; at fixed signs
    the torques and loads are affine in the accelerations (the path-dynamics structure)."""
    from twr_opt.model.loads import ROLLING_EPS

    params = ASYMMETRIC.replace(m3=0.3)
    s = dynamic_states(N, seed=103)
    f = model_functions(layout, "dynamic")
    ref = call_mapped(f["inverse_dynamics"], *(s[k] for k in DYNAMIC_INPUTS), params.vector())
    r1, r2 = (np.array(w) / params.r for w in wheel_speeds(layout, params, s["dbeta"], s["dalpha"]))
    signs = np.vstack([np.tanh(r1 / ROLLING_EPS), np.tanh(r2 / ROLLING_EPS)])
    signed = f["inverse_dynamics_signed_body"]
    args = [np.vstack([s[k] for k in DYNAMIC_INPUTS]), signs]
    fmap = signed.map(N)
    out = fmap(*[a[None] for a in args[0]], args[1], np.tile(params.vector()[:, None], N))
    for name, a, b in zip(signed.name_out(), ref, out, strict=True):
        assert np.max(np.abs(a - np.asarray(b).ravel())) <= 1e-10 * max(1.0, np.max(np.abs(a))), name

    def torques_and_loads(ddbeta, ddalpha):
        x = np.vstack([s["beta"], s["dbeta"], ddbeta, s["dalpha"], ddalpha, s["gamma"], s["psi"]])
        res = fmap(*[a[None] for a in x], np.ones((2, N)), np.tile(params.vector()[:, None], N))
        return np.vstack([np.asarray(res[i]).ravel() for i in (0, 1, 4, 5, 6)])

    zero = np.zeros(N)
    a, b = torques_and_loads(s["ddbeta"], zero), torques_and_loads(zero, s["ddalpha"])
    both, none = torques_and_loads(s["ddbeta"], s["ddalpha"]), torques_and_loads(zero, zero)
    assert np.max(np.abs(a + b - both - none)) <= 1e-10 * np.max(np.abs(both))

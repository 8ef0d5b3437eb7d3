"""The smoothed envelope inside an NLP: min-time on a straight line, checked with the exact model.

Both wheels alike, ``M = J_eff ddalpha + M_roll`` (the robot's inertia and
rolling resistance reflected to one wheel, of the paper's order), rest to rest
over a fixed wheel angle, trapezoidal collocation. Known answers: at the
current limit the acceleration is ``(k_t I - M_roll/(n eta)) / (J_m n + J_eff/(n eta))``
while driving and ``(-k_t I - M_roll eta/n) / (J_m n + J_eff eta/n)`` while braking.
"""

import casadi as ca
import numpy as np
import pytest

from twr_opt.drive import DRIVE_FIELDS, DriveParams, electrical, envelope_terms
from twr_opt.drive.envelope import BIAS, switch_error_bound

DRIVE = DriveParams(name="12 V 60:1", gear_ratio=60.0, efficiency=0.75, torque_constant=0.012,
                    resistance=2.0, voltage=12.0, current_peak=2.2, current_continuous=1.2,
                    rotor_inertia=1.0e-6, regeneration=0.0)
J_EFF, M_ROLL, ANGLE, N, EPS = 0.035, 0.29, 24.0, 60, 1e-2


@pytest.fixture(scope="module")
def solution():
    opti = ca.Opti()
    T, X, U = opti.variable(), opti.variable(2, N + 1), opti.variable(1, N + 1)
    drive = opti.parameter(len(DRIVE_FIELDS))
    opti.set_value(drive, DRIVE.vector())
    h = T / N
    opti.subject_to(X[0, 1:] == X[0, :-1] + h / 2 * (X[1, :-1] + X[1, 1:]))
    opti.subject_to(X[1, 1:] == X[1, :-1] + h / 2 * (U[:-1] + U[1:]))
    opti.subject_to(X[:, 0] == 0)
    opti.subject_to(X[:, -1] == ca.vertcat(ANGLE, 0))
    M = J_EFF * U + M_ROLL
    e = envelope_terms(drive, X[1, :], X[1, :], U, U, M, M, EPS)
    opti.subject_to(opti.bounded(-1, ca.vec(e["current"]), 1))
    opti.subject_to(opti.bounded(-1, ca.vec(e["voltage"]), 1))
    opti.subject_to(T >= 0.1)
    opti.minimize(T)
    opti.set_initial(T, 5.0)
    opti.set_initial(X[0, :], np.linspace(0, ANGLE, N + 1))
    opti.set_initial(X[1, :], ANGLE / 5)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-10})
    sol = opti.solve()
    assert sol.stats()["success"]
    Tv, x, u = sol.value(T), sol.value(X), sol.value(U)
    t = np.linspace(0, Tv, N + 1)
    Mv = J_EFF * u + M_ROLL
    return t, x, u, Mv, electrical(DRIVE, t, x[1], x[1], u, u, Mv, Mv)


def test_exact_limits_hold_to_the_stated_bound(solution):
    t, x, u, M, cols = solution
    s = M * x[1]
    delta = 2 * BIAS * EPS
    moving = np.abs(x[1]) > 1e-9                         # at rest the motor holds (electrical.REST_RATE)
    assert not np.any((s < 0) & (s > -delta) & moving)  # no node in the braking band here
    bound = switch_error_bound(DRIVE, M, delta, EPS)
    assert np.all(np.abs(cols["I1"]) <= DRIVE.current_peak + bound + 1e-7)
    assert np.all(np.abs(cols["V1"]) <= DRIVE.voltage + DRIVE.resistance * bound + 1e-7)
    # min-time uses the drive: full current to accelerate and to brake, full voltage at speed
    assert np.max(cols["I1"]) > DRIVE.current_peak * (1 - 1e-6)
    assert np.min(cols["I1"]) < -DRIVE.current_peak * (1 - 1e-6)
    assert np.max(np.abs(cols["V1"])) > DRIVE.voltage * (1 - 1e-6)


def test_accelerations_at_the_current_limit_by_hand(solution):
    t, x, u, M, cols = solution
    n, eta, kt, Jm, Ipk = (DRIVE.gear_ratio, DRIVE.efficiency, DRIVE.torque_constant, DRIVE.rotor_inertia,
                           DRIVE.current_peak)
    driving = (kt * Ipk - M_ROLL / (n * eta)) / (Jm * n + J_EFF / (n * eta))
    braking = (-kt * Ipk - M_ROLL * eta / n) / (Jm * n + J_EFF * eta / n)
    at_peak = np.abs(cols["I1"] - Ipk) < 1e-6 * Ipk
    at_brake = np.abs(cols["I1"] + Ipk) < 1e-6 * Ipk
    assert at_peak.sum() >= 5 and at_brake.sum() >= 5
    np.testing.assert_allclose(u[at_peak], driving, rtol=1e-6)
    np.testing.assert_allclose(u[at_brake], braking, rtol=1e-6)
    # at rest (t = 0) the smoothed factor is the driving one to 1 - sigma(BIAS)
    assert u[0] == pytest.approx(driving, rel=5e-4)

"""The drive's electrical model: identities, the gearbox switch, the reflected inertia, duty figures."""

import math

import numpy as np
import pytest

from twr_opt.drive import ELECTRICAL_COLUMNS, DriveParams, duty_figures, electrical, quadrature_weights

DRIVE = DriveParams(name="test", gear_ratio=30.0, efficiency=0.85, torque_constant=0.02, resistance=1.2,
                    voltage=12.0, current_peak=5.0, current_continuous=1.5, rotor_inertia=1.0e-6,
                    regeneration=0.3)


def _random_motion(n=400, seed=1):
    rng = np.random.default_rng(seed)
    return {"t": np.sort(rng.uniform(0, 5, n)),
            **{k: rng.normal(0, s, n) for k, s in (("dalpha1", 8), ("dalpha2", 8), ("ddalpha1", 10),
                                                    ("ddalpha2", 10), ("M1", 1.0), ("M2", 1.0))}}


def _reference(drive, dalpha, ddalpha, M):
    """One sample, written out from the definitions with an explicit branch."""
    n, eta, kt = drive.gear_ratio, drive.efficiency, drive.torque_constant
    w = n * dalpha
    if M * dalpha >= 0 or abs(dalpha) <= 1e-9:  # driving, or at rest (holding)
        gear = M / (n * eta)
    else:
        gear = M * eta / n
    tau = drive.rotor_inertia * n * ddalpha + gear
    current = tau / kt
    volt = drive.resistance * current + kt * w
    return w, tau, current, volt, volt * current


def test_columns_against_a_sample_by_sample_reference():
    h = _random_motion()
    cols = electrical(DRIVE, *(h[k] for k in ("t", "dalpha1", "dalpha2", "ddalpha1", "ddalpha2", "M1", "M2")))
    assert tuple(cols) == ELECTRICAL_COLUMNS
    battery = np.zeros_like(h["t"])
    for k in (1, 2):
        ref = np.array([_reference(DRIVE, a, b, m)
                        for a, b, m in zip(h[f"dalpha{k}"], h[f"ddalpha{k}"], h[f"M{k}"], strict=True)]).T
        for q, r in zip(("w", "tau", "I", "V", "P"), ref, strict=True):
            np.testing.assert_allclose(cols[f"{q}{k}"], r, rtol=1e-12, atol=1e-12)
        P = ref[4]
        battery += np.where(P > 0, P, DRIVE.regeneration * P)
        np.testing.assert_array_equal(cols[f"ddalpha{k}"], h[f"ddalpha{k}"])
    np.testing.assert_allclose(cols["P_battery"], battery, rtol=1e-12, atol=1e-12)


def test_identities_between_the_columns():
    h = _random_motion(seed=2)
    cols = electrical(DRIVE, *(h[k] for k in ("t", "dalpha1", "dalpha2", "ddalpha1", "ddalpha2", "M1", "M2")))
    R, kt = DRIVE.resistance, DRIVE.torque_constant
    for k in (1, 2):
        I, V, w, tau, P = (cols[f"{q}{k}"] for q in ("I", "V", "w", "tau", "P"))
        np.testing.assert_allclose(P, V * I, rtol=0, atol=1e-9)
        np.testing.assert_allclose(V, R * I + kt * w, rtol=0, atol=1e-9)
        np.testing.assert_allclose(tau, kt * I, rtol=0, atol=1e-9)
        # energy balance: electrical power = shaft power + copper loss
        np.testing.assert_allclose(P, tau * w + R * I**2, rtol=0, atol=1e-9)
        np.testing.assert_allclose(w, DRIVE.gear_ratio * h[f"dalpha{k}"], rtol=0, atol=1e-9)


def test_direction_switch_is_exact():
    n, eta, kt = DRIVE.gear_ratio, DRIVE.efficiency, DRIVE.torque_constant
    # driving, braking (wheel drives the motor), at rest with torque, braking with negative torque,
    # braking slowly (just above REST_RATE), and at rest to rounding (a solver's end speed) holding
    dalpha = np.array([5.0, 5.0, 0.0, -5.0, 1e-8, -1e-15])
    M = np.array([1.0, -1.0, 1.0, 1.0, -1.0, 1.0])
    zeros = np.zeros(6)
    cols = electrical(DRIVE, np.arange(6.0), dalpha, dalpha, zeros, zeros, M, M)
    factor = np.array([1 / (n * eta), eta / n, 1 / (n * eta), eta / n, eta / n, 1 / (n * eta)])
    np.testing.assert_allclose(cols["tau1"], M * factor, rtol=1e-15)
    np.testing.assert_allclose(cols["I2"], M * factor / kt, rtol=1e-15)
    # the braking sample: what the motor sees is less than the wheel torque / n
    assert abs(cols["tau1"][1]) < 1.0 / n < abs(cols["tau1"][0])


def test_reflected_inertia_on_a_straight_line():
    """Constant acceleration on a line, both wheels alike: the rotor adds J_m n ddalpha to tau."""
    a, M, n = 4.0, 0.8, DRIVE.gear_ratio
    t = np.linspace(0.0, 2.0, 21)
    dalpha = a * t
    ones = np.ones_like(t)
    no_rotor = DriveParams(**{**DRIVE.__dict__, "rotor_inertia": 0.0})
    args = (t, dalpha, dalpha, a * ones, a * ones, M * ones, M * ones)
    with_rotor, without = electrical(DRIVE, *args), electrical(no_rotor, *args)
    J = DRIVE.rotor_inertia
    np.testing.assert_allclose(with_rotor["tau1"] - without["tau1"], J * n * a, rtol=1e-12)
    np.testing.assert_allclose(with_rotor["I2"] - without["I2"], J * n * a / DRIVE.torque_constant,
                               rtol=1e-9)
    # at the wheel (ideal gear) that is J_m n^2 ddalpha; by hand: 1e-6 * 900 * 4 = 3.6e-3 N m
    np.testing.assert_allclose(n * (with_rotor["tau1"] - without["tau1"]), 3.6e-3, rtol=1e-12)
    np.testing.assert_allclose(without["tau1"], M / (n * DRIVE.efficiency), rtol=1e-15)


def test_quadrature_weights_are_the_trapezoid():
    t = np.array([0.0, 0.5, 2.0, 2.0, 3.0])
    f = np.array([1.0, 3.0, -2.0, 4.0, 0.5])
    assert quadrature_weights(t) @ f == pytest.approx(np.trapezoid(f, t), abs=1e-15)
    with pytest.raises(ValueError, match="non-decreasing"):
        quadrature_weights(t[::-1])


def test_duty_of_a_steady_run():
    """Constant speed and torque for 4 s: every figure by hand."""
    t = np.linspace(0.0, 4.0, 41)
    one = np.ones_like(t)
    w_wheel, M = 6.0, 0.9
    h = {"t": t, "dalpha1": w_wheel * one, "dalpha2": w_wheel * one, "ddalpha1": 0 * one,
         "ddalpha2": 0 * one, "M1": M * one, "M2": -0.1 * M * one}
    duty = duty_figures(DRIVE, h)
    n, eta, kt, R = DRIVE.gear_ratio, DRIVE.efficiency, DRIVE.torque_constant, DRIVE.resistance
    I1, I2 = M / (n * eta) / kt, -0.1 * M * eta / n / kt          # wheel 2 brakes
    V1, V2 = R * I1 + kt * n * w_wheel, R * I2 + kt * n * w_wheel
    assert duty.duration == pytest.approx(4.0)
    assert duty.peak_current == pytest.approx((I1, -I2))
    assert duty.rms_current == pytest.approx((I1, -I2))
    assert duty.peak_voltage == pytest.approx((V1, V2))
    assert duty.peak_motor_speed == pytest.approx((n * w_wheel, n * w_wheel))
    P1, P2 = V1 * I1, V2 * I2
    assert P2 < 0
    assert duty.battery_energy == pytest.approx(4.0 * (P1 + DRIVE.regeneration * P2), rel=1e-12)
    assert duty.mechanical_energy == pytest.approx(4.0 * 0.9 * M * w_wheel, rel=1e-12)
    assert duty.electrical_energy == pytest.approx(duty.shaft_energy + duty.copper_loss, rel=1e-12)
    # the gearbox loses (1/eta - 1) of the driving wheel's work and eta-1 of the braking wheel's
    gear_loss = 4.0 * (M * w_wheel * (1 / eta - 1) + 0.1 * M * w_wheel * (1 - eta))
    assert duty.shaft_energy - duty.mechanical_energy == pytest.approx(gear_loss, rel=1e-12)


def test_rms_is_time_weighted():
    """A sine current over whole periods: RMS amplitude/sqrt(2); lopsided sampling must not matter."""
    t = np.concatenate([np.linspace(0, 1, 801), np.linspace(1, 2, 51)[1:]])
    M = np.sin(2 * math.pi * t)
    zero = np.zeros_like(t)
    rest = DriveParams(**{**DRIVE.__dict__, "rotor_inertia": 0.0})
    # at rest the gear factor is the driving one for both signs of M
    duty = duty_figures(rest, {"t": t, "dalpha1": zero, "dalpha2": zero, "ddalpha1": zero,
                               "ddalpha2": zero, "M1": M, "M2": 0.5 * M})
    amplitude = 1 / (rest.gear_ratio * rest.efficiency * rest.torque_constant)
    assert duty.rms_current[0] == pytest.approx(amplitude / math.sqrt(2), rel=2e-3)
    assert duty.rms_current[1] == pytest.approx(0.5 * duty.rms_current[0], rel=1e-12)
    # the unweighted mean of the samples would be far off (the first second has 16x the samples)
    weights = np.ones_like(t)
    flat = duty_figures(rest, {"t": t, "dalpha1": zero, "dalpha2": zero, "ddalpha1": zero,
                               "ddalpha2": zero, "M1": M, "M2": M}, weights=weights)
    assert flat.duration == pytest.approx(t.size)
    assert flat.rms_current[0] == pytest.approx(np.sqrt(np.mean((M * amplitude) ** 2)), rel=1e-12)


def test_bad_inputs():
    h = _random_motion(20)
    with pytest.raises(ValueError, match="lacks the column"):
        duty_figures(DRIVE, {k: v for k, v in h.items() if k != "ddalpha2"})
    with pytest.raises(ValueError, match="M1 must be 1-D with the 20 samples"):
        duty_figures(DRIVE, {**h, "M1": h["M1"][:5]})
    with pytest.raises(ValueError, match="weights must have the shape"):
        duty_figures(DRIVE, h, weights=np.ones(3))
    with pytest.raises(ValueError, match="weights must be finite and >= 0"):
        duty_figures(DRIVE, h, weights=-np.ones(20))
    with pytest.raises(ValueError, match="dalpha1 has non-finite"):
        duty_figures(DRIVE, {**h, "dalpha1": np.full(20, np.nan)})

"""The smoothed drive envelope (CasADi) against the exact model, its bound, the box limits, holding."""

import math

import casadi as ca
import numpy as np
import pytest

from twr_opt.drive import (
    DRIVE_FIELDS,
    DriveParams,
    box_limits,
    check_holding,
    envelope_terms,
    holding_message,
)
from twr_opt.drive.electrical import battery_power, wheel_electrical
from twr_opt.drive.envelope import BIAS, battery_power_at, envelope_function, switch_error_bound, wheel_terms

DRIVE = DriveParams(name="test", gear_ratio=30.0, efficiency=0.85, torque_constant=0.02, resistance=1.2,
                    voltage=12.0, current_peak=5.0, current_continuous=1.5, rotor_inertia=1.0e-6,
                    regeneration=0.3)


def _numbers(terms):
    return {k: np.asarray(v, dtype=float).ravel() for k, v in terms.items()}


def _samples(n=4000, seed=3):
    rng = np.random.default_rng(seed)
    dalpha = rng.normal(0, 3, n) * rng.choice([1e-3, 1e-1, 1.0], n)
    return dalpha, rng.normal(0, 10, n), rng.normal(0, 1.0, n)


def test_function_is_built_once_and_named():
    f = envelope_function()
    assert f is envelope_function()
    assert f.name() == "drive_envelope"
    assert f.name_in() == ["dalpha", "ddalpha", "M", "drive", "eps"]
    assert f.name_out() == ["w", "tau", "I", "V", "P", "P_battery", "V_brake"]


@pytest.mark.parametrize("eps", [2e-1, 1e-2])
def test_the_voltage_limit_with_the_braking_term_holds_the_exact_model(eps):
    """Where the smoothed voltage and the braking one are within the limit, so is the exact
    model, to the switch bound: in the braking band the exact voltage is the braking term
    itself (the smoothed voltage alone misses it, braking at speed)."""
    dalpha, ddalpha, M = _samples()
    smooth = _numbers(wheel_terms(DRIVE, dalpha, ddalpha, M, eps))
    exact = wheel_electrical(DRIVE, dalpha, ddalpha, M)
    s = M * dalpha
    band = (s < 0) & (s > -2 * BIAS * eps) & (np.abs(dalpha) > 1e-9)
    assert band.any()
    np.testing.assert_allclose(smooth["V_brake"][band], exact["V"][band], rtol=1e-13, atol=1e-15)
    bound = DRIVE.resistance * switch_error_bound(DRIVE, M, 2 * BIAS * eps, eps)
    held = np.maximum(np.abs(smooth["V"]), np.abs(smooth["V_brake"]))
    assert np.all(np.abs(exact["V"]) <= held + bound * (1 + 1e-9) + 1e-12)
    # the smoothed voltage alone is below the exact one somewhere in the band, braking at speed
    assert np.any((np.abs(exact["V"]) - np.abs(smooth["V"]))[band] > 1e-6)
    # the limits' rows: both wheels' smoothed voltages, then their braking ones
    rows = np.asarray(envelope_terms(DRIVE, dalpha, -dalpha, ddalpha, ddalpha, M, M, eps)["voltage"])
    other = _numbers(wheel_terms(DRIVE, -dalpha, ddalpha, M, eps))
    np.testing.assert_allclose(rows, np.vstack([smooth["V"], other["V"], smooth["V_brake"],
                                                other["V_brake"]]) / DRIVE.voltage, rtol=1e-13)


@pytest.mark.parametrize("eps", [1e-1, 1e-2, 1e-3])
def test_smoothed_current_within_its_bound(eps):
    dalpha, ddalpha, M = _samples()
    smooth = _numbers(wheel_terms(DRIVE, dalpha, ddalpha, M, eps))
    exact = wheel_electrical(DRIVE, dalpha, ddalpha, M)
    s = M * dalpha
    delta = 2 * BIAS * eps          # both sides of the bound alike: exp(-2 BIAS)
    outside = (s >= 0) | (s <= -delta)
    bound = switch_error_bound(DRIVE, M, delta, eps)
    err = np.abs(smooth["I"] - exact["I"])
    assert np.all(err[outside] <= bound[outside] * (1 + 1e-9) + 1e-15)
    assert np.all(np.abs(smooth["V"] - exact["V"])[outside] <= DRIVE.resistance * bound[outside] + 1e-12)
    # the bound is tight to a small factor on the driving side near s = 0 (sigma(4) at rest)
    at_rest = (s >= 0) & (s < 1e-3 * eps) & (np.abs(M) > 0.5)
    assert at_rest.any()
    assert np.max(err[at_rest] / bound[at_rest]) > 0.9
    # inside the braking band the smoothed gear torque is larger than the exact one (conservative)
    band = (s < 0) & (s > -delta)
    gear_s = smooth["tau"] - DRIVE.rotor_inertia * DRIVE.gear_ratio * ddalpha
    gear = exact["tau"] - DRIVE.rotor_inertia * DRIVE.gear_ratio * ddalpha
    assert band.any()
    assert np.all(np.abs(gear_s[band]) >= np.abs(gear[band]) * (1 - 1e-12))
    # w is exact
    np.testing.assert_allclose(smooth["w"], exact["w"], rtol=1e-15)


def test_exact_formula_recovered_as_eps_goes_to_zero():
    dalpha = np.array([2.0, 2.0, -0.5, 0.01, 0.0])
    M = np.array([0.7, -0.7, 0.3, -0.2, 1.0])
    dd = np.full(5, 3.0)
    exact = wheel_electrical(DRIVE, dalpha, dd, M)["I"]
    errors = [np.abs(_numbers(wheel_terms(DRIVE, dalpha, dd, M, eps))["I"] - exact) for eps in (1e-1, 1e-4)]
    s_nonzero = M * dalpha != 0
    assert np.all(errors[1][s_nonzero] < 1e-12)
    assert np.max(errors[0][s_nonzero]) > 1e-3     # at eps = 0.1 W the blend shows (at s = -2e-3 W)
    # at s = 0 (rest with torque): the driving factor up to 1 - sigma(BIAS)
    lo, hi = DRIVE.efficiency / DRIVE.gear_ratio, 1 / (DRIVE.gear_ratio * DRIVE.efficiency)
    expected = (hi - lo) * (1 - 0.5 * (1 + math.tanh(BIAS))) * 1.0 / DRIVE.torque_constant
    assert errors[1][-1] == pytest.approx(expected, rel=1e-9)


def test_with_casadi_parameters_equals_numbers():
    dalpha, ddalpha, M = (x[:50] for x in _samples())
    opti = ca.Opti()
    p = opti.parameter(len(DRIVE_FIELDS))
    eps = opti.parameter()
    x = [opti.variable(1, 50) for _ in range(6)]
    terms = envelope_terms(p, *x, eps)
    f = ca.Function("f", [*x, p, eps], [terms["current"], terms["voltage"], terms["speed"],
                                        terms["battery_power"]])
    values = [np.asarray(v) for v in f(dalpha, -dalpha, ddalpha, ddalpha, M, 0.5 * M, DRIVE.vector(), 1e-2)]
    ref = _numbers(envelope_terms(DRIVE, dalpha, -dalpha, ddalpha, ddalpha, M, 0.5 * M, 1e-2))
    np.testing.assert_allclose(values[0][0], ref["I1"] / DRIVE.current_peak, rtol=1e-12)
    np.testing.assert_allclose(values[1][1], ref["V2"] / DRIVE.voltage, rtol=1e-12)
    np.testing.assert_allclose(values[2][0], ref["w1"] * DRIVE.torque_constant / DRIVE.voltage, rtol=1e-12)
    np.testing.assert_allclose(values[3].ravel(), ref["battery_power"], rtol=1e-12)
    with pytest.raises(ValueError, match="9 numbers"):
        envelope_terms(np.ones(3), *x)


def test_smoothed_battery_power_is_an_upper_bound():
    dalpha, ddalpha, M = _samples(seed=4)
    eps = 1e-2
    t = _numbers(envelope_terms(DRIVE, dalpha, dalpha[::-1], ddalpha, ddalpha, M, M[::-1], eps))
    # the sqrt blend alone: against the exact max(P, 0) of the (smoothed) P
    exact_of_smooth = battery_power(DRIVE, t["P1"], t["P2"])
    gap = t["battery_power"] - exact_of_smooth
    assert np.all(gap >= -1e-12)
    assert np.all(gap <= 2 * (1 - DRIVE.regeneration) * eps / 2 + 1e-12)


def test_derivatives_match_finite_differences():
    f = envelope_function()
    x = ca.MX.sym("x", 3)
    fx = f(x[0], x[1], x[2], DRIVE.vector(), 1e-2)
    J = ca.Function("J", [x], [ca.jacobian(ca.vertcat(*fx), x)])
    fun = ca.Function("F", [x], [ca.vertcat(*fx)])
    for point in ([0.5, 2.0, 0.01], [-1.0, 3.0, 0.8], [0.02, -1.0, -0.3]):
        x0 = np.array(point)
        h = 1e-6
        fd = np.column_stack([(np.asarray(fun(x0 + h * e)) - np.asarray(fun(x0 - h * e))).ravel() / (2 * h)
                              for e in np.eye(3)])
        np.testing.assert_allclose(np.asarray(J(x0)), fd, rtol=1e-5, atol=1e-6)


def test_box_identity():
    """eta = 1, J_m = 0, a huge supply: |I| <= I_peak is exactly |M| <= n k_t I_peak."""
    ideal = DriveParams(**{**DRIVE.__dict__, "efficiency": 1.0, "rotor_inertia": 0.0, "voltage": 1e9})
    box = box_limits(ideal)
    assert box.torque == pytest.approx(ideal.gear_ratio * ideal.torque_constant * ideal.current_peak)
    assert box.torque == pytest.approx(3.0)                          # 30 * 0.02 * 5, by hand
    rng = np.random.default_rng(5)
    M = np.concatenate([rng.uniform(-6, 6, 500), [box.torque, -box.torque]])
    dalpha, dd = rng.normal(0, 10, M.size), rng.normal(0, 50, M.size)
    t = _numbers(envelope_terms(ideal, dalpha, dalpha, dd, dd, M, M, 1e-2))
    ratio = np.asarray(envelope_terms(ideal, dalpha, dalpha, dd, dd, M, M, 1e-2)["current"])[0]
    np.testing.assert_allclose(ratio, M / box.torque, rtol=1e-12, atol=1e-15)
    assert np.array_equal(np.abs(ratio) <= 1 + 1e-12, np.abs(M) <= box.torque * (1 + 1e-12))
    assert np.all(np.abs(t["voltage"]) < 1e-6)                         # the supply never binds
    # with losses: the driving peak is n eta k_t I_peak
    assert box_limits(DRIVE).torque == pytest.approx(30 * 0.85 * 0.02 * 5)
    assert box_limits(DRIVE).wheel_speed == pytest.approx(12.0 / (0.02 * 30))


def test_holding():
    # at rest: I = M/(n eta k_t) = 0.5/(30*0.85*0.02) = 0.98 A, V = 1.18 V: fine
    assert holding_message(DRIVE, [0.5, -0.4], "the start") is None
    check_holding(DRIVE, 0.5, "the start")
    with pytest.raises(ValueError, match=r"cannot hold the robot at the start of the path \(p = 0\).*"
                                         r"current_peak = 5 A"):
        check_holding(DRIVE, [0.2, 2.6], "the start of the path (p = 0)")   # 5.1 A
    weak = DriveParams(**{**DRIVE.__dict__, "voltage": 1.0})
    message = holding_message(weak, 0.5, "the end")
    assert "supply voltage = 1 V" in message and "the end" in message
    assert holding_message(DRIVE, 0.9, "the end") is None
    assert "current_continuous = 1.5 A" in holding_message(DRIVE, 0.9, "the end", continuous=True)


def test_battery_power_at_samples_is_the_envelopes():
    """The numeric battery power (buffers, the map kept per sample count) is ``envelope_terms``'."""
    rng = np.random.default_rng(5)
    a = [rng.normal(scale=s, size=301) for s in (5.0, 5.0, 20.0, 20.0, 0.5, 0.5)]
    for eps in (0.2, 0.01):
        want = _numbers(envelope_terms(DRIVE, *a, eps))["battery_power"]
        assert np.array_equal(battery_power_at(DRIVE, *a, eps), want)

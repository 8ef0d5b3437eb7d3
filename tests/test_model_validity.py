"""The model's assumptions on sampled histories (``model.validity.assumption_findings``):
lift-off and friction, found where they fail, refined between the samples of a dense check,
and friction not judged where a wheel has lifted."""

import numpy as np
import pytest

from twr_opt.model.validity import FRICTION_CEILING, assumption_findings

M = 7  # samples an interval, as on the trapezoidal grid


def samples(n_intervals: int = 20, **series) -> dict:
    """Loads well above zero and a modest friction, on ``n_intervals`` intervals of 1 s,
    unless ``series`` (functions of t) say otherwise."""
    t = (np.arange(n_intervals)[:, None] + np.linspace(0.0, 1.0, M)[None, :]).ravel()
    out = {"t": t, "p": t / n_intervals, "N1": 10.0 + 0 * t, "N2": 10.0 + 0 * t, "N3": 5.0 + 0 * t,
           "mu1": 0.1 + 0 * t, "mu2": 0.1 + 0 * t}
    return out | {k: f(t) for k, f in series.items()}


def test_nothing_is_found_where_every_assumption_holds():
    assert assumption_findings(samples(), per_interval=M) == []


def test_a_load_that_dips_below_zero_between_the_samples_is_found_there():
    # The caster's load touches -0.5 N at t = 7.55 s, between two samples (1/6 s apart).
    dip = samples(N3=lambda t: -0.5 + 40.0 * (t - 7.55) ** 2)
    found = assumption_findings(dip, per_interval=M)
    assert [f.check for f in found] == ["lift-off"]
    assert found[0].amount == pytest.approx(-0.5, abs=1e-9)  # the parabola's vertex: exact
    assert found[0].t == pytest.approx(7.5)  # the nearest sample
    assert "the caster" in found[0].message
    plain = assumption_findings(dip)  # without the interval layout: the samples' least
    assert plain[0].amount == pytest.approx(-0.5 + 40.0 * 0.05 ** 2)


def test_friction_is_judged_against_the_floor_or_the_ceiling():
    slipping = samples(mu2=lambda t: 0.1 + 0.05 * t)  # 1.1 at t = 20 s
    found = assumption_findings(slipping, per_interval=M)
    assert [(f.check, f.limit) for f in found] == [("friction", FRICTION_CEILING)]
    assert found[0].amount == pytest.approx(1.1) and found[0].t == pytest.approx(20.0)
    assert assumption_findings(slipping, friction=1.2, per_interval=M) == []
    assert [f.check for f in assumption_findings(slipping, friction=0.5, per_interval=M)] == ["friction"]


def test_a_lifted_wheel_is_reported_as_lift_off_not_as_friction():
    # Wheel 1 lifts for a while; there its friction figure blows up, and means nothing.
    lifted = samples(N1=lambda t: np.where(np.abs(t - 10.0) < 1.0, -1.0, 10.0),
                     mu1=lambda t: np.where(np.abs(t - 10.0) < 1.0, 50.0, 0.1))
    found = assumption_findings(lifted, per_interval=M)
    assert [f.check for f in found] == ["lift-off"]
    assert "drive wheel 1" in found[0].message


def test_a_lift_off_margin_is_a_least_load():
    assert [f.check for f in assumption_findings(samples(), lift_off=6.0, per_interval=M)] == ["lift-off"]
    assert assumption_findings(samples(), lift_off=4.0, per_interval=M) == []


def test_without_loads_or_friction_there_is_nothing_to_judge():
    assert assumption_findings({"t": np.arange(7.0)}, per_interval=M) == []

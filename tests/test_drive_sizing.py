"""Sizing verdicts: by hand on a steady duty, and the example drives on the paper's motion."""

import math
from pathlib import Path

import numpy as np
import pytest

from twr_opt.drive import DriveParams, duty_figures, load_drives, size_duty, size_motion
from twr_opt.model.params import RobotParams
from twr_opt.paper.case import PaperSettings, run_layout

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "drives"

DRIVE = DriveParams(name="test", gear_ratio=30.0, efficiency=0.85, torque_constant=0.02, resistance=1.2,
                    voltage=12.0, current_peak=5.0, current_continuous=1.5, rotor_inertia=0.0,
                    regeneration=0.0)


def _steady(M, w_wheel=5.0, T=10.0, n=101):
    t = np.linspace(0, T, n)
    one = np.ones_like(t)
    return {"t": t, "dalpha1": w_wheel * one, "dalpha2": w_wheel * one, "ddalpha1": 0 * one,
            "ddalpha2": 0 * one, "M1": M * one, "M2": 0.5 * M * one}


def test_ratios_by_hand():
    M = 1.0
    v = size_motion(DRIVE, _steady(M))
    I = M / (30 * 0.85 * 0.02)                     # 1.961 A on wheel 1
    assert v.ratios["current_peak"] == pytest.approx(I / 5.0)
    assert v.ratios["current_continuous"] == pytest.approx(I / 1.5)
    assert v.ratios["voltage"] == pytest.approx((1.2 * I + 0.02 * 150) / 12.0)
    assert v.ratios["no_load_speed"] == pytest.approx(150 / 600)
    assert v.wheels["current_peak"] == 1
    # both wheels drive (P > 0): 10 s of (R I + k_t w) I, wheel 2 at half the current
    assert v.energy == pytest.approx(10 * ((1.2 * I + 3.0) * I + (1.2 * I / 2 + 3.0) * I / 2))
    assert v.energy_wh == pytest.approx(v.energy / 3600)
    assert v.margins["voltage"] == pytest.approx(1 - v.ratios["voltage"])


def test_rms_over_rating_fails_with_its_reason():
    M = 1.0                                        # 1.96 A RMS against 1.5 A; peak 39 % of 5 A
    v = size_motion(DRIVE, _steady(M))
    assert not v.passed
    assert v.limiting == "current_continuous"
    assert len(v.reasons) == 1
    assert "RMS current 1.961 A on wheel 1" in v.reasons[0]
    assert "current_continuous = 1.5 A" in v.reasons[0]
    assert "FAILS" in v.line()
    d = v.as_dict()
    assert d["passed"] is False and d["energy_Wh"] == pytest.approx(v.energy / 3600)
    # the same peak for a short burst and then rest: the RMS falls below the rating, the drive passes
    h = _steady(M)
    h["M1"] = np.where(h["t"] < 3.0, M, 0.0)
    h["M2"] = 0.5 * h["M1"]
    short = size_motion(DRIVE, h)
    assert short.ratios["current_peak"] == pytest.approx(v.ratios["current_peak"])
    assert short.ratios["current_continuous"] < 1 < v.ratios["current_continuous"]
    assert short.passed and short.reasons == ()
    assert "passes" in short.line()


def test_duty_of_another_drive_refused():
    other = DriveParams(**{**DRIVE.__dict__, "name": "other"})
    with pytest.raises(ValueError, match="duty is of drive 'test'"):
        size_duty(other, duty_figures(DRIVE, _steady(0.5)))


def _paper_motion(layout, gamma, samples=801):
    """The paper's case with the wheels' accelerations, from its kinematics: each wheel's
    ``dalpha_i = (v_A + s_i l1 dbeta)/r`` gives its sign ``s_i`` and so ``ddalpha_i``."""
    params = RobotParams.paper()
    (case,) = run_layout(params, layout, PaperSettings(samples=samples), gammas=[gamma], round_trip=False)
    tr, dy = case.trajectory, case.dynamics
    h = {"t": tr.t, "M1": dy.M1, "M2": dy.M2}
    for k in (1, 2):
        da = getattr(tr, f"dalpha{k}")
        signs = [s for s in (1, -1) if np.allclose(da, (tr.v_A + s * params.l1 * tr.dbeta) / params.r,
                                                   rtol=0, atol=1e-9)]
        assert len(signs) == 1
        h[f"dalpha{k}"], h[f"ddalpha{k}"] = da, (tr.dv_A + signs[0] * params.l1 * tr.ddbeta) / params.r
    return h


@pytest.fixture(scope="module")
def paper_slope():
    return {layout: _paper_motion(layout, math.pi / 24) for layout in ("dragging", "propelling")}


def test_example_drives_on_the_paper_motion(paper_slope):
    drives = {d.gear_ratio: d for d in load_drives(EXAMPLES)}
    verdicts = {n: [size_motion(d, h) for h in paper_slope.values()] for n, d in drives.items()}
    worst = {n: {k: max(v.ratios[k] for v in vs) for k in vs[0].ratios} for n, vs in verdicts.items()}
    # comfortable: 24 V 40:1, every ratio well below 1
    assert all(v.passed for v in verdicts[40.0])
    assert max(worst[40.0].values()) < 0.6
    # marginal: 12 V 60:1 passes with under 10 % to spare
    assert all(v.passed for v in verdicts[60.0])
    assert 0.9 < max(worst[60.0].values()) <= 1.0
    # 12 V 20:1 fails on the RMS current alone
    for v in verdicts[20.0]:
        assert not v.passed and [k for k, r in v.ratios.items() if r > 1] == ["current_continuous"]
    assert worst[20.0]["current_peak"] < 0.7
    # 12 V 120:1 fails on the voltage alone
    for v in verdicts[120.0]:
        assert not v.passed and [k for k, r in v.ratios.items() if r > 1] == ["voltage"]


def test_paper_motion_energy_balance(paper_slope):
    """Over the paper's motion: electrical = shaft + copper; shaft = wheel work + gear loss + rotor KE."""
    d = load_drives(EXAMPLES / "gearmotor_24v_40to1.toml")[0]
    h = paper_slope["propelling"]
    duty = duty_figures(d, h)
    assert duty.electrical_energy == pytest.approx(duty.shaft_energy + duty.copper_loss, rel=1e-12)
    # the gearbox loses energy in both directions
    assert duty.shaft_energy - duty.mechanical_energy > 0
    # the rotor starts and ends at rest: its inertia adds to the shaft energy only
    # int J n^2 ddalpha dalpha dt = 0, against a peak kinetic energy of J n^2 dalpha^2 / 2
    bare = DriveParams(**{**d.__dict__, "rotor_inertia": 0.0})
    rotor = duty.shaft_energy - duty_figures(bare, h).shaft_energy
    fastest = max(np.max(np.abs(h["dalpha1"])), np.max(np.abs(h["dalpha2"])))
    peak_ke = 0.5 * d.rotor_inertia * d.gear_ratio**2 * fastest**2
    assert peak_ke > 0.1
    assert abs(rotor) < 1e-4 * peak_ke
    # the braking (0.3 m/s to rest in 1 s) needs less than the rolling resistance and the slope
    # take: the motors never generate, so the regeneration share changes nothing
    assert min(np.min(duty.columns["P1"]), np.min(duty.columns["P2"])) > 0
    assert duty.battery_energy == pytest.approx(duty.electrical_energy, rel=1e-12)


def test_a_ratio_within_the_between_nodes_tolerance_passes():
    """A drive's own min-time runs at its limits, which a refined profile holds to 1e-3
    between the nodes: the 24 V 40:1 drive failed its own fastest run at a voltage ratio of
    1.0009. A ratio of 1 + RATIO_TOL / 2 passes, 1 + 2 RATIO_TOL fails."""
    from twr_opt.drive.sizing import RATIO_TOL

    per_amp = 30 * 0.85 * 0.02  # wheel torque per motor ampere (N m / A)
    for excess, passes in ((RATIO_TOL / 2, True), (2 * RATIO_TOL, False)):
        v = size_motion(DRIVE, _steady(1.5 * (1 + excess) * per_amp))  # RMS current 1.5 A (1 + excess)
        assert v.ratios["current_continuous"] == pytest.approx(1 + excess)
        assert v.passed is passes and (v.reasons == ()) is passes

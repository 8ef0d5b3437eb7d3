"""The drive-sizing figure: what it draws, where the legend goes, that it saves."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from twr_opt.drive import DriveParams, duty_figures, size_duty
from twr_opt.plots.drive import sizing_figure

DRIVE = DriveParams(name="plot drive", gear_ratio=30.0, efficiency=0.85, torque_constant=0.02,
                    resistance=1.2, voltage=12.0, current_peak=5.0, current_continuous=1.5,
                    rotor_inertia=1.0e-6, regeneration=0.0)


def _duty():
    t = np.linspace(0, 3, 301)
    dalpha = 8 * np.sin(np.pi * t / 3) ** 2
    ddalpha = np.gradient(dalpha, t)
    h = {"t": t, "dalpha1": dalpha, "dalpha2": 0.8 * dalpha, "ddalpha1": ddalpha,
         "ddalpha2": 0.8 * ddalpha, "M1": 0.3 + 0.5 * ddalpha / 8, "M2": 0.3 - 0.5 * ddalpha / 8}
    return duty_figures(DRIVE, h)


def test_figure_lines_and_legend(tmp_path):
    duty = _duty()
    fig = sizing_figure(DRIVE, duty.columns, size_duty(DRIVE, duty))
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    assert "rad/s" in ax.get_xlabel() and "N m" in ax.get_ylabel()
    labels = [line.get_label() for line in ax.get_lines()]
    assert any(lab.startswith("supply 12 V") for lab in labels)
    assert any(lab.startswith("peak current 5 A") for lab in labels)
    assert any(lab.startswith("continuous current 1.5 A") for lab in labels)
    points = [line for line in ax.get_lines() if "motion" in line.get_label()]
    assert len(points) == 2
    np.testing.assert_array_equal(points[0].get_xdata(), duty.columns["w1"])
    np.testing.assert_array_equal(points[1].get_ydata(), duty.columns["tau2"])
    # the supply line crosses zero torque at the no-load speed and has the stall torque at w = 0
    supply = next(line for line in ax.get_lines() if line.get_label().startswith("supply"))
    w, tau = supply.get_xdata(), supply.get_ydata()
    assert np.interp(0.0, w, tau) == pytest.approx(0.02 * 12 / 1.2, rel=1e-12)
    assert abs(np.interp(DRIVE.no_load_speed, w, tau)) < 1e-12
    # every point inside the axes, the legend outside them
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    for k in (1, 2):
        assert x0 < duty.columns[f"w{k}"].min() and duty.columns[f"w{k}"].max() < x1
        assert y0 < duty.columns[f"tau{k}"].min() and duty.columns[f"tau{k}"].max() < y1
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legend = ax.get_legend().get_window_extent(renderer)
    assert legend.x0 >= ax.get_window_extent(renderer).x1
    assert "passes" in ax.get_title() or "FAILS" in ax.get_title()
    path = tmp_path / "drive.png"
    fig.savefig(path, format="png", dpi=60)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

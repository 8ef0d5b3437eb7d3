"""The drive-sizing picture: a motion's operating points over the motor's envelope.

Motor torque ``tau`` against motor speed ``w`` (both wheels, the motor side of
the gearbox), over the lines that bound the drive: the supply voltage
``tau = k_t (+-V - k_t w)/R``, the peak current ``tau = +-k_t I_peak`` and the
continuous current ``tau = +-k_t I_cont`` (which bounds the RMS, not each
point). A ``Figure`` on the Agg canvas, no pyplot; it plots what it is given.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..drive.params import DriveParams
from ..drive.sizing import LIMITS, SizingVerdict

__all__ = ["sizing_figure"]

_WHEEL_COLOURS = ("tab:blue", "tab:orange")


def sizing_figure(drive: DriveParams, columns: Mapping, verdict: SizingVerdict | None = None,
                  title: str | None = None) -> Figure:
    """``tau_i`` against ``w_i`` over the drive's voltage and current lines.

    Parameters
    ----------
    drive : DriveParams
    columns : mapping
        At least ``w1, w2`` (rad/s) and ``tau1, tau2`` (N m), 1-D arrays, as
        from ``drive.electrical.electrical``.
    verdict : SizingVerdict, optional
        Its pass/fail and ratios go under the title.
    title : str, optional
        Defaults to the drive's name.
    """
    fig = Figure(figsize=(9.0, 5.2))
    FigureCanvasAgg(fig)
    # The legend goes right of the axes, so it never covers the points.
    fig.subplots_adjust(left=0.1, right=0.68, bottom=0.11, top=0.86)
    ax = fig.add_subplot(1, 1, 1)
    kt, R, V = drive.torque_constant, drive.resistance, drive.voltage
    w_pts = [np.asarray(columns[f"w{k}"], dtype=float) for k in (1, 2)]
    tau_pts = [np.asarray(columns[f"tau{k}"], dtype=float) for k in (1, 2)]
    w_max = 1.15 * max(drive.no_load_speed, *(float(np.max(np.abs(w), initial=0.0)) for w in w_pts))
    tau_max = 1.3 * max(kt * drive.current_peak, *(float(np.max(np.abs(t), initial=0.0)) for t in tau_pts))
    w_line = np.linspace(-w_max, w_max, 201)
    for sign, label in ((1, f"supply {V:g} V: $\\tau = k_t(\\pm V - k_t w)/R$"), (-1, None)):
        ax.plot(w_line, kt * (sign * V - kt * w_line) / R, color="k", lw=1.2, label=label)
    for sign in (1, -1):
        ax.axhline(sign * kt * drive.current_peak, color="tab:red", lw=1.2,
                   label=f"peak current {drive.current_peak:g} A" if sign > 0 else None)
        ax.axhline(sign * kt * drive.current_continuous, color="tab:red", lw=1.0, ls="--",
                   label=f"continuous current {drive.current_continuous:g} A (RMS)" if sign > 0 else None)
    for sign in (1, -1):
        ax.axvline(sign * drive.no_load_speed, color="0.5", lw=0.8, ls=":",
                   label=f"no-load speed {drive.no_load_speed:.4g} rad/s" if sign > 0 else None)
    for k, (w, tau) in enumerate(zip(w_pts, tau_pts, strict=True), start=1):
        ax.plot(w, tau, ls="none", marker=".", ms=3.0 if k == 1 else 1.5, alpha=0.7,
                color=_WHEEL_COLOURS[k - 1], label=f"wheel {k}: the motion's points")
    ax.axhline(0.0, color="0.3", lw=0.5)
    ax.axvline(0.0, color="0.3", lw=0.5)
    ax.set_xlim(-w_max, w_max)
    ax.set_ylim(-tau_max, tau_max)
    ax.set_xlabel("motor speed $w = n\\,\\dot\\alpha$ [rad/s]")
    ax.set_ylabel("motor torque $\\tau$ [N m]")
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, borderaxespad=0.0, markerscale=4)
    ax.text(1.02, 0.0, drive.describe().replace(": ", ":\n", 1).replace("; ", ";\n"),
            transform=ax.transAxes, fontsize=7, va="bottom", ha="left", wrap=True)
    fig.suptitle(title or f"Drive sizing: {drive.name}", fontsize=11)
    if verdict is not None:
        ratios = ", ".join(f"{LIMITS[k]} {r:.0%}" for k, r in verdict.ratios.items())
        ax.set_title(f"{'passes' if verdict.passed else 'FAILS'}: {ratios}", fontsize=8)
    return fig

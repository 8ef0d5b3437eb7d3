"""The paper's statements about its case (Noga §6.1-6.2), checked on computed results.

- "When the robot over the straight line is moved, the angular velocities
  dbeta and dpsi [...] are equal to null" (§6.1): ``straight_line_rates``.
- "Substantial changes in the angular velocities when the robot is on the
  move along the turn (upper and lower vertices of the sinusoidal
  trajectory)" (§6.1): ``crest_changes``.
- "Extremum values of the driving torques and the Lagrange multipliers are
  higher for the propelling system" (§6.2): ``paper_case.check_propelling_claim``.

Each check measures and reports; none assumes the answer.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..path.geometry import Line
from .case import CaseResult, ClaimCheck

__all__ = ["StraightLineRates", "straight_line_rates", "CrestChanges", "crest_changes", "crest_positions",
           "RATE_QUANTITIES", "straight_lines_table", "crest_table", "claim_table"]

#: The rates of Figs. 8-11 (rad/s).
RATE_QUANTITIES = ("dbeta", "dpsi", "dalpha1", "dalpha2", "dalpha3")


@dataclass(frozen=True)
class StraightLineRates:
    """The chassis and bracket rates while H is on one straight line of the path.

    Attributes
    ----------
    layout : str
        ``"dragging"`` or ``"propelling"``.
    segment : str
        ``"lead-in"`` (the line before the sine), ``"lead-out"`` (after it), or
        ``"line k"`` for another line of a custom path.
    t_start, t_end : float
        When H is on the line (s).
    max_dbeta, max_dpsi : float
        ``max |dbeta|``, ``max |dpsi|`` there (rad/s).
    end_heading_offset, end_psi : float
        ``|beta - line heading|`` and ``|psi|`` when H leaves the line (rad):
        how far the chassis and bracket still are from following the line
        (the rates themselves fade with the speed as the robot brakes).
    track_offset : float
        ``d`` (m).
    """

    layout: str
    segment: str
    t_start: float
    t_end: float
    max_dbeta: float
    max_dpsi: float
    end_heading_offset: float
    end_psi: float
    track_offset: float

    TOL = 1e-6  # rad/s: zero up to the integration tolerance

    @property
    def holds(self) -> bool:
        """True if ``dbeta = dpsi = 0`` on the whole line (within ``TOL``)."""
        return max(self.max_dbeta, self.max_dpsi) <= self.TOL


def straight_line_rates(case: CaseResult) -> list[StraightLineRates]:
    """``max |dbeta|`` and ``max |dpsi|`` while H is on each line of the path."""
    tr, path = case.trajectory, case.path
    lines = [k for k, seg in enumerate(path.segments) if isinstance(seg, Line)]
    out = []
    for k in lines:
        name = ("lead-in" if k == 0 else "lead-out" if k == len(path.segments) - 1 else f"line {k}")
        on = (tr.p >= path.breakpoints[k]) & (tr.p <= path.breakpoints[k + 1])
        if not np.any(on):
            continue
        idx = np.flatnonzero(on)
        heading = float(path.sample(0.5 * (path.breakpoints[k] + path.breakpoints[k + 1]))["theta"][0])
        out.append(StraightLineRates(
            layout=case.layout.value, segment=name, t_start=float(tr.t[idx[0]]), t_end=float(tr.t[idx[-1]]),
            max_dbeta=float(np.max(np.abs(tr.dbeta[on]))), max_dpsi=float(np.max(np.abs(tr.dpsi[on]))),
            end_heading_offset=float(abs(math.remainder(tr.beta[idx[-1]] - heading, 2 * math.pi))),
            end_psi=float(abs(tr.psi[idx[-1]])),
            track_offset=case.track_offset))
    return out


def crest_positions(case: CaseResult) -> np.ndarray:
    """``x_H`` of the crests (upper and lower vertices) of the paper's sine (m)."""
    spec = case.path.spec
    if spec.get("type") != "paper":
        raise ValueError("crest positions are known for the paper's path only")
    return np.array([0.25, 0.75]) * spec["period"]


@dataclass(frozen=True)
class CrestChanges:
    """How much of the change of one rate happens near the crests of the sine.

    Over the steady phase with H on the sine, the total variation
    ``sum |q[k+1] - q[k]|`` of the rate ``q`` is split into the part with H
    within ``window`` (m, in ``x_H``) of a crest and the rest.

    Attributes
    ----------
    layout, quantity : str
    share_of_change : float
        Fraction of the total variation near the crests.
    share_of_time : float
        Fraction of the time H spends near the crests: with the changes
        spread evenly, ``share_of_change`` would be about this.
    peak_x_H : float
        ``x_H`` (m) where ``|q|`` is largest on the sine.
    peak_crest_distance : float
        Distance of ``peak_x_H`` from the nearest crest (m).
    window : float
    """

    layout: str
    quantity: str
    share_of_change: float
    share_of_time: float
    peak_x_H: float
    peak_crest_distance: float
    window: float

    @property
    def concentration(self) -> float:
        """``share_of_change / share_of_time``: > 1 where the changes gather at the crests."""
        return self.share_of_change / self.share_of_time if self.share_of_time > 0 else math.inf


def crest_changes(case: CaseResult, window: float | None = None,
                  quantities: tuple[str, ...] = RATE_QUANTITIES) -> list[CrestChanges]:
    """Where the rates change, for each of ``quantities`` (``Trajectory`` fields).

    ``window`` defaults to a tenth of the period on either side of a crest.
    """
    tr, prof = case.trajectory, case.profile
    crests = crest_positions(case)
    period = case.path.spec["period"]
    window = 0.1 * period if window is None else float(window)
    steady = (tr.t >= prof.take_off) & (tr.t <= prof.take_off + prof.steady)
    on_sine = steady & (tr.x_H >= 0.0) & (tr.x_H <= period)
    idx = np.flatnonzero(on_sine)
    if idx.size < 3:
        raise ValueError("too few samples on the sine during the steady phase")
    near = np.min(np.abs(tr.x_H[:, None] - crests[None, :]), axis=1) <= window
    step_near = near[idx[:-1]] & near[idx[1:]]
    dt = np.diff(tr.t[idx])
    share_of_time = float(np.sum(dt[step_near]) / np.sum(dt))
    out = []
    for q in quantities:
        values = getattr(tr, q)
        steps = np.abs(np.diff(values[idx]))
        k = idx[int(np.argmax(np.abs(values[idx])))]
        out.append(CrestChanges(
            layout=case.layout.value, quantity=q,
            share_of_change=float(np.sum(steps[step_near]) / np.sum(steps)) if np.sum(steps) > 0 else 0.0,
            share_of_time=share_of_time, peak_x_H=float(tr.x_H[k]),
            peak_crest_distance=float(np.min(np.abs(tr.x_H[k] - crests))), window=window))
    return out


def _table(columns, items, last=None) -> str:
    """Fixed-width lines: a header, a units line, a row per item.

    ``columns``: ``(attribute, title, unit, format spec)`` each, the spec
    starting with its alignment and width (``"<11"``, ``">10.3e"``);
    ``last``: ``(title, function of the item)`` of a free last column.
    """
    widths = [re.match(r"[<>]\d+", spec).group() for *_, spec in columns]
    head = " ".join(format(title, w) for (_, title, _, _), w in zip(columns, widths, strict=True))
    units = " ".join(format(unit, w) for (_, _, unit, _), w in zip(columns, widths, strict=True))
    rows = [" ".join(format(getattr(item, attr), spec) for attr, _, _, spec in columns) for item in items]
    if last is not None:
        head += f"  {last[0]}"
        rows = [f"{row}  {last[1](item)}" for row, item in zip(rows, items, strict=True)]
    return "\n".join([head, units, *rows])


_STRAIGHT_LINE_COLUMNS = (
    ("layout", "layout", "", "<11"), ("track_offset", "d [m]", "", ">6.3g"), ("segment", "line", "", "<9"),
    ("max_dbeta", "max|dbeta|", "[rad/s]", ">11.3e"), ("max_dpsi", "max|dpsi|", "[rad/s]", ">10.3e"),
    ("end_heading_offset", "|beta-line| at end", "[rad]", ">19.3e"),
    ("end_psi", "|psi| at end", "[rad]", ">13.3e"))
_CREST_COLUMNS = (
    ("layout", "layout", "", "<11"), ("quantity", "rate", "", "<8"),
    ("share_of_change", "change near crests", "[share]", ">19.3f"),
    ("share_of_time", "time near crests", "[share]", ">17.3f"), ("concentration", "ratio", "", ">6.2f"),
    ("peak_x_H", "x_H of max|rate|", "[m]", ">17.3f"), ("peak_crest_distance", "from crest", "[m]", ">11.3f"))


def straight_lines_table(checks: list[StraightLineRates]) -> str:
    """One line per layout, offset and line: the largest rates and whether the claim holds."""
    return _table(_STRAIGHT_LINE_COLUMNS, checks, ("dbeta = dpsi = 0?", lambda c: "yes" if c.holds else "no"))


def crest_table(changes: list[CrestChanges]) -> str:
    """One line per layout and rate: where its changes happen."""
    return _table(_CREST_COLUMNS, changes)


def claim_table(claim: ClaimCheck) -> str:
    """Per quantity and inclination: the two peaks and what the propelling one is."""
    lines = [f"{'quantity':<9} {'gamma [deg]':>11} {'dragging':>10} {'propelling':>11}  propelling is"]
    for q, rows in claim.comparisons.items():
        for gamma, drag, prop in rows:
            lines.append(f"{q:<9} {math.degrees(gamma):>11.4g} {drag:>10.4f} {prop:>11.4f}  "
                         f"{claim.verdict(drag, prop)}")
    return "\n".join(lines)

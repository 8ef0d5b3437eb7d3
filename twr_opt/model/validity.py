"""Whether a result can be trusted: the model's assumptions and the checks of a run, as a verdict.

The model assumes the drive wheels and the caster stay on the ground (every
normal load positive) and the wheels roll without slipping (the friction each
wheel needs, ``mu_i``, within what the floor gives). A result that breaks one
is computed by a model that no longer describes the robot: it is marked
invalid, with the check, the place and the amount, never shown as if it
were fine. Callers add their own checks (the limits between the nodes of an
optimal profile, the round trip of the paper's case) as further findings.

Without a friction limit given, the friction needed is judged against
``FRICTION_CEILING`` = 1.0: rubber on dry concrete or asphalt reaches 0.7-1.0,
so a motion that needs more slips on any ordinary floor.

Tolerances: the friction needed may exceed its limit by ``FRICTION_TOL``
(relative) and a load fall below its margin by ``LOAD_TOL`` (N) before a check
fails, the same allowance (1e-3) an optimal profile has for its limits between
its nodes; anything beyond is reported.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..util.peaks import peak_rows, stacked

__all__ = ["Finding", "Verdict", "FRICTION_CEILING", "FRICTION_TOL", "LOAD_TOL", "assumption_findings",
           "traction_rows", "verdict_of"]

FRICTION_CEILING = 1.0
FRICTION_TOL = 1e-3  # relative
LOAD_TOL = 0.01  # N: 1e-3 of a wheel's load on the paper's robot


@dataclass(frozen=True)
class Finding:
    """One failed check: which, how far, where.

    Attributes
    ----------
    check : str
        ``"lift-off"``, ``"friction"``, ``"limit between nodes"``, ``"model error"``,
        ``"round trip"``, ...
    message : str
        One line for people: what, how much, where.
    amount : float
        The value found (in the unit of the check).
    limit : float
        What it had to meet.
    t, p : float or None
        Where (s, path parameter), if the check has a place.
    """

    check: str
    message: str
    amount: float
    limit: float
    t: float | None = None
    p: float | None = None

    def as_dict(self) -> dict:
        """Plain numbers for JSON."""
        return {"check": self.check, "message": self.message, "amount": _num(self.amount),
                "limit": _num(self.limit), "t": _num(self.t), "p": _num(self.p)}


@dataclass(frozen=True)
class Verdict:
    """``valid`` when no check failed; ``findings`` say which did, and ``checks``
    which were made."""

    findings: tuple[Finding, ...] = ()
    checks: tuple[str, ...] = ()

    @property
    def valid(self) -> bool:
        return not self.findings

    @property
    def reasons(self) -> list[str]:
        """One line per failed check."""
        return [f"{f.check}: {f.message}" for f in self.findings]

    def with_findings(self, findings: Sequence[Finding], checks: Sequence[str] = ()) -> Verdict:
        """This verdict with more checks made and their failures."""
        return Verdict(self.findings + tuple(findings), tuple(dict.fromkeys(self.checks + tuple(checks))))

    def as_dict(self) -> dict:
        """``{"valid", "reasons", "findings", "checks"}`` for JSON."""
        return {"valid": self.valid, "reasons": self.reasons,
                "findings": [f.as_dict() for f in self.findings], "checks": list(self.checks)}


def _num(x):
    return None if x is None or not np.isfinite(x) else float(x)


def _place(samples: Mapping, k: int) -> tuple[float | None, float | None, str]:
    t = float(samples["t"][k]) if "t" in samples else None
    p = float(samples["p"][k]) if "p" in samples else None
    where = ", ".join(s for s in (f"t = {t:.4g} s" if t is not None else "",
                                  f"p = {p:.4g}" if p is not None else "") if s)
    return t, p, where


def traction_rows(samples: Mapping) -> tuple[list[str], list[str], list]:
    """The loads and the wheels ``samples`` has, and their series as rows of
    ``util.peaks.peak_rows``: -N for the loads, mu where the wheel is loaded (where it
    lifts, mu is meaningless: reported as lift-off), -inf elsewhere."""
    loads = [k for k in ("N1", "N2", "N3") if k in samples]
    wheels = [k for k in ("mu1", "mu2") if k in samples]
    rows = [(samples[name], -1.0, None) for name in loads]
    rows += [(samples[name], 1.0, samples.get(f"N{name[2]}")) for name in wheels]
    return loads, wheels, rows


def assumption_findings(samples: Mapping, friction: float | None = None, lift_off: float = 0.0,
                        ceiling: float = FRICTION_CEILING, per_interval: int | None = None,
                        extremes: tuple[np.ndarray, np.ndarray] | None = None) -> list[Finding]:
    """The model's assumptions on sampled histories.

    Parameters
    ----------
    samples : mapping of str to ndarray (n,)
        ``N1, N2, N3`` (N), ``mu1, mu2`` (-), and ``t`` (s), ``p`` for the place.
    friction : float, optional
        The friction coefficient of the floor; None: judged against ``ceiling``.
    lift_off : float
        The least normal load every wheel and the caster must keep (N, >= 0).
    per_interval : int, optional
        The samples are ``per_interval`` an interval (a dense check): the extremes
        are refined between the samples (``util.peaks``); the place is the nearest sample.
    extremes : (ndarray, ndarray), optional
        The peaks of the rows of ``traction_rows(samples)`` and their samples, where the
        caller took them with its own in one pass (``util.peaks.peak_rows``).
    """
    loads, wheels, rows = traction_rows(samples)
    if not rows:
        return []
    extreme, index = extremes if extremes is not None else _extremes(rows, per_interval)
    found = []
    for name, least, k in zip(loads, -extreme[:len(loads)], index, strict=False):
        if least < lift_off - LOAD_TOL:
            t, p, where = _place(samples, k)
            body = "the caster" if name == "N3" else f"drive wheel {name[1]}"
            found.append(Finding("lift-off", f"{body}'s normal load {name} falls to {least:.4g} N "
                                 f"(it must stay >= {lift_off:g} N) at {where}", least, lift_off, t, p))
    limit = ceiling if friction is None else friction
    what = "the floor's friction coefficient" if friction is not None else \
        f"a plausible ceiling for rubber on a dry floor ({ceiling:g}; give --friction for yours)"
    for name, most, k in zip(wheels, extreme[len(loads):], index[len(loads):], strict=True):
        if most > limit * (1 + FRICTION_TOL):  # -inf where the wheel is never on the ground
            t, p, where = _place(samples, k)
            found.append(Finding("friction", f"drive wheel {name[2]} needs friction {most:.4g} to roll "
                                 f"without slipping, above {what}, at {where}", most, limit, t, p))
    return found


def _extremes(rows: list, per_interval: int | None) -> tuple[np.ndarray, np.ndarray]:
    """The largest of each series of ``rows`` (``util.peaks.peak_rows``) and its sample's
    index (refined between the samples with ``per_interval``)."""
    if per_interval is not None:
        return peak_rows(rows, per_interval)
    series = stacked(rows)
    k = np.argmax(series, axis=1)
    return series[np.arange(series.shape[0]), k], k


def verdict_of(samples: Mapping, friction: float | None = None, lift_off: float = 0.0,
               ceiling: float = FRICTION_CEILING) -> Verdict:
    """The verdict of the model's assumptions alone (``assumption_findings``)."""
    return Verdict(tuple(assumption_findings(samples, friction, lift_off, ceiling)), ("lift-off", "friction"))

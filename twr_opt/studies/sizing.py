"""Which motor: every drive against a duty on both layouts (``twr-opt size``).

For each layout and drive:

- the *minimum time* the drive allows along the path: min-time under its
  envelope (voltage and peak current, ``ocp`` limit ``drive``) and the traction
  limits (no slip, no lift-off), the grid refined until they hold between
  the nodes (``refined_mesh.refine_case``);
- the *duty*: the paper's motion (take-off, 0.3 m/s, braking), that
  minimum-time profile, or the min-energy profile at a given duration (battery
  energy, under the envelope and the RMS rating);
- the *verdict* (``drive.sizing``): peak and RMS current, terminal voltage and
  motor speed against the ratings, battery energy, pass or fail with margins.

The verdict reads the duty by the drive's exact model on a dense grid (the
waits at rest included), not the optimiser's smoothed one, so a limit broken
between the nodes shows. Each optimal motion is
solved on a refined mesh, for every drive; an optimal duty that fails its own
verdict (a wheel slips or lifts, a limit breaks between the nodes) is no duty
to judge a drive on: the record fails with the reason.

Every duty carries the verdict of the model's assumptions (``model.validity``),
as every other command's motion does: an optimal duty its profile's, the paper's
motion ``paper.verdict.motion_verdict`` (no wheel or the caster below ``lift_off``,
the friction each wheel needs within a route segment's own or ``friction``, H within
a segment's speed limit). A record whose duty fails it is *invalid*: it never
passes, its ``reasons`` say why; the paper's motion, the same for every drive,
keeps the drive's ratios and its CSV for a look.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..drive.electrical import Duty, duty_figures, quadrature_weights
from ..drive.params import DriveParams
from ..drive.sizing import SizingVerdict, size_duty
from ..model.layout import Layout
from ..model.loads import parse_load_model
from ..model.params import RobotParams
from ..model.validity import Verdict
from ..ocp import OptimalProfile, PathDynamics
from ..ocp.histories import motion_histories
from ..ocp.spec import DEFAULT_TRACTION
from ..paper.verdict import motion_verdict
from ..path.geometry import Path
from ..path.inverse_kinematics import inverse_kinematics
from ..path.tracking import PathTracking
from ..util.checks import check_integer, check_number
from ..util.progress import Progress, quiet
from .optimization import grades_everywhere
from .refined_mesh import refine_case

__all__ = ["DUTIES", "SizingSettings", "SizingRecord", "size_drives", "dense_samples"]

DUTIES = ("paper", "min-time", "min-energy")
DENSE_SAMPLES = 4001  # samples of an optimal duty for the verdict (exact model, waits included)
TRACTION = tuple(DEFAULT_TRACTION)  # the limit names: friction, lift_off


@dataclass(frozen=True)
class SizingSettings:
    """What ``size_drives`` runs.

    Attributes
    ----------
    duty : {"paper", "min-time", "min-energy"}
        The motion each drive is judged on.
    gamma : float
        Inclination (rad).
    duration : float or None
        ``T`` (s) of the min-energy duty; None: the paper motion's duration.
    layouts : tuple of Layout
    intervals : int
        Collocation intervals of the optimal profiles.
    track_offset : float or None
        ``d`` (m), None for ``l5``.
    wheel_loads : {"dynamic", "paper"}
        The load model (``model.loads``).
    friction, lift_off : float
        The traction limits of the optimal motions (the minimum time, the
        min-energy duty), and what every duty is judged against: each drive
        wheel's friction (where a route segment sets none of its own) and the
        least normal load (N); by default ``ocp.spec.DEFAULT_TRACTION``, so that
        the motion a drive is judged on is one the model describes.
    """

    duty: str = "paper"
    gamma: float = float(np.pi / 24)
    duration: float | None = None
    layouts: tuple[Layout, ...] = tuple(Layout)
    intervals: int = 100
    track_offset: float | None = None
    wheel_loads: str = "dynamic"
    friction: float = DEFAULT_TRACTION["friction"]
    lift_off: float = DEFAULT_TRACTION["lift_off"]

    def __post_init__(self):
        if self.duty not in DUTIES:
            raise ValueError(f"duty must be one of {', '.join(DUTIES)}, got {self.duty!r}")
        gamma = check_number("gamma", self.gamma)
        if abs(gamma) >= np.pi / 2:
            raise ValueError(f"gamma must lie in (-pi/2, pi/2), got {self.gamma!r}")
        check_number("duration", self.duration, positive=True, required=False)
        check_integer("intervals", self.intervals, minimum=2)
        check_number("friction", self.friction, positive=True)
        check_number("lift_off", self.lift_off, non_negative=True)
        if not self.layouts:
            raise ValueError("layouts must name at least one layout")
        object.__setattr__(self, "layouts", tuple(Layout.parse(x) for x in self.layouts))
        object.__setattr__(self, "wheel_loads", parse_load_model(self.wheel_loads))


@dataclass(frozen=True)
class SizingRecord:
    """One drive on one layout.

    Attributes
    ----------
    drive : DriveParams
    layout : Layout
    duty : str
    min_time : OptimalProfile
        Min-time under the drive's envelope (``success`` False, with the
        reason, where the drive cannot carry the robot along the path).
    profile : OptimalProfile or None
        The optimal duty (min-time or min-energy); None for the paper's motion.
    verdict : SizingVerdict or None
        The drive's ratios on the duty; None where the duty could not be computed
        or its profile is invalid (``reason`` says why): the drive fails.
    duty_figures : Duty or None
    samples : dict of ndarray
        The duty's histories on the dense grid (the paper's CSV columns, the
        electrical columns of ``drive.ELECTRICAL_COLUMNS`` and the quadrature weights
        ``quadrature_weight`` (s)).
    reason : str
        Why there is no verdict, or why the duty is invalid ("" otherwise).
    duty_verdict : Verdict or None
        The duty's motion against the model's assumptions (``model.validity``): the
        optimal profile's verdict, or ``motion_verdict`` of the paper's motion; None
        where no motion was found.
    """

    drive: DriveParams
    layout: Layout
    duty: str
    min_time: OptimalProfile
    profile: OptimalProfile | None
    verdict: SizingVerdict | None
    duty_figures: Duty | None
    samples: dict
    reason: str = ""
    duty_verdict: Verdict | None = None

    @property
    def valid(self) -> bool:
        """The duty is a motion the model describes (its verdict holds)."""
        return self.duty_verdict is not None and self.duty_verdict.valid

    @property
    def invalid(self) -> bool:
        """A duty was found, and it fails the model's assumptions (or its profile's checks)."""
        return self.duty_verdict is not None and not self.duty_verdict.valid

    @property
    def passed(self) -> bool:
        """The duty is valid and the drive carries it on this layout within every rating."""
        return self.valid and self.verdict is not None and self.verdict.passed

    @property
    def reasons(self) -> list[str]:
        """Why the record fails: the duty's invalidity, then the ratings exceeded (empty if it passes)."""
        head = [self.reason] if self.reason else []
        return head + (list(self.verdict.reasons) if self.verdict is not None else [])

    @property
    def minimum_time(self) -> float | None:
        """The shortest valid run along the path this drive allows (s), under the traction
        limits, its limits held between the nodes; None if there is none."""
        return self.min_time.duration if self.min_time.valid else None


def dense_samples(profile: OptimalProfile, n: int = DENSE_SAMPLES) -> tuple[dict, np.ndarray]:
    """An optimal profile on a uniform grid of ``n`` times, with trapezoid weights (s)."""
    t = np.linspace(0.0, profile.duration, n)
    return profile.sample(t), quadrature_weights(t)


def _paper_duty(dynamics: PathDynamics, traj, settings: SizingSettings,
                params: RobotParams) -> tuple[dict, np.ndarray, Verdict, str]:
    """The paper's motion as a duty: its histories, trapezoid weights (s), its verdict
    (``motion_verdict`` against the settings' traction limits) and why it is invalid."""
    h = motion_histories(dynamics, traj.t, traj.p, traj.dp, traj.ddp, settings.gamma, params.vector())
    verdict = motion_verdict(dynamics.tracking.path, h, settings.friction, settings.lift_off)
    reason = "" if verdict.valid else "the paper duty is INVALID: " + "; ".join(verdict.reasons)
    return h, quadrature_weights(traj.t), verdict, reason


def size_drives(params: RobotParams, drives: Sequence[DriveParams], path: Path, settings: SizingSettings,
                progress: Progress = quiet) -> list[SizingRecord]:
    """Every drive of ``drives`` on every layout of ``settings`` (module notes).

    A drive that cannot hold the robot, or whose duty the optimiser cannot
    find (an RMS rating no profile meets, say), gets a record without a
    verdict and the reason: it fails, it is never passed silently.
    """
    if not drives:
        raise ValueError("no drive to size: give at least one drive file")
    names = [d.name for d in drives]
    if len(set(names)) != len(names):
        raise ValueError(f"two drives share a name: {names}")
    records = []
    traction = {"friction": settings.friction, "lift_off": settings.lift_off}
    graded = grades_everywhere(path)
    for layout in settings.layouts:
        tracking = PathTracking(path, params, layout, settings.track_offset)
        dynamics = PathDynamics(tracking, wheel_loads=settings.wheel_loads)
        traj, _ = inverse_kinematics(tracking, n=2001)  # the paper's motion: a duty, and the default T
        paper = None
        for drive in drives:
            label = f"{layout.value}, {drive.name}: "
            # (a route that grades every segment takes no gamma: settings.gamma is its first's)
            values = ({} if graded else {"gamma": settings.gamma}) | {"drive": drive, **traction}
            fastest, _ = refine_case(dynamics, "min-time", ("drive", *TRACTION), values,
                                     intervals=settings.intervals, progress=progress, label=label)
            found = f"{fastest.duration:.3f} s" + ("" if fastest.valid else ", INVALID")
            progress(f"{label}min-time " + (found if fastest.success else f"none ({fastest.message})"))
            profile, reason = None, ""
            if settings.duty == "paper":
                if paper is None:  # the same motion for every drive: judged once
                    paper = _paper_duty(dynamics, traj, settings, params)
                    if paper[3]:
                        progress(f"{layout.value}: {paper[3]}")
                samples, weights, judged, reason = paper
            elif settings.duty == "min-time":
                profile = fastest
            else:
                T = settings.duration or traj.duration
                profile, _ = refine_case(dynamics, "min-energy", ("drive", "current_rms", *TRACTION),
                                         values | {"duration": T}, intervals=settings.intervals,
                                         progress=progress, label=label)
                progress(f"{label}min-energy at T = {T:.3f} s: "
                         + (f"{profile.battery_energy:.2f} J" if profile.success else profile.message))
            if profile is not None:
                if not profile.valid:
                    why = "; ".join(profile.verdict.reasons) if profile.success else profile.message
                    reason = f"no valid {settings.duty} duty: {profile.status}: {why}"
                    records.append(SizingRecord(drive, layout, settings.duty, fastest, profile, None, None,
                                                {}, reason, profile.verdict if profile.success else None))
                    continue
                samples, weights = dense_samples(profile)
                judged = profile.verdict
            duty = duty_figures(drive, samples, weights)
            verdict = size_duty(drive, duty)
            records.append(SizingRecord(drive, layout, settings.duty, fastest, profile, verdict, duty,
                                        samples | duty.columns | {"quadrature_weight": weights}, reason,
                                        judged))
    return records

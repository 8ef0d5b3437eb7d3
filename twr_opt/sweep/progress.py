"""Progress of a sweep (points done, failures, rate, time left, one line at a time) and its summary."""

from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ["SweepProgress", "format_duration", "sweep_summary"]


def format_duration(seconds: float) -> str:
    """``42 s``, ``3 min 05 s``, ``2 h 07 min``."""
    if seconds != seconds or seconds == float("inf"):
        return "?"
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds // 60 % 60:02d} min"


class SweepProgress:
    """Counts finished points and reports at most every ``every`` seconds.

    Parameters
    ----------
    total : int
        Points of the whole grid.
    done : int
        Points already done when this run started (a resume).
    failed : int
        Failures among those.
    report : callable
        Takes one line (no newline).
    every : float
        Seconds between reports; the last point is always reported.
    """

    def __init__(self, total: int, done: int, failed: int, report: Callable[[str], None],
                 every: float = 1.0):
        self.total, self.done, self.failed = total, done, failed
        self.report, self.every = report, every
        self.solved_here = 0
        self._start = time.perf_counter()
        self._last = -float("inf")

    @property
    def rate(self) -> float:
        """Points per second in this run, from its start (cluster start-up and builds included)."""
        elapsed = time.perf_counter() - self._start
        return self.solved_here / elapsed if elapsed > 0 else float("nan")

    def line(self) -> str:
        rate = self.rate
        left = (self.total - self.done) / rate if rate > 0 else float("inf")
        return (f"{self.done}/{self.total} points ({self.failed} failed), {rate:.3g} points/s, "
                f"~{format_duration(left)} left")

    def update(self, success: bool) -> None:
        self.done += 1
        self.solved_here += 1
        self.failed += not success
        now = time.perf_counter()
        if now - self._last >= self.every or self.done >= self.total:
            self._last = now
            self.report(self.line())


def sweep_summary(rows: list[dict], mesh: str = "refined") -> str:
    """Per layout of the rows (``store.columns``): points solved, how many of them are
    valid, and the best valid point; then the failures by status and the invalid
    points' first reason, most frequent first; on a ``fixed`` mesh, where a limit
    broke between the nodes, the way to refine."""
    lines = []
    for layout in dict.fromkeys(r["layout"] for r in rows):
        mine = [r for r in rows if r["layout"] == layout]
        solved = [r for r in mine if r["success"]]
        good = [r for r in solved if r.get("valid")]
        line = f"{layout:<11} {len(solved)}/{len(mine)} solved, {len(good)} valid"
        if good:
            best = min(good, key=lambda r: r["objective"])
            line += (f", best valid objective {best['objective']:.6g} at id {best['id']} "
                     f"(index {best['index']})")
        lines.append(line)
    invalid: dict[str, int] = {}
    for r in rows:
        if r["success"] and not r.get("valid"):
            reason = (r.get("reasons") or "?").split(" | ")[0].split(":")[0]
            invalid[reason] = invalid.get(reason, 0) + 1
    if invalid:
        lines.append("invalid: " + ", ".join(f"{n} x {s}" for s, n in sorted(invalid.items(),
                                                                           key=lambda x: -x[1])))
        if mesh == "fixed" and invalid.keys() & {"limit between nodes", "friction", "lift-off"}:
            # The NLP holds its limits and traction at its points only: between them they may break.
            lines.append("(on the fixed mesh the limits and the traction hold at the nodes only: "
                         "--mesh refined, the default, refines each point until they hold between them)")
    failures: dict[str, int] = {}
    for r in rows:
        if not r["success"]:
            failures[r["status"]] = failures.get(r["status"], 0) + 1
    if failures:
        lines.append("failed: " + ", ".join(f"{n} x {s}" for s, n in sorted(failures.items())))
    return "\n".join(lines)

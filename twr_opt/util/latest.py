"""``Latest``: a dict that keeps its latest few entries (a sweep walks through designs and durations)."""

from __future__ import annotations

__all__ = ["Latest"]


class Latest(dict):
    """A dict of at most ``size`` entries: a new key beyond them drops the oldest."""

    def __init__(self, size: int):
        super().__init__()
        self.size = size

    def __setitem__(self, key, value) -> None:
        if key not in self and len(self) >= self.size:
            self.pop(next(iter(self)))
        super().__setitem__(key, value)

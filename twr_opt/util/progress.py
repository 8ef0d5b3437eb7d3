"""Progress callbacks: long work reports one line at a time to a callable."""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["Progress", "quiet"]

Progress = Callable[[str], None]


def quiet(_: str) -> None:
    """The progress callback that reports nothing (the default of the library)."""

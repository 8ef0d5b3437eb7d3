"""The two layouts of the chassis (Noga, Fig. 2)."""

from __future__ import annotations

import enum

__all__ = ["Layout"]


# Not enum.StrEnum (ruff UP042): it would change str() and format() of the
# members, which callers may print; the (str, Enum) mix-in keeps them.
class Layout(str, enum.Enum):  # noqa: UP042
    """Where the centre of mass S sits relative to the drive axle.

    ``DRAGGING``: S (and the caster) behind the axle, wheel 1 on the right.
    ``PROPELLING``: S (and the caster) ahead of the axle, wheel 1 on the left;
    the same chassis driven caster-first (docs/conventions.md).
    """

    DRAGGING = "dragging"
    PROPELLING = "propelling"

    @classmethod
    def parse(cls, value: Layout | str) -> Layout:
        """Accept a Layout or its name; anything else is a ValueError."""
        if isinstance(value, cls):
            return value
        if isinstance(value, str):
            try:
                return cls(value.strip().lower())
            except ValueError:
                pass
        raise ValueError(f"unknown layout {value!r}: expected 'dragging' or 'propelling'")

    @property
    def sign(self) -> int:
        """+1 when S, D lie ahead of A (propelling), -1 when behind (dragging)."""
        return 1 if self is Layout.PROPELLING else -1

    @property
    def wheel1_side(self) -> int:
        """+1 if wheel 1 is on the left of the direction of travel, -1 if on the right."""
        return 1 if self is Layout.PROPELLING else -1

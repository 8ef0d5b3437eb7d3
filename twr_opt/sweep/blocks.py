"""Handing the points of a sweep to workers in contiguous blocks, with stealing.

The points come in ``SweepDefinition.submission_order``, where neighbours
are one step apart and each geometry is one run. Each worker gets one
contiguous block (equal shares to start with) and takes its points front to
back, so that it re-solves warm from a near neighbour and builds as few
problems as possible (a block rarely spans two geometries). A worker whose
block runs out takes the back half of the largest block left (the owner
keeps the front, where it is warm), unless those points need a problem the
thief has not built and are too few to pay for building it. The points of
a worker that leaves go to the next worker that needs work. This is
affinity scheduling (Markatos and LeBlanc, 1994), stealing halves: balance
at the end, locality within.
"""

from __future__ import annotations

import math

__all__ = ["BlockDispatcher"]


class BlockDispatcher:
    """Indices ``0 .. n-1`` handed out to named owners (module notes).

    Parameters
    ----------
    n : int
        Number of points.
    owners : list of str
        The workers at the start; each gets an equal contiguous share.
    groups : list, optional
        A label per index: the problem it needs (``structure_key``). A worker
        steals points of a problem it has not built yet only from a block of at
        least ``foreign_min`` points (set by the runner from the measured build
        and point times), since it must build that problem first.
    """

    def __init__(self, n: int, owners: list[str], groups: list | None = None):
        self._blocks: dict[str, list[int]] = {}  # owner -> [next, end)
        self._free: list[list[int]] = []  # blocks nobody owns
        self._groups = list(groups) if groups is not None else [None] * n
        if len(self._groups) != n:
            raise ValueError(f"{len(self._groups)} groups for {n} points")
        self._known: dict[str, set] = {}  # owner -> groups it has taken points of
        self.foreign_min = 2
        owners = list(dict.fromkeys(owners))
        if not owners:
            self._free = [[0, n]] if n else []
            return
        edges = [round(k * n / len(owners)) for k in range(len(owners) + 1)]
        for owner, start, end in zip(owners, edges[:-1], edges[1:], strict=True):
            if end > start:
                self._blocks[owner] = [start, end]

    @property
    def remaining(self) -> int:
        """Points not handed out yet."""
        return sum(e - s for s, e in self._blocks.values()) + sum(e - s for s, e in self._free)

    def take(self, owner: str) -> int | None:
        """The next index for ``owner``, or None when there is nothing it may take."""
        block = self._blocks.get(owner)
        if block is None or block[0] >= block[1]:
            block = self._new_block(owner)
            if block is None:
                return None
        index = block[0]
        block[0] += 1
        self._known.setdefault(owner, set()).add(self._groups[index])
        return index

    def _new_block(self, owner: str) -> list[int] | None:
        self._blocks.pop(owner, None)
        if self._free:
            block = max(self._free, key=lambda b: b[1] - b[0])
            self._free.remove(block)
        else:
            known = self._known.get(owner, set())
            candidates = []
            for name, (start, end) in self._blocks.items():
                size = end - start
                if size < 2:
                    continue  # a single point left: its owner is about to take it
                middle = start + math.ceil(size / 2)
                foreign = not set(self._groups[middle:end]) <= known
                if foreign and size < self.foreign_min:
                    continue  # too few points to pay for building their problem
                candidates.append((size, name, middle))
            if not candidates:
                return None
            _, victim, middle = max(candidates)
            start, end = self._blocks[victim]
            self._blocks[victim] = [start, middle]
            block = [middle, end]
        self._blocks[owner] = block
        return block

    def release(self, owner: str) -> None:
        """``owner`` left: the rest of its block goes to whoever needs work next."""
        block = self._blocks.pop(owner, None)
        if block is not None and block[1] > block[0]:
            self._free.append(block)

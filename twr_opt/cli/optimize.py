"""``twr-opt optimize``: placeholder until its issue lands (being written now)."""

from __future__ import annotations


def register(sub) -> None:
    parser = sub.add_parser("optimize", help="(in progress)")
    parser.set_defaults(run=run)


def run(args) -> int:
    raise ValueError("'optimize' is not available yet")

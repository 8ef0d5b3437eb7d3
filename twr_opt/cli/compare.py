"""``twr-opt compare``: placeholder until its issue lands (being written now)."""

from __future__ import annotations


def register(sub) -> None:
    parser = sub.add_parser("compare", help="(in progress)")
    parser.set_defaults(run=run)


def run(args) -> int:
    raise ValueError("'compare' is not available yet")

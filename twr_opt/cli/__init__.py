"""The ``twr-opt`` command line.

Each sub-command lives in its own module with ``register(subparsers)``,
which adds its parser and sets ``run``. Errors a user can fix (a
``ValueError``) end the command with one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import sys

from . import audit, compare, optimize, paper, params, size, sweep

__all__ = ["main", "build_parser"]

COMMANDS = [params, audit, paper, optimize, compare, sweep, size]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="twr-opt",
        description="Kinematics, dynamics and optimal motion of two-wheeled mobile robots "
                    "(after Noga).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in COMMANDS:
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except ValueError as exc:
        print(f"twr-opt {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"twr-opt {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

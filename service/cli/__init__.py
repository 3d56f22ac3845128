"""The ``gridpilot`` command line.

Each command group lives in its own module exposing ``register(subparsers)``; a
command's handler takes the parsed arguments and returns the exit code. Modules
import their heavy dependencies inside the handlers, so ``gridpilot planners``
never loads FastAPI or SQLAlchemy.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from gridpilot.plugins.errors import GridpilotError

__all__ = ["main"]

#: Modules under ``service.cli`` that add commands, in help order.
COMMAND_MODULES = ("planning", "navigate", "serve", "bench", "db", "calibrate")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gridpilot",
        description="Choose, run and measure heuristic search planners on grids.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(f"gridpilot.service.cli.{name}").register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the process exit code."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args))
    except GridpilotError as exc:
        print(f"gridpilot: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("gridpilot: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

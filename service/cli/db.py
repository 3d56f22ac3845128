"""Database commands: ``gridpilot db upgrade [--db URL]`` and ``gridpilot db current``."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register"]


def register(subparsers: Any) -> None:
    db = subparsers.add_parser("db", help="database schema (Alembic migrations)")
    sub = db.add_subparsers(dest="db_command", metavar="SUBCOMMAND", required=True)
    for name, handler, text in (
        ("upgrade", _upgrade, "migrate the database to the newest schema"),
        ("current", _current, "print the database's schema revision and the newest one"),
    ):
        p = sub.add_parser(name, help=text)
        p.add_argument(
            "--db",
            metavar="URL",
            default=None,
            help="database URL (default: GRIDPILOT_DATABASE_URL or ./gridpilot.sqlite3)",
        )
        p.set_defaults(handler=handler)


def _upgrade(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.db.base import make_engine
    from gridpilot.benchmarks.db.migrate import current_revision, upgrade

    engine = make_engine(args.db)
    try:
        before = current_revision(engine)
        upgrade(engine)
        after = current_revision(engine)
    finally:
        engine.dispose()
    print(
        f"database at revision {after}"
        + (f" (was {before})" if before != after else " (up to date)")
    )
    return 0


def _current(args: argparse.Namespace) -> int:
    from gridpilot.benchmarks.db.base import make_engine
    from gridpilot.benchmarks.db.migrate import current_revision, head_revision

    engine = make_engine(args.db)
    try:
        print(f"current {current_revision(engine)}, head {head_revision()}")
    finally:
        engine.dispose()
    return 0

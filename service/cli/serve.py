"""``gridpilot serve``: run the plan service with uvicorn."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register"]


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "serve",
        help="run the HTTP plan service",
        description=(
            "Run the plan service (OpenAPI docs at /docs). Settings come from GRIDPILOT_* "
            "environment variables; the database defaults to gridpilot.sqlite3 in the "
            "working directory and is migrated at start."
        ),
    )
    parser.add_argument("--host", default=None, help="address to bind (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=None, help="TCP port (default 8000)")
    parser.add_argument("--workers", type=int, default=None, help="planning worker processes")
    parser.add_argument("--db", default=None, help="database URL (GRIDPILOT_DATABASE_URL)")
    parser.add_argument("--log-level", default="info", help="uvicorn log level")
    parser.set_defaults(handler=serve)


def _log_to_stderr(level: str) -> None:
    # uvicorn configures only its own loggers: without this, the compile progress
    # of a first start (gridpilot.warmup) would not reach the console.
    import logging

    logger = logging.getLogger("gridpilot")
    if not logger.handlers:
        handler = logging.StreamHandler()
        handler.setFormatter(logging.Formatter("%(levelname)s:     %(name)s: %(message)s"))
        logger.addHandler(handler)
        logger.propagate = False
    logger.setLevel(level.upper())


def serve(args: argparse.Namespace) -> int:
    import uvicorn

    from gridpilot.service.app import create_app
    from gridpilot.service.settings import Settings

    overrides: dict[str, Any] = {}
    for key, value in (("host", args.host), ("port", args.port), ("workers", args.workers)):
        if value is not None:
            overrides[key] = value
    if args.db is not None:
        overrides["database_url"] = args.db
    settings = Settings(**overrides)
    _log_to_stderr(args.log_level)
    uvicorn.run(
        create_app(settings),
        host=settings.host,
        port=settings.port,
        log_level=args.log_level,
        access_log=False,
        # The service answers fast: keep-alive connections are worth keeping.
        timeout_keep_alive=30,
    )
    return 0

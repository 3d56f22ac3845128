"""``gridpilot serve``: run the plan service with uvicorn.

Safe by default: with no API key configured the service is open to anyone who can
reach it, so it binds loopback only, and a non-loopback ``--host`` is refused unless
keys are set (``GRIDPILOT_API_KEYS`` or ``GRIDPILOT_API_KEYS_FILE``) or ``--insecure``
(``GRIDPILOT_INSECURE=true``) says so on purpose. The Docker image binds 0.0.0.0
and so refuses to start under the same rule. On SIGTERM running requests get
``shutdown_grace_s`` to finish while new ones are answered 503.
"""

from __future__ import annotations

import argparse
import ipaddress
import logging
import sys
from types import FrameType
from typing import Any

__all__ = ["exposure_problem", "register"]

log = logging.getLogger("gridpilot.service")


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "serve",
        help="run the HTTP plan service",
        description=(
            "Run the plan service (OpenAPI docs at /docs). Settings come from GRIDPILOT_* "
            "environment variables; the database defaults to gridpilot.sqlite3 in the "
            "working directory and is migrated at start. Without API keys it binds "
            "loopback only."
        ),
    )
    parser.add_argument("--host", default=None, help="address to bind (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=None, help="TCP port (default 8000)")
    parser.add_argument("--workers", type=int, default=None, help="planning worker processes")
    parser.add_argument("--db", default=None, help="database URL (GRIDPILOT_DATABASE_URL)")
    parser.add_argument("--log-level", default="info", help="uvicorn log level")
    parser.add_argument(
        "--insecure",
        action="store_true",
        default=None,
        help="allow a non-loopback --host with no API keys: anyone who reaches it may "
        "upload and delete maps (GRIDPILOT_INSECURE)",
    )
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


def _is_loopback(host: str) -> bool:
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False  # a host name: it may resolve to anything


def exposure_problem(host: str, *, keys: int, insecure: bool) -> str | None:
    """Why the server must not bind ``host``, or ``None`` when it may."""
    if _is_loopback(host) or keys > 0 or insecure:
        return None
    return (
        f"refusing to listen on {host}: no API key is configured, so anyone who can reach "
        "the port could upload and delete maps and activate calibrations. Set "
        "GRIDPILOT_API_KEYS='KEY:admin,...' (or GRIDPILOT_API_KEYS_FILE), bind 127.0.0.1, "
        "or pass --insecure (GRIDPILOT_INSECURE=true) if that is what you want"
    )


def serve(args: argparse.Namespace) -> int:
    # Only what reading the settings and listening need: the application itself is
    # imported and built behind the open port (service/boot.py).
    import uvicorn

    from gridpilot.service.boot import BootApp
    from gridpilot.service.keys import KeyRing
    from gridpilot.service.settings import Settings

    overrides: dict[str, Any] = {}
    for key, value in (
        ("host", args.host),
        ("port", args.port),
        ("workers", args.workers),
        ("insecure", args.insecure),
    ):
        if value is not None:
            overrides[key] = value
    if args.db is not None:
        overrides["database_url"] = args.db
    settings = Settings(**overrides)
    try:
        keys = KeyRing.load(settings.api_keys.get_secret_value(), settings.api_keys_file)
    except (OSError, ValueError) as exc:
        print(f"gridpilot serve: API keys: {exc}", file=sys.stderr)
        return 2
    problem = exposure_problem(settings.host, keys=len(keys), insecure=settings.insecure)
    if problem is not None:
        print(f"gridpilot serve: {problem}", file=sys.stderr)
        return 2
    if not keys.enabled and not _is_loopback(settings.host):
        log.warning("listening on %s with no API keys (--insecure)", settings.host)
    _log_to_stderr(args.log_level)
    boot = BootApp(lambda: _build(settings))
    config = uvicorn.Config(
        boot,
        host=settings.host,
        port=settings.port,
        log_level=args.log_level,
        access_log=False,
        # The service answers fast: keep-alive connections are worth keeping.
        timeout_keep_alive=30,
        timeout_graceful_shutdown=max(1, round(settings.shutdown_grace_s)),
    )
    server = _draining_server(config, boot)
    boot.on_failure = lambda: setattr(server, "should_exit", True)
    server.run()
    if boot.failure is not None:
        print(f"gridpilot serve: the service failed to start: {boot.failure}", file=sys.stderr)
        return 1
    return 0


def _build(settings: Any) -> tuple[Any, Any]:
    from gridpilot.service.app import create_app

    app = create_app(settings)
    return app, app.state.drain


def _draining_server(config: Any, boot: Any) -> Any:
    """uvicorn's server, telling the app to refuse new requests on the exit signal."""
    import uvicorn

    class DrainingServer(uvicorn.Server):
        def handle_exit(self, sig: int, frame: FrameType | None) -> None:
            boot.drain()
            super().handle_exit(sig, frame)

    return DrainingServer(config)

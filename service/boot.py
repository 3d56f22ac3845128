"""What ``gridpilot serve`` listens with while the application is still loading.

Importing the application (FastAPI, SQLAlchemy, numba and every planner) and
opening its database take seconds, more on a first start or a busy machine. So the
server does not wait for them: uvicorn serves a :class:`BootApp` at once, which
builds the real application in a thread, runs its lifespan, and from then on hands
every request to it. Until then:

- ``GET`` or ``HEAD /healthz`` answers 200 (the process is up);
- ``/readyz`` answers 503 ``not_ready``, and every other route 503 ``unavailable``,
  as ``application/problem+json`` with ``Retry-After: 1``.

If the application fails to load, the error is logged and the server stops (a
supervisor sees the exit, as it would without this). This module imports nothing
of the application, so that the port opens within a second of the command.
"""

from __future__ import annotations

import asyncio
import json
import logging
import sys
import time
import uuid
from collections.abc import Callable
from typing import Any, Protocol

__all__ = ["BootApp", "Drain"]

log = logging.getLogger("gridpilot.service")

#: The GIL switch interval while loading (the application sets the same): the
#: loading thread hands the GIL to the event loop often enough for /healthz.
SWITCH_INTERVAL_S = 0.001

Scope = dict[str, Any]
Receive = Callable[[], Any]
Send = Callable[[dict[str, Any]], Any]


class Drain(Protocol):
    """The application's draining switch (:class:`gridpilot.service.safety.Drain`)."""

    def start(self) -> None: ...


#: Builds the application: the ASGI app and its draining switch.
Build = Callable[[], tuple[Any, Drain]]


def _problem(status: int, code: str, detail: str, **extra: Any) -> bytes:
    # The shape of gridpilot.service.problems.problem_body (a test keeps them equal),
    # written here because that module imports the application's dependencies.
    body = {
        "type": "https://gridpilot.dev/problems/" + code,
        "title": "Service unavailable",
        "status": status,
        "detail": detail,
        "code": code,
        **extra,
    }
    return json.dumps(body).encode()


class BootApp:
    """An ASGI app that stands in for the application until it is loaded (see the
    module docstring); ``build`` runs in a thread."""

    def __init__(self, build: Build) -> None:
        self._build = build
        self._app: Any = None
        self._drain: Drain | None = None
        self._draining = False
        self._loading: asyncio.Task[None] | None = None
        self._inbox: asyncio.Queue[dict[str, Any]] | None = None
        self._lifespan: asyncio.Task[None] | None = None
        self._stopped = asyncio.Event()
        self.started_at = time.monotonic()
        #: Why loading failed (``None``: it did not); the server stops when it does.
        self.failure: str | None = None
        #: Called when loading fails (``gridpilot serve`` stops the server).
        self.on_failure: Callable[[], None] = lambda: None

    @property
    def loaded(self) -> bool:
        return self._app is not None

    def drain(self) -> None:
        """New requests get 503 ``shutting_down`` (the server's exit signal calls this)."""
        self._draining = True
        if self._drain is not None:
            self._drain.start()

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "lifespan":
            await self._serve_lifespan(receive, send)
        elif self._app is not None:
            await self._app(scope, receive, send)
        elif scope["type"] == "http":
            await self._answer_while_loading(scope, send)

    # -- lifespan ----------------------------------------------------------------

    async def _serve_lifespan(self, receive: Receive, send: Send) -> None:
        while True:
            message = await receive()
            if message["type"] == "lifespan.startup":
                sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL_S))
                self._loading = asyncio.create_task(self._load())
                await send({"type": "lifespan.startup.complete"})
            elif message["type"] == "lifespan.shutdown":
                await self._shut_down()
                await send({"type": "lifespan.shutdown.complete"})
                return

    async def _load(self) -> None:
        loop = asyncio.get_running_loop()
        try:
            app, drain = await loop.run_in_executor(None, self._build)
            self._inbox = asyncio.Queue()
            started: asyncio.Future[None] = loop.create_future()
            self._lifespan = asyncio.create_task(self._run_lifespan(app, started))
            await self._inbox.put({"type": "lifespan.startup"})
            await started
        except Exception as exc:
            log.exception("the application failed to start")
            self.failure = f"{type(exc).__name__}: {exc}"
            self.on_failure()
            return
        self._drain = drain
        if self._draining:
            drain.start()
        self._app = app
        log.info("application loaded %.1f s after the port opened", self.elapsed_s)

    async def _run_lifespan(self, app: Any, started: asyncio.Future[None]) -> None:
        inbox = self._inbox
        assert inbox is not None

        async def send(message: dict[str, Any]) -> None:
            kind = message["type"]
            if kind == "lifespan.startup.complete":
                started.set_result(None)
            elif kind == "lifespan.startup.failed":
                started.set_exception(RuntimeError(message.get("message") or "startup failed"))
            elif kind.startswith("lifespan.shutdown"):
                self._stopped.set()

        try:
            await app({"type": "lifespan", "asgi": {"version": "3.0"}, "state": {}},
                      inbox.get, send)  # fmt: skip
        except Exception as exc:
            if not started.done():
                started.set_exception(exc)
            elif started.exception() is None:  # after a good start (else _load logs it)
                log.exception("the application's lifespan failed")
        finally:
            self._stopped.set()

    async def _shut_down(self) -> None:
        if self._loading is not None:
            await self._loading  # a half-built application cannot be stopped cleanly
        if self._lifespan is not None and self._inbox is not None and self.failure is None:
            await self._inbox.put({"type": "lifespan.shutdown"})
            await self._stopped.wait()
            await self._lifespan

    # -- requests while loading -------------------------------------------------

    @property
    def elapsed_s(self) -> float:
        return time.monotonic() - self.started_at

    async def _answer_while_loading(self, scope: Scope, send: Send) -> None:
        path, method = scope.get("path"), scope.get("method")
        headers = [(b"x-request-id", uuid.uuid4().hex.encode())]
        if self._draining:
            status, kind = 503, b"application/problem+json"
            body = _problem(503, "shutting_down", "the server is shutting down")
            headers.append((b"connection", b"close"))
        elif path == "/healthz" and method in ("GET", "HEAD"):
            status, kind, body = 200, b"application/json", b'{"status":"ok"}'
        else:
            status, kind = 503, b"application/problem+json"
            detail = f"the service is starting (loading for {self.elapsed_s:.1f} s); retry shortly"
            if path == "/readyz":
                body = _problem(503, "not_ready", detail, checks={"application": "loading"},
                                ready_planners=[], compiling_planners=[])  # fmt: skip
            else:
                body = _problem(503, "unavailable", detail)
            headers.append((b"retry-after", b"1"))
        headers += [(b"content-type", kind), (b"content-length", str(len(body)).encode())]
        await send({"type": "http.response.start", "status": status, "headers": headers})
        await send({"type": "http.response.body", "body": b"" if method == "HEAD" else body})

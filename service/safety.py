"""The outermost middleware: a request id on every request, problem+json for every
unexpected exception, and 503 for new requests while the server drains.

Every reply carries ``X-Request-ID`` (the client's, when it sent a short printable
one, else a fresh one). An exception no handler knows becomes a 500
``internal_error`` problem whose body names that id, and the traceback is logged
with the same id, so a user's report leads to the log line; nothing of the
exception reaches the client. After :meth:`Drain.start` (SIGTERM) requests already
running finish; new ones get 503 ``shutting_down`` with ``Connection: close``.
"""

from __future__ import annotations

import logging
import re
import uuid

from starlette.responses import Response
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from gridpilot.service.problems import ShuttingDownError, error_response, problem_response

__all__ = ["REQUEST_ID_HEADER", "Drain", "SafetyMiddleware", "request_id"]

log = logging.getLogger("gridpilot.service")

REQUEST_ID_HEADER = "x-request-id"
_SCOPE_KEY = "gridpilot.request_id"
_CLIENT_ID = re.compile(r"[A-Za-z0-9._:-]{1,64}")


class Drain:
    """Whether the server is shutting down (uvicorn's exit signal sets it)."""

    def __init__(self) -> None:
        self.draining = False

    def start(self) -> None:
        self.draining = True


def request_id(scope: Scope) -> str:
    """The id :class:`SafetyMiddleware` gave this request ('-' outside it)."""
    return str(scope.get(_SCOPE_KEY, "-"))


def _incoming_id(scope: Scope) -> str:
    for name, value in scope.get("headers", ()):
        if name == REQUEST_ID_HEADER.encode():
            text = str(value.decode("latin-1"))
            if _CLIENT_ID.fullmatch(text):
                return text
    return uuid.uuid4().hex


class SafetyMiddleware:
    """Request ids, the catch-all 500, and draining (see the module docstring)."""

    def __init__(self, app: ASGIApp, *, drain: Drain) -> None:
        self.app = app
        self.drain = drain

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        rid = _incoming_id(scope)
        scope[_SCOPE_KEY] = rid
        started = [False]

        async def send_with_id(message: Message) -> None:
            if message["type"] == "http.response.start":
                started[0] = True
                headers = list(message.get("headers", ()))
                headers.append((REQUEST_ID_HEADER.encode(), rid.encode()))
                if self.drain.draining:
                    headers.append((b"connection", b"close"))
                message = {**message, "headers": headers}
            await send(message)

        if self.drain.draining:
            await _send(send_with_id, error_response(
                ShuttingDownError("the server is shutting down; retry on another instance")
            ))  # fmt: skip
            return
        try:
            await self.app(scope, receive, send_with_id)
        except Exception:
            log.exception("unexpected error answering %s %s (request id %s)",
                          scope.get("method"), scope.get("path"), rid)  # fmt: skip
            if started[0]:
                raise  # the reply is half sent: only the server can end the connection
            await _send(send_with_id, problem_response(
                500, "internal_error",
                f"an unexpected error occurred; report request id {rid} to the operator",
                request_id=rid,
            ))  # fmt: skip


async def _send(send: Send, response: Response) -> None:
    await send(
        {
            "type": "http.response.start",
            "status": response.status_code,
            "headers": response.raw_headers,
        }
    )
    await send({"type": "http.response.body", "body": response.body})

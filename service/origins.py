"""Cross-site request defence for the routes that change state.

A browser lets any page send a "simple" cross-origin POST (``text/plain``,
form or multipart bodies, no preflight), with the user's ambient credentials. So a
request with an unsafe method (POST, PUT, PATCH, DELETE) is refused:

- with 403 ``cross_origin`` when its ``Origin`` header (which browsers always
  send on such requests) is neither the server's own origin nor in the
  ``allowed_origins`` setting;
- with 415 ``unsupported_media_type`` when it has a body that is neither JSON
  nor ``multipart/form-data`` (a ``text/plain`` body is what a form-less
  cross-site page can send).

Requests without ``Origin`` (curl, the CLI, server-to-server) pass the first check.
CORS stays off unless the ``cors`` setting turns Starlette's middleware on for
``allowed_origins``.
"""

from __future__ import annotations

from fastapi import FastAPI
from starlette.middleware.cors import CORSMiddleware
from starlette.types import ASGIApp, Receive, Scope, Send

from gridpilot.service.problems import (
    CrossOriginError,
    UnsupportedMediaTypeError,
    error_response,
)
from gridpilot.service.settings import Settings

__all__ = ["OriginGuardMiddleware", "install_cors"]

UNSAFE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})


def _header(scope: Scope, name: bytes) -> str | None:
    for key, value in scope.get("headers", ()):
        if key == name:
            return str(value.decode("latin-1"))
    return None


def _has_body(scope: Scope) -> bool:
    length = _header(scope, b"content-length")
    if length is not None:
        return length.strip() not in ("", "0")
    return _header(scope, b"transfer-encoding") is not None


def _own_origin(scope: Scope) -> str | None:
    host = _header(scope, b"host")
    return f"{scope.get('scheme', 'http')}://{host}" if host else None


def check_request(scope: Scope, allowed: frozenset[str]) -> Exception | None:
    """The error refusing this request, or ``None`` when it may go on."""
    if scope.get("method") not in UNSAFE_METHODS:
        return None
    origin = _header(scope, b"origin")
    if origin is not None and origin != _own_origin(scope) and origin not in allowed:
        return CrossOriginError(
            f"requests that change state are not accepted from origin {origin!r}; the "
            "operator can add it to GRIDPILOT_ALLOWED_ORIGINS"
        )
    if _has_body(scope):
        kind = (_header(scope, b"content-type") or "").split(";")[0].strip().lower()
        if not (kind == "application/json" or kind.endswith("+json")
                or kind == "multipart/form-data"):  # fmt: skip
            return UnsupportedMediaTypeError(
                f"content type {kind or '(none)'!r} is not accepted for {scope.get('method')}; "
                "send application/json, or multipart/form-data for file uploads"
            )
    return None


class OriginGuardMiddleware:
    """Applies :func:`check_request` before the app sees the request."""

    def __init__(self, app: ASGIApp, *, allowed_origins: tuple[str, ...]) -> None:
        self.app = app
        self.allowed = frozenset(o.rstrip("/") for o in allowed_origins)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http":
            refused = check_request(scope, self.allowed)
            if refused is not None:
                await error_response(refused)(scope, receive, send)
                return
        await self.app(scope, receive, send)


def install_cors(app: FastAPI, settings: Settings) -> None:
    """Starlette's CORS middleware for ``allowed_origins``, when ``cors`` is on."""
    if not settings.cors:
        return
    app.add_middleware(
        CORSMiddleware,
        allow_origins=list(settings.allowed_origins),
        allow_methods=["GET", "HEAD", "POST", "DELETE"],
        allow_headers=["Authorization", "Content-Type", "X-Request-ID"],
        expose_headers=["Location", "Retry-After", "X-Request-ID"],
        max_age=600,
    )

"""Prometheus metrics of one app instance, and the ASGI middleware that records
request counts and latencies (and enforces the body size limit before parsing)."""

from __future__ import annotations

import time
from typing import Any

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from gridpilot.service.problems import BodyTooLargeError, error_response

__all__ = ["BodyLimitAndMetricsMiddleware", "Telemetry"]


_METHODS = frozenset({"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"})


class Telemetry:
    """The app's own collector registry (apps built in one process do not clash)."""

    def __init__(self) -> None:
        self.registry = CollectorRegistry(auto_describe=True)
        self.requests = Counter(
            "gridpilot_http_requests",
            "HTTP requests answered, by method, route template and status.",
            ["method", "route", "status"],
            registry=self.registry,
        )
        self.latency = Histogram(
            "gridpilot_http_request_duration_seconds",
            "Time to answer an HTTP request, by method and route template.",
            ["method", "route"],
            buckets=(0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30),
            registry=self.registry,
        )
        self.plans = Counter(
            "gridpilot_plans",
            "Plans run, by planner and status.",
            ["planner", "status"],
            registry=self.registry,
        )
        self.worker_restarts = Gauge(
            "gridpilot_worker_restarts",
            "Planning workers killed (overran their time limit or died) and replaced.",
            registry=self.registry,
        )
        self.workers_alive = Gauge(
            "gridpilot_workers_alive", "Planning worker processes alive.", registry=self.registry
        )
        self.workers_spare = Gauge(
            "gridpilot_workers_spare",
            "Spare planning worker processes warm and ready to replace a lost one.",
            registry=self.registry,
        )
        self.pool_size = Gauge(
            "gridpilot_executor_pool_size",
            "Configured size of the planning pools, by kind (thread, process, spare).",
            ["kind"],
            registry=self.registry,
        )
        self.compiling = Gauge(
            "gridpilot_planners_compiling",
            "Planners whose kernels are still compiling at start.",
            registry=self.registry,
        )
        self._plans_of: dict[tuple[str, str], Any] = {}

    def count_plans(self, planner: str, status: str, n: int = 1) -> None:
        """Count ``n`` plans of ``planner`` that ended in ``status``. The labelled child
        is kept: ``labels()`` validated and locked on every plan request (a few µs)."""
        child = self._plans_of.get((planner, status))
        if child is None:
            child = self._plans_of[planner, status] = self.plans.labels(planner, status)
        child.inc(n)


class BodyLimitAndMetricsMiddleware:
    """Rejects bodies over ``max_body_bytes`` with a 413 problem before the app reads
    them (by Content-Length, or while counting a chunked body), and records metrics."""

    def __init__(self, app: ASGIApp, *, max_body_bytes: int, telemetry: Telemetry) -> None:
        self.app = app
        self.max_body_bytes = max_body_bytes
        self.telemetry = telemetry

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = time.perf_counter()
        status_holder = [500]
        limit = self.max_body_bytes

        async def send_wrapper(message: Message) -> None:
            if message["type"] == "http.response.start":
                status_holder[0] = int(message["status"])
            await send(message)

        length = _content_length(scope)
        try:
            if length is not None and length > limit:
                await _send_problem(send_wrapper, BodyTooLargeError(limit))
            elif length is None and _has_body(scope):
                # Chunked: read (at most the limit) before the app parses anything, then
                # replay; the routes read whole bodies anyway.
                body = await _read_limited(receive, limit)
                if body is None:
                    await _send_problem(send_wrapper, BodyTooLargeError(limit))
                else:
                    await self.app(scope, _replay(body, receive), send_wrapper)
            else:
                await self.app(scope, receive, send_wrapper)
        finally:
            route = scope.get("route")
            template = getattr(route, "path", None) or "(unmatched)"
            method = scope.get("method", "?")
            if method not in _METHODS:  # a label per exotic method would grow without end
                method = "other"
            self.telemetry.requests.labels(method, template, str(status_holder[0])).inc()
            self.telemetry.latency.labels(method, template).observe(time.perf_counter() - started)


def _has_body(scope: Scope) -> bool:
    return any(
        name == b"transfer-encoding" and b"chunked" in value.lower()
        for name, value in scope.get("headers", ())
    )


async def _read_limited(receive: Receive, limit: int) -> bytes | None:
    parts: list[bytes] = []
    size = 0
    while True:
        message = await receive()
        if message["type"] != "http.request":
            return b"".join(parts)
        chunk = message.get("body", b"")
        size += len(chunk)
        if size > limit:
            return None
        parts.append(chunk)
        if not message.get("more_body", False):
            return b"".join(parts)


def _replay(body: bytes, receive: Receive) -> Receive:
    sent = [False]

    async def replay() -> Message:
        if not sent[0]:
            sent[0] = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()  # disconnect, as the server reports it

    return replay


def _content_length(scope: Scope) -> int | None:
    for name, value in scope.get("headers", ()):
        if name == b"content-length":
            try:
                return int(value)
            except ValueError:
                return None
    return None


async def _send_problem(send: Any, exc: Exception) -> None:
    response = error_response(exc)
    await send(
        {
            "type": "http.response.start",
            "status": response.status_code,
            "headers": response.raw_headers,
        }
    )
    await send({"type": "http.response.body", "body": response.body})

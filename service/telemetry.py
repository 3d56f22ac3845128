"""Prometheus metrics of one app instance, and the ASGI middleware that records
request counts and latencies (and enforces the body size limit before parsing)."""

from __future__ import annotations

import time
from typing import Any

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from service.problems import BodyTooLargeError, error_response

__all__ = ["BodyLimitAndMetricsMiddleware", "Telemetry"]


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


class _TooLarge(Exception):
    pass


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
        response_started = [False]
        limit = self.max_body_bytes

        async def send_wrapper(message: Message) -> None:
            if message["type"] == "http.response.start":
                status_holder[0] = int(message["status"])
                response_started[0] = True
            await send(message)

        length = _content_length(scope)
        try:
            if length is not None and length > limit:
                await _send_problem(send_wrapper, BodyTooLargeError(limit))
            else:
                received = [0]

                async def receive_wrapper() -> Message:
                    message = await receive()
                    if message["type"] == "http.request":
                        received[0] += len(message.get("body", b""))
                        if received[0] > limit:
                            raise _TooLarge
                    return message

                try:
                    await self.app(scope, receive_wrapper, send_wrapper)
                except _TooLarge:
                    if response_started[0]:
                        raise
                    await _send_problem(send_wrapper, BodyTooLargeError(limit))
        finally:
            route = scope.get("route")
            template = getattr(route, "path", None) or "(unmatched)"
            method = scope.get("method", "?")
            self.telemetry.requests.labels(method, template, str(status_holder[0])).inc()
            self.telemetry.latency.labels(method, template).observe(time.perf_counter() - started)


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

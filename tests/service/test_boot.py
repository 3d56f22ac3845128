"""The app ``gridpilot serve`` listens with while the application loads: /healthz at
once, problems for the rest, then every request handed to the application."""

from __future__ import annotations

import asyncio
import json
import threading
from collections.abc import Iterator
from typing import Any

import pytest

from gridpilot.service.boot import BootApp
from gridpilot.service.problems import problem_body
from gridpilot.service.safety import Drain

Message = dict[str, Any]


class Application:
    """A stand-in application: records its lifespan and answers 200 'app'."""

    def __init__(self) -> None:
        self.events: list[str] = []
        self.drain = Drain()

    async def __call__(self, scope: Message, receive: Any, send: Any) -> None:
        if scope["type"] == "lifespan":
            while True:
                message = await receive()
                self.events.append(message["type"])
                if message["type"] == "lifespan.startup":
                    await send({"type": "lifespan.startup.complete"})
                else:
                    await send({"type": "lifespan.shutdown.complete"})
                    return
        await send({"type": "http.response.start", "status": 200, "headers": []})
        await send({"type": "http.response.body", "body": b"app"})


class Lifespan:
    """Drives a BootApp's lifespan on an event loop of its own thread."""

    def __init__(self, boot: BootApp) -> None:
        self.boot = boot
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()
        self.inbox: asyncio.Queue[Message] = self.run(self._queue())
        self.outbox: list[Message] = []
        self.task = asyncio.run_coroutine_threadsafe(self._lifespan(), self.loop)

    async def _queue(self) -> asyncio.Queue[Message]:
        return asyncio.Queue()

    async def _lifespan(self) -> None:
        async def send(message: Message) -> None:
            self.outbox.append(message)

        await self.boot({"type": "lifespan"}, self.inbox.get, send)

    def run(self, coro: Any, timeout: float = 10) -> Any:
        return asyncio.run_coroutine_threadsafe(coro, self.loop).result(timeout)

    def put(self, kind: str) -> None:
        self.run(self.inbox.put({"type": kind}))

    def request(self, method: str, path: str) -> tuple[int, dict[bytes, bytes], bytes]:
        sent: list[Message] = []

        async def receive() -> Message:
            return {"type": "http.request", "body": b"", "more_body": False}

        async def send(message: Message) -> None:
            sent.append(message)

        scope = {"type": "http", "method": method, "path": path, "headers": []}
        self.run(self.boot(scope, receive, send))
        return sent[0]["status"], dict(sent[0]["headers"]), sent[1]["body"]

    def close(self) -> None:
        """Shut the lifespan down (if the test did not) and close the loop."""
        if not self.task.done():
            self.put("lifespan.shutdown")
        self.task.result(10)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(10)
        self.loop.close()


@pytest.fixture
def loading() -> Iterator[tuple[Lifespan, Application, threading.Event]]:
    """A started BootApp whose application is built once the event is set."""
    app, release = Application(), threading.Event()

    def build() -> tuple[Any, Drain]:
        assert release.wait(10)
        return app, app.drain

    lifespan = Lifespan(BootApp(build))
    lifespan.put("lifespan.startup")
    yield lifespan, app, release
    release.set()
    lifespan.close()


def _wait_for(condition: Any) -> None:
    for _ in range(200):
        if condition():
            return
        threading.Event().wait(0.02)
    raise AssertionError("condition not met")


def test_while_loading_healthz_answers_and_the_rest_is_a_problem(
    loading: tuple[Lifespan, Application, threading.Event],
) -> None:
    lifespan, _, _ = loading
    _wait_for(lambda: lifespan.outbox)
    assert lifespan.outbox == [{"type": "lifespan.startup.complete"}]  # the port opens now
    status, headers, body = lifespan.request("GET", "/healthz")
    assert (status, json.loads(body)) == (200, {"status": "ok"})
    assert lifespan.request("HEAD", "/healthz")[:1] == (200,)
    for path, code in (("/readyz", "not_ready"), ("/v1/plan", "unavailable")):
        status, headers, body = lifespan.request("POST", path)
        problem = json.loads(body)
        assert status == 503 and problem["code"] == code, problem
        assert headers[b"content-type"] == b"application/problem+json"
        assert headers[b"retry-after"] == b"1" and b"x-request-id" in headers
        assert "starting" in problem["detail"]


def test_once_loaded_every_request_goes_to_the_application(
    loading: tuple[Lifespan, Application, threading.Event],
) -> None:
    lifespan, app, release = loading
    release.set()
    _wait_for(lambda: lifespan.boot.loaded)
    assert app.events == ["lifespan.startup"]
    assert lifespan.request("GET", "/v1/planners") == (200, {}, b"app")
    lifespan.boot.drain()
    assert app.drain.draining
    lifespan.put("lifespan.shutdown")
    lifespan.task.result(10)
    assert app.events == ["lifespan.startup", "lifespan.shutdown"]
    assert lifespan.outbox[-1] == {"type": "lifespan.shutdown.complete"}


def test_draining_before_the_application_loaded(
    loading: tuple[Lifespan, Application, threading.Event],
) -> None:
    lifespan, app, release = loading
    lifespan.boot.drain()
    status, headers, body = lifespan.request("GET", "/v1/planners")
    assert status == 503 and json.loads(body)["code"] == "shutting_down"
    assert headers[b"connection"] == b"close"
    release.set()
    _wait_for(lambda: lifespan.boot.loaded)
    assert app.drain.draining  # the application learns of it when it arrives


def test_an_application_that_fails_to_load_stops_the_server() -> None:
    def build() -> tuple[Any, Drain]:
        raise RuntimeError("no database")

    boot = BootApp(build)
    stopped = threading.Event()
    boot.on_failure = stopped.set
    lifespan = Lifespan(boot)
    try:
        lifespan.put("lifespan.startup")
        assert stopped.wait(10)
        assert boot.failure == "RuntimeError: no database" and not boot.loaded
    finally:
        lifespan.close()


@pytest.mark.parametrize("code", ["not_ready", "unavailable", "shutting_down"])
def test_the_problems_have_the_service_shape(code: str) -> None:
    from gridpilot.service.boot import _problem

    assert json.loads(_problem(503, code, "d")) == problem_body(503, code, "d")

"""Helpers shared by the service tests (plain functions over an httpx-style client)."""

from __future__ import annotations

import asyncio
import os
import threading
import time
from collections.abc import Coroutine
from concurrent.futures import Future
from pathlib import Path
from typing import Any, TypeVar

import httpx
import pytest
from fastapi import FastAPI

from gridpilot.plugins.formats import (
    Scenario,
    read_movingai_map,
    read_scenarios,
    spread_over_buckets,
)
from gridpilot.service.settings import Settings

PROBLEM = "application/problem+json"
HERE = Path(__file__).resolve().parent

T = TypeVar("T")
HERE = Path(__file__).resolve().parent

#: Limits the fixtures' apps run with, so that the limit tests stay small.
MAX_CELLS = 4_200_000
MAX_BODY_BYTES = 4 * 1024 * 1024


class InProcess:
    """A synchronous httpx-style client for an app whose lifespan runs on a loop
    in a background thread (the worker pool does not care which loop calls it)."""

    def __init__(self, app: FastAPI) -> None:
        self.app = app
        self.loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self._thread.start()
        self._lifespan = app.router.lifespan_context(app)
        self._run(self._lifespan.__aenter__(), timeout=600)
        wait_until_warm(app)
        self._client = httpx.AsyncClient(
            transport=httpx.ASGITransport(app=app), base_url="http://testserver", timeout=120
        )

    def _run(self, coro: Coroutine[Any, Any, T], timeout: float = 120) -> T:
        return asyncio.run_coroutine_threadsafe(coro, self.loop).result(timeout)

    def request(self, method: str, url: str, **kwargs: Any) -> httpx.Response:
        return self._run(self._client.request(method, url, **kwargs))

    def request_later(self, method: str, url: str, **kwargs: Any) -> Future[httpx.Response]:
        """Send a request without waiting for it (``.result(timeout)`` waits)."""
        coro = self._client.request(method, url, **kwargs)
        return asyncio.run_coroutine_threadsafe(coro, self.loop)

    def get(self, url: str, **kwargs: Any) -> httpx.Response:
        return self.request("GET", url, **kwargs)

    def post(self, url: str, **kwargs: Any) -> httpx.Response:
        return self.request("POST", url, **kwargs)

    def delete(self, url: str, **kwargs: Any) -> httpx.Response:
        return self.request("DELETE", url, **kwargs)

    def close(self) -> None:
        self._run(self._client.aclose())
        self._run(self._lifespan.__aexit__(None, None, None), timeout=60)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self._thread.join(timeout=10)
        self.loop.close()


def wait_until_warm(app: FastAPI, timeout: float = 600) -> None:
    """Block until the app's planners are compiled and its worker pool is up, spares
    included (the lifespan starts them all in the background)."""
    state = app.state.gridpilot
    assert state.warmup.wait(timeout), "planners did not finish compiling"
    deadline = time.monotonic() + timeout
    pool = state.pool
    while (pool.alive < pool.size or pool.spares_ready < pool.spares) and (
        time.monotonic() < deadline
    ):
        time.sleep(0.05)


def make_settings(tmp: Path, **overrides: Any) -> Settings:
    values: dict[str, Any] = {
        "database_url": f"sqlite:///{tmp / 'service.sqlite3'}",
        "workers": 1,
        "max_cells": MAX_CELLS,
        "max_body_bytes": MAX_BODY_BYTES,
        "max_time_limit_ms": 30_000,
    }
    values.update(overrides)
    return Settings(**values)


def movingai_map_params() -> list[Any]:
    """One pytest param per MovingAI sample map (the ``movingai`` fixture skips if none)."""
    root = Path(os.environ.get("GRIDPILOT_MOVINGAI_DIR", HERE.parents[2] / "shared/data/movingai"))
    maps = sorted(p for p in root.rglob("*.map") if p.with_name(p.name + ".scen").exists())
    return [pytest.param(p, id=p.stem) for p in maps] or [pytest.param(None, id="no-maps")]


def scenarios_for(map_path: Path, count: int) -> list[Scenario]:
    """``count`` usable scenarios spread over the file's buckets (blocked endpoints skipped)."""
    grid = read_movingai_map(map_path)
    rows = [
        s
        for s in read_scenarios(map_path.with_name(map_path.name + ".scen"), grid)
        if grid.is_free(s.start) and grid.is_free(s.goal)
    ]
    return spread_over_buckets(rows, count)


def upload_map_file(client: Client, map_path: Path) -> dict[str, Any]:
    with map_path.open("rb") as fh:
        response = client.post(
            "/v1/maps",
            files={"file": (map_path.name, fh, "text/plain")},
            data={"name": map_path.stem},
        )
    assert response.status_code in (200, 201), response.text
    body: dict[str, Any] = response.json()
    return body


def check_movingai_by_map_id(client: Client, map_path: Path, count: int) -> None:
    """Upload the map, then plan ``count`` of its scenarios by map_id with A*."""
    stored = upload_map_file(client, map_path)
    grid = read_movingai_map(map_path)
    assert stored["id"] == grid.content_hash
    assert (stored["width"], stored["height"]) == (grid.width, grid.height)
    for scenario in scenarios_for(map_path, count):
        response = client.post(
            "/v1/plan",
            json={
                "map_id": stored["id"],
                "start": {"x": scenario.start[0], "y": scenario.start[1]},
                "goal": {"x": scenario.goal[0], "y": scenario.goal[1]},
                "planner": "astar",
                "measure_memory": False,
            },
        )
        assert response.status_code == 200, response.text
        body = response.json()
        assert body["status"] == "found"
        assert body["map"] == {"id": grid.content_hash, "content_hash": grid.content_hash}
        cost = body["metrics"]["path_cost"]
        assert scenario.agrees(cost), (map_path.name, scenario, cost)
        assert body["path"][0] == list(scenario.start)
        assert body["path"][-1] == list(scenario.goal)


def assert_problem(response: httpx.Response, status: int, code: str) -> dict[str, Any]:
    assert response.status_code == status, response.text
    assert response.headers["content-type"].startswith(PROBLEM)
    body: dict[str, Any] = response.json()
    assert body["code"] == code
    assert body["status"] == status
    assert body["type"].endswith("/" + code)
    assert body["title"] and body["detail"]
    return body


#: What the helpers accept: the in-process client or a real one.
Client = InProcess | httpx.Client

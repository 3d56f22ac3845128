"""``/v1/benchmarks``: sweeps, one sweep, results with filters, grouping and paging.

The router is mounted on a minimal app whose state carries a session factory, the
way the service's lifespan provides one, over a database filled by a smoke sweep.
"""

from __future__ import annotations

import asyncio
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import httpx
import pytest
from fastapi import FastAPI

from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.benchmarks.executors import LocalExecutor
from gridpilot.benchmarks.runner import run_sweep
from gridpilot.service.problems import install_problem_handlers
from gridpilot.service.routes import benchmarks


class BenchClient:
    """Synchronous GETs against the app over httpx's ASGI transport."""

    def __init__(self, app: FastAPI) -> None:
        self.app = app

    def get(self, path: str, params: Any = None) -> httpx.Response:
        async def go() -> httpx.Response:
            transport = httpx.ASGITransport(app=self.app)
            async with httpx.AsyncClient(transport=transport, base_url="http://test") as c:
                return await c.get(path, params=params)

        return asyncio.run(go())


@pytest.fixture(scope="module")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[BenchClient]:
    path: Path = tmp_path_factory.mktemp("bench") / "b.sqlite3"
    url = f"sqlite:///{path}"
    run_sweep("smoke", db_url=url, executor=LocalExecutor(2))
    engine = make_engine(url)
    app = FastAPI()
    install_problem_handlers(app)  # routes raise typed errors; the table answers them
    app.include_router(benchmarks.router)
    app.state.gridpilot = SimpleNamespace(sessions=make_session_factory(engine))
    yield BenchClient(app)
    engine.dispose()


def test_sweeps_list_and_detail(client: BenchClient) -> None:
    r = client.get("/v1/benchmarks/sweeps")
    assert r.status_code == 200
    [sweep] = r.json()
    assert (sweep["id"], sweep["preset"], sweep["done"], sweep["planned"]) == (1, "smoke", 8, 8)
    r = client.get("/v1/benchmarks/sweeps/1")
    assert r.status_code == 200
    body = r.json()
    assert body["statuses"] == {"found": 8}
    assert body["provenance"]["cpu_count"] >= 1 and body["config"]["planners"] == [
        "astar",
        "dijkstra",
    ]
    assert client.get("/v1/benchmarks/sweeps/99").status_code == 404


def test_results_filter_and_page(client: BenchClient) -> None:
    r = client.get("/v1/benchmarks/results", params={"where": "planner=astar", "limit": 3})
    assert r.status_code == 200
    page = r.json()
    assert (page["total"], page["grouped"], len(page["items"])) == (4, False, 3)
    assert {i["planner"] for i in page["items"]} == {"astar"}
    rest = client.get(
        "/v1/benchmarks/results", params={"where": "planner=astar", "offset": 3}
    ).json()
    assert len(rest["items"]) == 1
    seen = {i["instance_id"] for i in page["items"]} | {rest["items"][0]["instance_id"]}
    assert len(seen) == 4  # pages do not overlap
    both = client.get(
        "/v1/benchmarks/results",
        params=[("where", "size>=20"), ("where", "planner=astar|dijkstra")],
    ).json()
    assert both["total"] == 4 and all(i["width"] == 24 for i in both["items"])


def test_results_grouped(client: BenchClient) -> None:
    r = client.get(
        "/v1/benchmarks/results",
        params={"group_by": "planner,size", "metric": "expansions", "sweep": 1},
    )
    assert r.status_code == 200
    page = r.json()
    assert page["grouped"] and page["total"] == 4
    keys = [(g["planner"], g["width"], g["n"]) for g in page["items"]]
    assert keys == [("astar", 16, 2), ("astar", 24, 2), ("dijkstra", 16, 2), ("dijkstra", 24, 2)]
    by = {(g["planner"], g["width"]): g["mean"] for g in page["items"]}
    # A* with an admissible heuristic never expands more than Dijkstra.
    assert by[("astar", 16)] <= by[("dijkstra", 16)] and by[("astar", 24)] <= by[("dijkstra", 24)]


@pytest.mark.parametrize(
    "params",
    [{"where": "nonsense"}, {"where": "colour=red"}, {"group_by": "planner", "metric": "planner"},
     {"where": "density>=lots"}],
    ids=["unreadable", "unknown-column", "text-metric", "not-a-number"],
)  # fmt: skip
def test_bad_queries_are_422_with_a_reason(client: BenchClient, params: dict[str, str]) -> None:
    r = client.get("/v1/benchmarks/results", params=params)
    assert r.status_code == 422
    assert r.json()["detail"]


@pytest.mark.slow
def test_the_service_app_serves_benchmarks(tmp_path: Path) -> None:
    """Through ``create_app``: its lifespan's database, problem+json for a missing sweep."""
    from service_helpers import InProcess, make_settings

    from gridpilot.service.app import create_app

    settings = make_settings(tmp_path)
    run_sweep("smoke", db_url=settings.database_url, executor=LocalExecutor(1), planners=["astar"])
    served = InProcess(create_app(settings))
    try:
        r = served.get("/v1/benchmarks/sweeps")
        assert r.status_code == 200 and [s["done"] for s in r.json()] == [4]
        r = served.get("/v1/benchmarks/results", params={"group_by": "planner"})
        assert r.status_code == 200 and r.json()["items"][0]["n"] == 4
        missing = served.get("/v1/benchmarks/sweeps/42")
        assert missing.status_code == 404
        assert missing.headers["content-type"].startswith("application/problem+json")
        assert "/v1/benchmarks/results" in served.get("/openapi.json").json()["paths"]
    finally:
        served.close()


def test_out_of_range_ids_are_422(client: BenchClient) -> None:
    assert client.get("/v1/benchmarks/results", params={"sweep": 2**63}).status_code == 422
    assert client.get(f"/v1/benchmarks/sweeps/{2**63}").status_code == 422
    assert client.get("/v1/benchmarks/results", params={"offset": 2**63}).status_code == 422

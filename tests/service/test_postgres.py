"""The service on PostgreSQL (when ``GRIDPILOT_TEST_POSTGRES_URL`` names a server;
skipped otherwise, a failure when ``GRIDPILOT_REQUIRE_POSTGRES=1``), in process and
as two ``gridpilot serve`` instances sharing one database."""

from __future__ import annotations

import os
import time
import uuid
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import numpy as np
import pytest
from service_helpers import InProcess, assert_problem, make_settings
from sqlalchemy import text
from sqlalchemy.engine import make_url
from testkit.calibration_data import add_sweep

from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.plugins.contract import Problem
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.kernels.flood import reachable
from gridpilot.service.app import create_app

# Named fixture module, not a conftest.py (see service_fixtures).
pytest_plugins = ["service_fixtures"]


@pytest.fixture(scope="module")
def postgres_url() -> Iterator[str]:
    server = os.environ.get("GRIDPILOT_TEST_POSTGRES_URL", "").strip()
    if not server:
        message = "GRIDPILOT_TEST_POSTGRES_URL is not set: no PostgreSQL server to test against"
        if os.environ.get("GRIDPILOT_REQUIRE_POSTGRES") == "1":
            pytest.fail(message)
        pytest.skip(message)
    name = f"gridpilot_service_{uuid.uuid4().hex[:12]}"
    admin = make_engine(server, isolation_level="AUTOCOMMIT")
    with admin.connect() as conn:
        conn.execute(text(f'CREATE DATABASE "{name}"'))
    yield make_url(server).set(database=name).render_as_string(hide_password=False)
    with admin.connect() as conn:
        conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
    admin.dispose()


def test_maps_and_plans_on_postgresql(postgres_url: str, tmp_path: Path) -> None:
    client = InProcess(create_app(make_settings(tmp_path, database_url=postgres_url)))
    try:
        ready = client.get("/readyz")
        assert ready.status_code == 200, ready.text
        grid = Grid(np.random.default_rng(5).random((30, 40)) < 0.2)
        stored = client.post("/v1/maps", json={"rows": grid.to_rows(), "name": "pg"})
        assert stored.status_code == 201, stored.text
        again = client.post("/v1/maps", json={"rows": grid.to_rows()})
        assert again.status_code == 200 and again.json()["id"] == grid.content_hash
        free = np.argwhere(~grid.blocked)
        (sy, sx), (gy, gx) = free[0], free[-1]
        body = {
            "map_id": grid.content_hash,
            "start": {"x": int(sx), "y": int(sy)},
            "goal": {"x": int(gx), "y": int(gy)},
            "planner": "dijkstra",
        }
        plan = client.post("/v1/plan", json=body)
        assert plan.status_code == 200, plan.text
        problem = Problem(grid, (int(sx), int(sy)), (int(gx), int(gy)))
        assert plan.json()["status"] == ("found" if reachable(problem) else "no_path")
        assert client.get("/v1/maps").json()["total"] == 1
        assert client.delete(f"/v1/maps/{grid.content_hash}").status_code == 204
        assert_problem(client.post("/v1/plan", json=body), 404, "map_not_found")
    finally:
        client.close()


# -- two `gridpilot serve` instances on one database ------------------------------------


@pytest.fixture(scope="module")
def two_servers(
    postgres_url: str, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[list[str]]:
    # Imported here: importing the fixture module before pytest_plugins registers it
    # would keep pytest from rewriting its asserts.
    from service_fixtures import start_server, stop_server

    env = {"GRIDPILOT_DATABASE_URL": postgres_url, "GRIDPILOT_WARM": "false"}
    processes, urls = [], []
    try:
        for name in ("one", "two"):  # one after the other: the first applies the migrations
            process, url = start_server(tmp_path_factory.mktemp(name), workers=1, env=env)
            processes.append(process)
            urls.append(url)
        yield urls
    finally:
        for process in processes:
            stop_server(process)


def _grid(seed: int) -> Grid:
    blocked = np.random.default_rng(seed).random((12, 16)) < 0.25
    blocked[0, 0] = blocked[-1, -1] = False
    return Grid(blocked)


def _within(seconds: float, check: Callable[[], bool]) -> float:
    """When (seconds from now) the first request that passed ``check`` was sent: how
    stale the other instance was, not how slow one reply was on a shared machine."""
    origin = time.monotonic()
    while True:
        sent = time.monotonic() - origin
        if check():
            return sent
        assert sent < seconds, f"not within {seconds} s"
        time.sleep(0.05)


def test_a_map_deleted_on_one_instance_is_refused_on_the_other(two_servers: list[str]) -> None:
    one, two = (httpx.Client(base_url=u, timeout=60) for u in two_servers)
    with one, two:
        grid = _grid(1)
        map_id = one.post("/v1/maps", json={"rows": grid.to_rows()}).json()["id"]
        body = {"map_id": map_id, "start": {"x": 0, "y": 0}, "goal": {"x": 15, "y": 11},
                "planner": "astar", "measure_memory": False}  # fmt: skip
        for _ in range(3):  # cached on the second instance
            assert two.post("/v1/plan", json=body).status_code == 200
        assert one.delete(f"/v1/maps/{map_id}").status_code == 204
        assert _within(1.0, lambda: two.post("/v1/plan", json=body).status_code == 404) < 1.0
        assert_problem(two.get(f"/v1/maps/{map_id}"), 404, "map_not_found")


def test_a_calibration_activated_on_one_instance_is_used_by_the_other(
    two_servers: list[str], postgres_url: str
) -> None:
    engine = make_engine(postgres_url)
    with make_session_factory(engine).begin() as session:
        sweep = add_sweep(session, times={"astar": 3.0, "dijkstra": 2.0})
    engine.dispose()
    one, two = (httpx.Client(base_url=u, timeout=60) for u in two_servers)
    select = {"grid": {"rows": ["....", "...."]}, "start": {"x": 0, "y": 0},
              "goal": {"x": 3, "y": 1}, "priority": "solving_time"}  # fmt: skip
    with one, two:
        two.post("/v1/select", json=select)
        made = one.post("/v1/calibrations", json={"sweeps": [sweep], "activate": True})
        assert made.status_code == 201, made.text
        name = f"calibration:{made.json()['id']}"

        def used() -> bool:
            return bool(
                two.post("/v1/select", json=select).json()["selection"]["selector"] == name
            )

        assert _within(1.0, used) < 1.0


def test_concurrent_uploads_across_both_instances_lose_nothing(two_servers: list[str]) -> None:
    grids = [_grid(1000 + i) for i in range(100)]

    def upload(i: int) -> tuple[int, str]:
        with httpx.Client(base_url=two_servers[i % 2], timeout=120) as http:
            reply = http.post("/v1/maps", json={"rows": grids[i].to_rows(), "name": f"u{i}"})
            return reply.status_code, reply.json().get("id", "")

    with ThreadPoolExecutor(max_workers=20) as threads:
        replies = list(threads.map(upload, range(100)))
    assert [code for code, _ in replies] == [201] * 100
    assert [map_id for _, map_id in replies] == [g.content_hash for g in grids]
    for url in two_servers:
        with httpx.Client(base_url=url, timeout=60) as http:
            listed = http.get("/v1/maps", params={"limit": 1000}).json()
            assert {g.content_hash for g in grids} <= {m["id"] for m in listed["items"]}

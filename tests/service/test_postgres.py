"""The service on PostgreSQL (when ``GRIDPILOT_TEST_POSTGRES_URL`` names a server;
skipped otherwise, a failure when ``GRIDPILOT_REQUIRE_POSTGRES=1``)."""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from service_helpers import InProcess, assert_problem, make_settings
from sqlalchemy import text
from sqlalchemy.engine import make_url

from gridpilot.benchmarks.db import make_engine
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

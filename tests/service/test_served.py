"""Against a real ``gridpilot serve`` process on a loopback port."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import httpx
import numpy as np
import pytest
from service_helpers import assert_problem, check_movingai_by_map_id, movingai_map_params

from gridpilot.plugins.grid import Grid

# Named fixture module, not a conftest.py (see service_fixtures).
pytest_plugins = ["service_fixtures"]


@pytest.fixture(scope="module")
def http(server: str) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=server, timeout=120) as client:
        yield client


def test_served_ready_with_default_sqlite(http: httpx.Client) -> None:
    ready = http.get("/readyz")
    assert ready.status_code == 200, ready.text
    assert "at migration head" in ready.json()["checks"]["database"]
    assert http.get("/healthz").json() == {"status": "ok"}
    assert http.get("/docs").status_code == 200


@pytest.mark.movingai
@pytest.mark.parametrize("map_path", movingai_map_params())
def test_served_movingai_by_upload_then_map_id(
    http: httpx.Client, map_path: Path, movingai: Path
) -> None:
    check_movingai_by_map_id(http, map_path, count=2)


def test_served_rows_and_bits_agree_and_errors(http: httpx.Client) -> None:
    rng = np.random.default_rng(11)
    blocked = rng.random((40, 50)) < 0.2
    blocked[0, 0] = blocked[39, 49] = False
    grid = Grid(blocked)
    common = {"start": {"x": 0, "y": 0}, "goal": {"x": 49, "y": 39}, "planner": "dijkstra"}
    rows = http.post("/v1/plan", json={"grid": {"rows": grid.to_rows()}, **common}).json()
    bits = {"width": 50, "height": 40, "bits": grid.to_bits()}
    packed = http.post("/v1/plan", json={"grid": bits, **common}).json()
    assert rows["path"] == packed["path"] and rows["status"] == packed["status"]
    assert rows["metrics"]["path_cost"] == packed["metrics"]["path_cost"]
    bad = http.post("/v1/plan", json={"grid": {"rows": ["..", "#"]}, **common})
    assert_problem(bad, 422, "malformed_grid")
    outside = http.post("/v1/plan", json={"grid": bits, **common, "goal": {"x": 50, "y": 0}})
    assert_problem(outside, 422, "out_of_bounds")
    unknown = http.post("/v1/plan", json={"grid": bits, **common, "planner": "nope"})
    assert "astar" in assert_problem(unknown, 422, "unknown_planner")["installed"]
    big = http.post(
        "/v1/plan",
        content=b"{" + b" " * (5 * 1024 * 1024) + b"}",
        headers={"content-type": "application/json"},
    )
    assert_problem(big, 413, "body_too_large")
    walled = ["..#..", "..#..", "..#.."]
    no_path = http.post(
        "/v1/plan", json={**common, "grid": {"rows": walled}, "goal": {"x": 4, "y": 0}}
    )
    assert no_path.status_code == 200 and no_path.json()["status"] == "no_path"

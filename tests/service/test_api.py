"""The API in process: plans, maps, selection, planners, errors, health and metrics."""

from __future__ import annotations

import base64
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from service_helpers import (
    MAX_BODY_BYTES,
    MAX_CELLS,
    InProcess,
    assert_problem,
    check_movingai_by_map_id,
    make_settings,
    movingai_map_params,
)

from gridpilot.plugins.grid import Grid
from gridpilot.service.app import create_app

# Named fixture module, not a conftest.py (see service_fixtures).
pytest_plugins = ["service_fixtures"]

ROWS = [
    "..........",
    ".########.",
    ".#......#.",
    ".#.####.#.",
    "...#..#...",
    "####..####",
]


def plan_body(**overrides: Any) -> dict[str, Any]:
    body: dict[str, Any] = {
        "grid": {"rows": ROWS},
        "start": {"x": 0, "y": 0},
        "goal": {"x": 9, "y": 4},
        "planner": "astar",
    }
    body.update(overrides)
    return {k: v for k, v in body.items() if v is not None}


def test_plan_inline_rows(client: InProcess) -> None:
    response = client.post("/v1/plan", json=plan_body())
    assert response.status_code == 200, response.text
    body = response.json()
    assert body["status"] == "found"
    assert body["planner"] == "astar"
    assert body["path"][0] == [0, 0] and body["path"][-1] == [9, 4]
    metrics = body["metrics"]
    assert metrics["path_cost"] == pytest.approx(13.0)  # along row 0, down column 9
    assert metrics["path_length"] == len(body["path"])
    assert metrics["expansions"] > 0 and metrics["solving_time_ms"] > 0
    # One run by default; A*'s kernel accounts for its working arrays, so memory needs
    # no second run, and the reply says how each figure was had.
    assert metrics["memory_kb"] > 0
    assert "one plan() call" in body["measured"]["solving_time_ms"]
    assert "own accounting" in body["measured"]["memory_kb"]
    assert "no further run" in body["measured"]["memory_kb"]
    assert body["selection"]["method"] == "explicit"
    assert body["map"] is None


def test_plan_measures_memory_when_asked(client: InProcess) -> None:
    # RTAA* keeps no account of its memory: none by default, a tracemalloc run if asked.
    plain = client.post("/v1/plan", json=plan_body(planner="rtaastar")).json()
    assert plain["metrics"]["memory_kb"] is None
    assert "not measured" in plain["measured"]["memory_kb"]
    body = client.post("/v1/plan", json=plan_body(planner="rtaastar", measure_memory=True)).json()
    assert body["metrics"]["memory_kb"] > 0
    assert "tracemalloc" in body["measured"]["memory_kb"]


def test_plan_paper_protocol(client: InProcess) -> None:
    body = client.post("/v1/plan", json=plan_body(measure="paper")).json()
    metrics = body["metrics"]
    assert metrics["repeats"] == 5 and metrics["memory_kb"] > 0
    assert metrics["solving_time_ms_min"] <= metrics["solving_time_ms"]
    assert metrics["path_cost"] == pytest.approx(13.0)
    assert "median" in body["measured"]["solving_time_ms"]


def test_rows_and_bits_give_identical_answers(client: InProcess) -> None:
    rng = np.random.default_rng(7)
    blocked = rng.random((60, 80)) < 0.25
    blocked[0, 0] = blocked[59, 79] = False
    grid = Grid(blocked)
    common = {
        "start": {"x": 0, "y": 0},
        "goal": {"x": 79, "y": 59},
        "planner": "astar",
        "measure_memory": False,
    }
    by_rows = client.post("/v1/plan", json={"grid": {"rows": grid.to_rows()}, **common}).json()
    bits = {"width": 80, "height": 60, "bits": grid.to_bits()}
    by_bits = client.post("/v1/plan", json={"grid": bits, **common}).json()
    assert by_rows["status"] == by_bits["status"]
    assert by_rows["path"] == by_bits["path"]
    for key in ("path_cost", "path_length", "expansions", "generated"):
        assert by_rows["metrics"][key] == by_bits["metrics"][key]


def test_unreachable_goal_is_no_path_with_metrics(client: InProcess) -> None:
    rows = ["..#..", "..#..", "..#.."]
    response = client.post("/v1/plan", json=plan_body(grid={"rows": rows}, goal={"x": 4, "y": 2}))
    assert response.status_code == 200, response.text
    body = response.json()
    assert body["status"] == "no_path"
    assert body["path"] == []
    assert body["metrics"]["path_cost"] is None
    assert body["metrics"]["expansions"] == 6


@pytest.mark.parametrize(
    ("priority", "distance", "expected"),
    [
        ("memory", 10, "dstar_lite"),
        ("path_cost", 10, "dstar_lite"),
        ("solving_time", 100, "arastar"),
        ("solving_time", 150, "rtaastar"),
    ],
    ids=["memory", "path-cost", "time-near", "time-far"],
)
def test_select_follows_the_paper_rule(
    client: InProcess, priority: str, distance: int, expected: str
) -> None:
    grid = Grid.empty(200, 2)
    body = {
        "grid": {"width": 200, "height": 2, "bits": grid.to_bits()},
        "start": {"x": 0, "y": 0},
        "goal": {"x": distance, "y": 0},
        "priority": priority,
        "selector": "paper",
    }
    response = client.post("/v1/select", json=body)
    assert response.status_code == 200, response.text
    out = response.json()
    assert out["planner"] == expected
    selection = out["selection"]
    assert selection["method"] == "selector" and selection["selector"] == "paper"
    assert selection["priority"] == priority
    assert selection["features"]["sg_distance_euclidean"] == pytest.approx(distance)
    assert expected in selection["rule"]
    installed = client.get("/v1/planners").json()["planners"]
    assert out["installed"] == (expected in {p["name"] for p in installed})


def test_priority_plan_runs_the_selected_planner(client: InProcess) -> None:
    body = plan_body(planner=None, priority="solving_time", selector="paper")
    response = client.post("/v1/plan", json=body)
    installed = {p["name"] for p in client.get("/v1/planners").json()["planners"]}
    if "arastar" not in installed:
        body = assert_problem(response, 422, "unknown_planner")
        assert "astar" in body["installed"]
        pytest.skip("arastar (the paper's pick here) is not installed yet")
    assert response.status_code == 200, response.text
    assert response.json()["planner"] == "arastar"
    assert response.json()["selection"]["thresholds"] == {"D": 140.0}


def test_priority_plan_by_default_uses_the_shipped_calibration(client: InProcess) -> None:
    response = client.post("/v1/plan", json=plan_body(planner=None, priority="solving_time"))
    assert response.status_code == 200, response.text
    assert response.json()["selection"]["selector"] == "shipped-default"
    assert response.json()["planner"] == "jps"  # its solving_time rule is one leaf


def test_planners_listing(client: InProcess) -> None:
    body = client.get("/v1/planners").json()
    names = {p["name"] for p in body["planners"]}
    assert {"astar", "dijkstra"} <= names
    astar = client.get("/v1/planners/astar").json()
    assert astar["family"] == "optimal"
    assert astar["params_schema"]["type"] == "object"
    assert astar["warm"] == "ok"
    missing = assert_problem(client.get("/v1/planners/nope"), 404, "planner_not_found")
    assert "astar" in missing["installed"]


def test_maps_crud(client: InProcess) -> None:
    grid = Grid(np.eye(9, 13, dtype=bool))
    first = client.post("/v1/maps", json={"rows": grid.to_rows(), "name": "diag"})
    assert first.status_code == 201, first.text
    stored = first.json()
    assert stored["id"] == stored["content_hash"] == grid.content_hash
    assert stored["name"] == "diag" and stored["source"] == "upload"
    again = client.post("/v1/maps", json={"width": 13, "height": 9, "bits": grid.to_bits()})
    assert again.status_code == 200 and again.json()["id"] == stored["id"]
    upload = client.post("/v1/maps", files={"file": ("diag.txt", "\n".join(grid.to_rows()))})
    assert upload.status_code == 200 and upload.json()["id"] == stored["id"]
    # text/plain is what a cross-site page sends without a preflight: refused.
    text = client.post(
        "/v1/maps", content="\n".join(grid.to_rows()), headers={"content-type": "text/plain"}
    )
    assert_problem(text, 415, "unsupported_media_type")
    with_bits = client.get(f"/v1/maps/{stored['id']}", params={"grid": "bits"}).json()
    assert Grid.from_bits(13, 9, with_bits["grid"]["bits"]) == grid
    with_rows = client.get(f"/v1/maps/{stored['id']}", params={"grid": "rows"}).json()
    assert with_rows["grid"]["rows"] == grid.to_rows()
    page = client.get("/v1/maps", params={"limit": 1000}).json()
    assert stored["id"] in {m["id"] for m in page["items"]}
    assert page["total"] >= 1 and all("grid" not in m or m["grid"] is None for m in page["items"])
    plan = client.post(
        "/v1/plan",
        json={
            "map_id": stored["id"],
            "start": {"x": 1, "y": 0},
            "goal": {"x": 12, "y": 8},
            "planner": "astar",
        },
    )
    assert plan.status_code == 200 and plan.json()["status"] == "found"
    assert client.delete(f"/v1/maps/{stored['id']}").status_code == 204
    assert_problem(client.get(f"/v1/maps/{stored['id']}"), 404, "map_not_found")
    assert_problem(client.delete(f"/v1/maps/{stored['id']}"), 404, "map_not_found")
    gone = client.post(
        "/v1/plan",
        json={
            "map_id": stored["id"],
            "start": {"x": 1, "y": 0},
            "goal": {"x": 12, "y": 8},
            "planner": "astar",
        },
    )
    assert_problem(gone, 404, "map_not_found")


@pytest.mark.movingai
@pytest.mark.parametrize("map_path", movingai_map_params())
def test_movingai_by_upload_then_map_id(client: InProcess, map_path: Path, movingai: Path) -> None:
    check_movingai_by_map_id(client, map_path, count=3)


# -- each bad input, its status and code ---------------------------------------------


def test_malformed_grid_names_row_and_column(client: InProcess) -> None:
    body = assert_problem(
        client.post("/v1/plan", json=plan_body(grid={"rows": ["...", "..", "..."]})),
        422,
        "malformed_grid",
    )
    assert body["line"] == 2 and body["column"] == 3
    body = assert_problem(
        client.post("/v1/plan", json=plan_body(grid={"rows": ["...", ".x."]})),
        422,
        "malformed_grid",
    )
    assert (body["line"], body["column"]) == (2, 2)
    bad_bits = plan_body(grid={"width": 10, "height": 10, "bits": "AAAA"})
    assert_problem(client.post("/v1/plan", json=bad_bits), 422, "malformed_grid")


@pytest.mark.parametrize(
    ("start", "goal", "code", "which"),
    [
        ({"x": -1, "y": 0}, {"x": 9, "y": 4}, "out_of_bounds", "start"),
        ({"x": 0, "y": 0}, {"x": 10, "y": 0}, "out_of_bounds", "goal"),
        ({"x": 1, "y": 1}, {"x": 9, "y": 4}, "blocked_endpoint", "start"),
        ({"x": 0, "y": 0}, {"x": 0, "y": 5}, "blocked_endpoint", "goal"),
    ],
    ids=["start-outside", "goal-outside", "start-blocked", "goal-blocked"],
)
def test_bad_endpoints(
    client: InProcess, start: dict[str, int], goal: dict[str, int], code: str, which: str
) -> None:
    response = client.post("/v1/plan", json=plan_body(start=start, goal=goal))
    body = assert_problem(response, 422, code)
    assert body["which"] == which


def test_unknown_planner_lists_the_installed(client: InProcess) -> None:
    body = assert_problem(
        client.post("/v1/plan", json=plan_body(planner="nope")), 422, "unknown_planner"
    )
    assert "astar" in body["installed"] and "dijkstra" in body["installed"]


def test_bad_params_carry_field_errors(client: InProcess) -> None:
    body = assert_problem(
        client.post("/v1/plan", json=plan_body(params={"lookahead": -3})), 422, "bad_params"
    )
    assert body["errors"][0]["loc"] == ["lookahead"]


def test_grid_over_the_cell_limit(client: InProcess) -> None:
    side = int(MAX_CELLS**0.5) + 1
    body = plan_body(grid={"width": side, "height": side, "bits": "AAAA"})
    problem = assert_problem(client.post("/v1/plan", json=body), 422, "grid_too_large")
    assert problem["limit"] == MAX_CELLS and problem["cells"] == side * side


def test_body_over_the_size_limit(client: InProcess) -> None:
    payload = base64.b64encode(bytes(MAX_BODY_BYTES)).decode()
    body = plan_body(grid={"width": 8, "height": 8, "bits": payload})
    assert_problem(client.post("/v1/plan", json=body), 413, "body_too_large")


def test_request_validation_errors(client: InProcess) -> None:
    body = plan_body()
    del body["start"]
    problem = assert_problem(client.post("/v1/plan", json=body), 422, "validation_error")
    assert any(e["loc"][-1] == "start" for e in problem["errors"])
    both = plan_body(priority="memory")
    assert_problem(client.post("/v1/plan", json=both), 422, "validation_error")
    assert_problem(
        client.post(
            "/v1/plan", content=b"{not json", headers={"content-type": "application/json"}
        ),
        422,
        "validation_error",
    )


def test_time_limit_over_the_ceiling(client: InProcess) -> None:
    body = plan_body(time_limit_ms=10**9)
    assert_problem(client.post("/v1/plan", json=body), 422, "time_limit_too_large")


def test_unsupported_upload_type(client: InProcess) -> None:
    response = client.post("/v1/maps", content=b"x", headers={"content-type": "image/png"})
    assert_problem(response, 415, "unsupported_media_type")


def test_unknown_route_is_a_problem(client: InProcess) -> None:
    assert_problem(client.get("/v1/nothing"), 404, "not_found")


def test_health_readiness_and_metrics(client: InProcess) -> None:
    assert client.get("/healthz").json() == {"status": "ok"}
    ready = client.get("/readyz")
    assert ready.status_code == 200, ready.text
    assert ready.json()["status"] == "ready"
    client.post("/v1/plan", json=plan_body())
    metrics = client.get("/metrics")
    assert metrics.headers["content-type"].startswith("text/plain")
    text = metrics.text
    assert 'gridpilot_plans_total{planner="astar",status="found"}' in text
    assert 'gridpilot_http_requests_total{method="POST",route="/v1/plan",status="200"}' in text
    assert "gridpilot_http_request_duration_seconds_bucket" in text


def test_the_plan_counter_counts_every_plan(client: InProcess) -> None:
    # The labelled child is cached (Telemetry.count_plans): each plan must still count.
    line = 'gridpilot_plans_total{planner="astar",status="found"}'

    def count() -> float:
        text = client.get("/metrics").text
        values = [float(r.split()[-1]) for r in text.splitlines() if r.startswith(line)]
        return values[0] if values else 0.0

    before = count()
    for _ in range(3):
        assert client.post("/v1/plan", json=plan_body()).status_code == 200
    assert count() == before + 3


def test_typed_error_raised_in_the_worker_keeps_its_problem(client: InProcess) -> None:
    installed = {p["name"] for p in client.get("/v1/planners").json()["planners"]}
    if "jps" not in installed:
        pytest.skip("jps (8-connected only) is not installed")
    response = client.post("/v1/plan", json=plan_body(planner="jps", movement="4-connected"))
    body = assert_problem(response, 422, "unsupported_movement")
    assert "8-connected" in body["supported"]


def test_every_installed_planner_warmed(client: InProcess) -> None:
    ready = client.get("/readyz").json()
    assert ready["checks"]["kernels"] == "warm"
    for planner in client.get("/v1/planners").json()["planners"]:
        assert planner["warm"] == "ok", planner


def test_chunked_body_over_the_size_limit(client: InProcess) -> None:
    chunk = b" " * (256 * 1024)

    async def chunks() -> AsyncIterator[bytes]:
        yield b'{"grid": '
        for _ in range(MAX_BODY_BYTES // len(chunk) + 2):
            yield chunk
        yield b"}"

    response = client.post(
        "/v1/plan", content=chunks(), headers={"content-type": "application/json"}
    )
    assert "content-length" not in response.request.headers
    assert_problem(response, 413, "body_too_large")


def test_readyz_is_503_with_the_reason_on_an_unmigrated_database(tmp_path: Path) -> None:
    settings = make_settings(tmp_path, migrate=False, warm=False)
    unmigrated = InProcess(create_app(settings))
    try:
        assert unmigrated.get("/healthz").status_code == 200
        body = assert_problem(unmigrated.get("/readyz"), 503, "not_ready")
        assert "head is" in body["detail"] and "database" in body["checks"]
        assert "Retry-After" in unmigrated.get("/readyz").headers
    finally:
        unmigrated.close()

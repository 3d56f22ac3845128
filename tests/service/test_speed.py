"""The execution path of issue 13: one run per request whose figures are the
harness's, the paper protocol on request, batch queries on a stored map, planners
refused while compiling, which selector decided, and the pool sizes in /metrics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from service_helpers import InProcess, assert_problem, scenarios_for, upload_map_file

from gridpilot.plugins.capabilities import Execution
from gridpilot.plugins.contract import Budget, Problem
from gridpilot.plugins.formats import read_movingai_map
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.harness import measure
from gridpilot.plugins.registry import load_registry
from gridpilot.service.warmup import COMPILING

pytest_plugins = ["service_fixtures"]


def _random_body(seed: int) -> tuple[dict[str, object], Problem]:
    rng = np.random.default_rng(seed)
    blocked = rng.random((100, 100)) < 0.25
    blocked[5, 5] = blocked[90, 80] = False
    grid = Grid(blocked)
    body = {
        "grid": {"rows": grid.to_rows()},
        "start": {"x": 5, "y": 5},
        "goal": {"x": 80, "y": 90},
        "planner": "astar",
    }
    return body, Problem(grid, (5, 5), (80, 90))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_default_reply_metrics_are_the_harness_figures(client: InProcess, seed: int) -> None:
    body, problem = _random_body(seed)
    reply = client.post("/v1/plan", json=body).json()
    astar = load_registry().get("astar")
    reference = measure(astar, problem, None, Budget(), repeats=5, memory=False)
    m = reference.metrics
    assert reply["status"] == str(m.status)
    assert reply["metrics"]["expansions"] == m.expansions
    assert reply["metrics"]["generated"] == m.generated
    assert reply["metrics"]["path_cost"] == m.path_cost  # exactly: same path, same sum
    assert reply["path"] == reference.result.path.tolist()
    # Time: one run against a median of five; "within noise" on shared cores.
    assert 0 < reply["metrics"]["solving_time_ms"] < 10 * m.solving_time_ms_max + 5


def test_thread_planners_run_in_process(client: InProcess) -> None:
    state = client.app.state.gridpilot
    for info in state.registry:
        assert state.executor.mode(info.name) is info.planner.capabilities.execution
    assert state.executor.mode("astar") is Execution.THREAD


def test_paper_protocol_stays_within_the_time_limit(client: InProcess) -> None:
    side = 1500
    blocked = np.zeros((side, side), dtype=bool)
    blocked[side - 3, side - 3 :] = blocked[side - 3 :, side - 3] = True  # goal walled in
    body = {
        "grid": {"width": side, "height": side, "bits": Grid(blocked).to_bits()},
        "start": {"x": 0, "y": 0},
        "goal": {"x": side - 1, "y": side - 1},
        "planner": "dijkstra",
        "time_limit_ms": 150,
        "measure": "paper",
    }
    reply = client.post("/v1/plan", json=body)
    assert reply.status_code == 200, reply.text
    assert reply.json()["status"] == "budget_exhausted"


def test_batch_answers_in_order_and_a_bad_query_fails_alone(
    client: InProcess, movingai: Path
) -> None:
    map_path = next(p for p in sorted(movingai.rglob("*.map")) if "maze" not in p.name)
    stored = upload_map_file(client, map_path)
    grid = read_movingai_map(map_path)
    scens = scenarios_for(map_path, 12)
    blocked_y, blocked_x = map(int, np.argwhere(grid.blocked)[0])
    queries = [{"start": {"x": s.start[0], "y": s.start[1]},
                "goal": {"x": s.goal[0], "y": s.goal[1]}} for s in scens]  # fmt: skip
    bad = {"start": {"x": blocked_x, "y": blocked_y}, "goal": queries[0]["goal"]}
    queries.insert(3, bad)
    reply = client.post(f"/v1/maps/{stored['id']}/plans", json={"queries": queries,
                                                                 "planner": "astar"})  # fmt: skip
    assert reply.status_code == 200, reply.text
    results = reply.json()["results"]
    assert len(results) == len(queries)
    assert results[3]["status"] == "error"
    assert results[3]["problem"]["code"] == "blocked_endpoint"
    good = results[:3] + results[4:]
    for sc, result in zip(scens, good, strict=True):
        assert result["status"] == "found"
        assert result["path"][0] == list(sc.start) and result["path"][-1] == list(sc.goal)
        assert sc.agrees(result["metrics"]["path_cost"]), (sc, result["metrics"]["path_cost"])


def test_batch_by_priority_and_its_limits(client: InProcess, movingai: Path) -> None:
    map_path = next(p for p in sorted(movingai.rglob("*.map")) if "maze" not in p.name)
    stored = upload_map_file(client, map_path)
    scens = scenarios_for(map_path, 3)
    queries = [{"start": {"x": s.start[0], "y": s.start[1]},
                "goal": {"x": s.goal[0], "y": s.goal[1]}} for s in scens]  # fmt: skip
    url = f"/v1/maps/{stored['id']}/plans"
    reply = client.post(url, json={"queries": queries, "priority": "path_cost"}).json()
    assert [r["status"] for r in reply["results"]] == ["found"] * 3
    limit = client.app.state.gridpilot.settings.max_batch_queries
    too_many = {"queries": [queries[0]] * (limit + 1), "planner": "astar"}
    assert_problem(client.post(url, json=too_many), 422, "batch_too_large")
    missing = client.post("/v1/maps/" + "0" * 64 + "/plans", json=too_many | {"queries": []})
    assert_problem(missing, 404, "map_not_found")


def test_a_planner_still_compiling_is_a_503_with_retry_after(client: InProcess) -> None:
    state = client.app.state.gridpilot
    body, _ = _random_body(1)
    state.warmup.state["astar"] = COMPILING
    try:
        response = client.post("/v1/plan", json=body)
        problem = assert_problem(response, 503, "planner_compiling")
        assert int(response.headers["retry-after"]) >= 1
        assert problem["planner"] == "astar" and "compiling" in problem["detail"]
        ready = client.get("/readyz")
        assert ready.status_code == 503
        assert ready.json()["compiling_planners"] == ["astar"]
        assert "compiling 1 of" in ready.json()["detail"]
        assert "astar" not in ready.json()["ready_planners"]
    finally:
        state.warmup.state["astar"] = "ok"
    assert client.post("/v1/plan", json=body).status_code == 200
    assert client.get("/readyz").json()["status"] == "ready"


@pytest.mark.parametrize(
    ("selector", "name"), [("paper", "paper"), ("default", "shipped-default")]
)
def test_select_says_which_selector_decided(client: InProcess, selector: str, name: str) -> None:
    body, _ = _random_body(1)
    del body["planner"]
    reply = client.post("/v1/select", json=body | {"priority": "solving_time",
                                                   "selector": selector})  # fmt: skip
    assert reply.status_code == 200, reply.text
    assert reply.json()["selection"]["selector"] == name


def test_metrics_show_the_pool_sizes(client: InProcess) -> None:
    state = client.app.state.gridpilot
    text = client.get("/metrics").text
    assert f'gridpilot_executor_pool_size{{kind="thread"}} {state.executor.threads:.1f}' in text
    assert f'gridpilot_executor_pool_size{{kind="process"}} {state.pool.size:.1f}' in text


def test_floor_route_answers_a_constant(client: InProcess) -> None:
    first = client.post("/v1/floor", json={"anything": 1})
    assert first.status_code == 200 and first.content == client.post("/v1/floor").content

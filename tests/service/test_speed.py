"""The execution path of issue 13: one run per request whose figures are the
harness's, the paper protocol on request, batch queries on a stored map, planners
refused while compiling, which selector decided, and the pool sizes in /metrics."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from service_helpers import (
    InProcess,
    assert_problem,
    make_settings,
    scenarios_for,
    upload_map_file,
)

from gridpilot.plugins.capabilities import Execution
from gridpilot.plugins.contract import Budget, Problem
from gridpilot.plugins.formats import read_movingai_map
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.harness import measure
from gridpilot.plugins.registry import load_registry
from gridpilot.service.app import create_app
from gridpilot.service.executor import PlanTask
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
    client.post("/v1/plan", json=body)  # the first call of a process pays for its arrays
    reply = client.post("/v1/plan", json=body).json()
    astar = load_registry().get("astar")
    reference = measure(astar, problem, None, Budget(), repeats=5, memory=False)
    m = reference.metrics
    assert reply["status"] == str(m.status)
    assert reply["metrics"]["expansions"] == m.expansions
    assert reply["metrics"]["generated"] == m.generated
    assert reply["metrics"]["path_cost"] == m.path_cost  # exactly: same path, same sum
    assert reply["path"] == reference.result.path.tolist()
    # Time: one run against a median of five. Not a speed test (that is loadbench):
    # the bound catches a figure in other units or of other work, not noise.
    assert 0 < reply["metrics"]["solving_time_ms"] < 10 * m.solving_time_ms_max + 50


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


@pytest.fixture(scope="module")
def short_loop(tmp_path_factory: pytest.TempPathFactory) -> Iterator[InProcess]:
    """An app whose event-loop plans may search for a microsecond only."""
    settings = make_settings(tmp_path_factory.mktemp("loop"), loop_plan_ms=0.001)
    wrapper = InProcess(create_app(settings))
    yield wrapper
    wrapper.close()


def _threaded_runs(client: InProcess, body: dict[str, Any]) -> tuple[dict[str, Any], int]:
    """The reply to ``body`` and how many runs went to a planning thread for it."""
    executor = client.app.state.gridpilot.executor
    calls = []
    run = executor.run

    async def counting(task: Any) -> Any:
        calls.append(task)
        return await run(task)

    executor.run = counting
    try:
        reply = client.post("/v1/plan", json=body)
    finally:
        del executor.run
    assert reply.status_code == 200, reply.text
    return reply.json(), len(calls)


def _walled_in(side: int) -> dict[str, Any]:
    blocked = np.zeros((side, side), dtype=bool)
    blocked[side - 3, side - 3 :] = blocked[side - 3 :, side - 3] = True
    return {
        "grid": {"width": side, "height": side, "bits": Grid(blocked).to_bits()},
        "start": {"x": 0, "y": 0},
        "goal": {"x": side - 1, "y": side - 1},
        "planner": "astar",
    }


def test_a_small_plan_runs_on_the_event_loop(short_loop: InProcess) -> None:
    tiny = {"grid": {"rows": ["...."]}, "start": {"x": 0, "y": 0}, "goal": {"x": 3, "y": 0},
            "planner": "astar"}  # fmt: skip
    reply, threaded = _threaded_runs(short_loop, tiny)
    assert reply["status"] == "found" and threaded == 0
    # Asked for a memory run or the paper protocol, it goes to a thread.
    _, threaded = _threaded_runs(short_loop, tiny | {"measure_memory": True})
    assert threaded == 1


def test_a_plan_over_the_loop_cell_limit_runs_on_a_thread(short_loop: InProcess) -> None:
    limit = short_loop.app.state.gridpilot.settings.loop_plan_cells
    side = int(limit**0.5) + 1
    reply, threaded = _threaded_runs(short_loop, _walled_in(side))
    assert reply["status"] == "no_path" and threaded == 1


def test_a_loop_plan_that_needs_longer_finishes_on_a_thread(short_loop: InProcess) -> None:
    # About 16,000 expansions: more than one slice, so the loop's microsecond ends it
    # there, and a thread runs it again to its answer (not budget_exhausted).
    side = int(short_loop.app.state.gridpilot.settings.loop_plan_cells**0.5)
    reply, threaded = _threaded_runs(short_loop, _walled_in(side))
    assert reply["status"] == "no_path" and threaded == 1
    # An expansion limit that ends the loop's run is the answer; no second run.
    reply, threaded = _threaded_runs(short_loop, _walled_in(side) | {"max_expansions": 50})
    assert reply["status"] == "budget_exhausted" and threaded == 0


def test_a_limited_task_keeps_every_other_field() -> None:
    # PlanTask.limited spells its fields out; a field added later must not be dropped.
    planner = load_registry().get("astar")
    task = PlanTask("astar", Problem(Grid.empty(4, 1), (0, 0), (3, 0)), planner.parse_params(),
                    time_limit_ms=5.0, max_expansions=7, measure="paper", memory=True,
                    packed=b"\x00")  # fmt: skip
    assert {f.name for f in dataclasses.fields(PlanTask)} == {
        "planner", "problem", "params", "time_limit_ms", "max_expansions", "measure",
        "memory", "packed",
    }  # fmt: skip
    assert task.limited(2.0) == dataclasses.replace(task, time_limit_ms=2.0)

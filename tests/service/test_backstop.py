"""Hard limits: a planner that ignores its budget is killed and replaced; a plan over
its time limit returns in about its limit; /healthz answers while plans run."""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest
from service_helpers import InProcess, assert_problem, make_settings

from gridpilot.plugins.grid import Grid
from gridpilot.service.app import create_app

# Named fixture module, not a conftest.py (see service_fixtures).
pytest_plugins = ["service_fixtures"]

ROWS = ["....", "....", "...."]


@pytest.fixture(scope="module")
def stalling_client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[InProcess]:
    settings = make_settings(
        tmp_path_factory.mktemp("stall"),
        workers=2,
        kill_grace_ms=300,
        extra_planners=("stalling_planner:StallingPlanner",),
    )
    wrapper = InProcess(create_app(settings))
    yield wrapper
    wrapper.close()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A killed child stays a zombie until reaped; the pool joins it, so it is gone.
    return True


def test_overrunning_worker_is_killed_and_replaced(stalling_client: InProcess) -> None:
    state = stalling_client.app.state.gridpilot
    before = set(state.pool.pids)
    assert len(before) == 2
    body = {
        "grid": {"rows": ROWS},
        "start": {"x": 0, "y": 0},
        "goal": {"x": 3, "y": 2},
        "planner": "stalling",
        "params": {"stall_s": 120},
        "time_limit_ms": 300,
    }
    started = time.perf_counter()
    response = stalling_client.post("/v1/plan", json=body)
    elapsed = time.perf_counter() - started
    problem = assert_problem(response, 504, "budget_exceeded")
    assert "stalling" in problem["detail"]
    assert 0.6 <= elapsed < 5.0, elapsed  # limit 0.3 s + grace 0.3 s, not 120 s
    after_kill = set(state.pool.pids)
    killed = before - after_kill
    assert len(killed) == 1
    assert not _alive(killed.pop())
    deadline = time.monotonic() + 120
    while state.pool.alive < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    assert state.pool.alive == 2 and state.pool.restarts == 1
    assert len(set(state.pool.pids) - before) == 1  # one fresh process
    ok = stalling_client.post("/v1/plan", json={**body, "planner": "astar", "params": None})
    assert ok.status_code == 200 and ok.json()["status"] == "found"
    metrics = stalling_client.get("/metrics").text
    assert "gridpilot_worker_restarts 1.0" in metrics


def _big_empty_bits(side: int) -> dict[str, object]:
    return {"width": side, "height": side, "bits": Grid.empty(side, side).to_bits()}


@pytest.mark.slow
def test_plan_over_its_time_limit_returns_in_about_its_limit(server: str) -> None:
    # Dijkstra across an empty 2000x2000 grid takes about a second; the limit is 200 ms.
    body = {
        "grid": _big_empty_bits(2000),
        "start": {"x": 0, "y": 0},
        "goal": {"x": 1999, "y": 1999},
        "planner": "dijkstra",
        "time_limit_ms": 200,
        "measure_memory": False,
    }
    with httpx.Client(base_url=server, timeout=60) as http:
        started = time.perf_counter()
        response = http.post("/v1/plan", json=body)
        elapsed = time.perf_counter() - started
    assert response.status_code == 200, response.text
    out = response.json()
    assert out["status"] == "budget_exhausted"
    # Stopped by its limit (unlimited, this search takes seconds). The planner
    # allocates its arrays before its clock starts, and the machine is shared: the
    # bounds leave room for that, not for the seconds the whole search would take.
    assert out["metrics"]["solving_time_ms"] < 2 * 200
    assert elapsed < 1.0, elapsed  # decoding the grid and the round trip included


@pytest.mark.slow
def test_healthz_answers_while_long_plans_run(server: str) -> None:
    # That it answers, not how fast: its latency under this load is loadbench's row
    # "/healthz during 4 long plans".
    body = {
        "grid": _big_empty_bits(2000),
        "start": {"x": 0, "y": 0},
        "goal": {"x": 1999, "y": 1999},
        "planner": "dijkstra",
        "time_limit_ms": 8000,
        "measure_memory": False,
    }
    with httpx.Client(base_url=server, timeout=60) as http, ThreadPoolExecutor(4) as pool:
        # Four plans of about a second each keep both planning threads busy for seconds.
        plans = [pool.submit(http.post, "/v1/plan", json=body) for _ in range(4)]
        time.sleep(0.3)
        answered = []
        while not all(p.done() for p in plans) and len(answered) < 10:
            answered.append(http.get("/healthz").json())
        plans_outlived_the_checks = not all(p.done() for p in plans)
        results = [p.result() for p in plans]
    assert all(r.status_code == 200 for r in results)
    assert answered == [{"status": "ok"}] * 10
    assert plans_outlived_the_checks, "the plans ended before /healthz was asked"

"""Replanning sessions over HTTP: every planner behind one API, paths checked against
a fresh Dijkstra on the changed grid, limits, expiry and lost sessions."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from typing import Any

import httpx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from service_helpers import InProcess, assert_problem, make_settings

from gridpilot.benchmarks import oracle
from gridpilot.plugins.contract import Problem
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.harness import path_cost
from gridpilot.plugins.registry import default_registry
from gridpilot.service.app import create_app
from gridpilot.service.sessions import InProcessSessionStore, OpenSession

pytest_plugins = ["service_fixtures"]

ROWS = ["......", ".####.", "......", "......"]
OPTIMAL_FAMILIES = {"optimal", "incremental"}


def _open(client: InProcess, planner: str, rows: list[str], start: Any, goal: Any) -> Any:
    return client.post(
        "/v1/sessions",
        json={"grid": {"rows": rows}, "start": {"x": start[0], "y": start[1]},
              "goal": {"x": goal[0], "y": goal[1]}, "planner": planner},
    )  # fmt: skip


@pytest.fixture(scope="module")
def families(client: InProcess) -> dict[str, str]:
    listing = client.get("/v1/planners").json()["planners"]
    return {p["name"]: p["family"] for p in listing}


def test_open_replan_get_delete(client: InProcess) -> None:
    opened = _open(client, "dstar_lite", ROWS, (0, 0), (5, 3))
    assert opened.status_code == 201, opened.text
    body = opened.json()
    sid = body["id"]
    assert opened.headers["location"] == f"/v1/sessions/{sid}"
    assert body["status"] == "found" and body["replan"] == 0
    assert body["metrics"]["reused_state"] is False
    assert body["selection"]["method"] == "explicit"
    again = client.post(
        f"/v1/sessions/{sid}/replan",
        json={"changes": [{"x": 1, "y": 2, "blocked": True}], "start": {"x": 1, "y": 0}},
    )
    assert again.status_code == 200, again.text
    rb = again.json()
    assert rb["replan"] == 1 and rb["path"][0] == [1, 0] and rb["path"][-1] == [5, 3]
    assert rb["metrics"]["reused_state"] is True and rb["metrics"]["changed_cells"] == 1
    info = client.get(f"/v1/sessions/{sid}").json()
    assert info["start"] == {"x": 1, "y": 0} and info["replans"] == 2
    assert info["session"] == "moving-start" and info["blocked_cells"] == 5
    assert client.delete(f"/v1/sessions/{sid}").status_code == 204
    assert_problem(client.get(f"/v1/sessions/{sid}"), 404, "session_not_found")
    assert_problem(client.delete(f"/v1/sessions/{sid}"), 404, "session_not_found")


@pytest.mark.parametrize(
    ("planner", "reused"), [("lpastar", False), ("astar", False), ("dstar", True)]
)
def test_moved_start_is_reported_honestly(client: InProcess, planner: str, reused: bool) -> None:
    sid = _open(client, planner, ROWS, (0, 0), (5, 3)).json()["id"]
    moved = client.post(f"/v1/sessions/{sid}/replan", json={"start": {"x": 0, "y": 2}}).json()
    assert moved["metrics"]["reused_state"] is reused
    changed = client.post(
        f"/v1/sessions/{sid}/replan", json={"changes": [{"x": 3, "y": 3, "blocked": True}]}
    ).json()
    # LPA* repairs its re-rooted search after cell changes; A* always starts over.
    assert changed["metrics"]["reused_state"] is (planner != "astar")
    client.delete(f"/v1/sessions/{sid}")


def test_bad_replans_change_nothing(client: InProcess) -> None:
    sid = _open(client, "dstar_lite", ROWS, (0, 0), (5, 3)).json()["id"]
    url = f"/v1/sessions/{sid}/replan"
    on_goal = client.post(url, json={"changes": [{"x": 5, "y": 3, "blocked": True}]})
    assert_problem(on_goal, 422, "endpoint_change")
    outside = client.post(url, json={"changes": [{"x": 9, "y": 0, "blocked": True}]})
    assert_problem(outside, 422, "out_of_bounds")
    assert_problem(client.post(url, json={"start": {"x": 1, "y": 1}}), 422, "blocked_endpoint")
    assert_problem(client.post(url, json={"time_limit_ms": 1e9}), 422, "time_limit_too_large")
    # Cells are strict like every coordinate of the API: "0" and 1.0 are not integers.
    for change in ({"x": "0", "y": 0, "blocked": True}, {"x": 1.0, "y": 0, "blocked": True},
                   {"x": 1, "y": 0, "blocked": "yes"}):  # fmt: skip
        assert_problem(client.post(url, json={"changes": [change]}), 422, "validation_error")
    assert client.get(f"/v1/sessions/{sid}").json()["replans"] == 1
    assert_problem(client.post("/v1/sessions/nope/replan", json={}), 404, "session_not_found")
    client.delete(f"/v1/sessions/{sid}")


def _check_step(family: str, body: dict[str, Any], grid: Grid, start: Any, goal: Any) -> None:
    optimum = oracle.cost(grid.blocked, start, goal)
    if body["status"] == "no_path":
        assert math.isinf(optimum)
        return
    assert body["status"] == "found", body
    path = np.array(body["path"], dtype=np.int64)
    assert tuple(path[0]) == start and tuple(path[-1]) == goal
    cost = path_cost(Problem(grid, start, goal), path)  # raises on any illegal move
    assert body["metrics"]["path_cost"] == pytest.approx(cost)
    if family in OPTIMAL_FAMILIES:
        assert cost == pytest.approx(optimum, abs=1e-9)


_STEP = st.tuples(
    st.lists(st.tuples(st.integers(0, 9), st.integers(0, 7), st.booleans()), max_size=8),
    st.integers(0, 4),  # how far along the path the agent moves
)


@pytest.mark.parametrize("planner", sorted(info.name for info in default_registry()))
@settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    seed=st.integers(0, 2**16),
    density=st.floats(0.0, 0.35),
    steps=st.lists(_STEP, min_size=1, max_size=6),
)
def test_sequences_of_changes_and_moves(
    client: InProcess, families: dict[str, str], planner: str, seed: int,
    density: float, steps: list[Any],
) -> None:  # fmt: skip
    rng = np.random.default_rng(seed)
    blocked = rng.random((8, 10)) < density
    start, goal = (0, 0), (9, 7)
    blocked[0, 0] = blocked[7, 9] = False
    grid = Grid(blocked)
    opened = _open(client, planner, grid.to_rows(), start, goal)
    assert opened.status_code == 201, opened.text
    body = opened.json()
    sid = body["id"]
    _check_step(families[planner], body, grid, start, goal)
    for cells, advance in steps:
        path = body["path"]
        if path and body["status"] == "found":
            start = tuple(path[min(advance, len(path) - 1)])
        changes = {(x, y): b for x, y, b in cells if (x, y) not in (start, goal)}
        grid = grid.with_cells(changes)
        body = client.post(
            f"/v1/sessions/{sid}/replan",
            json={"changes": [{"x": x, "y": y, "blocked": b} for (x, y), b in changes.items()],
                  "start": {"x": start[0], "y": start[1]}},
        ).json()  # fmt: skip
        assert "id" in body, body
        _check_step(families[planner], body, grid, start, goal)
    assert client.delete(f"/v1/sessions/{sid}").status_code == 204


@pytest.fixture(scope="module")
def limited(tmp_path_factory: pytest.TempPathFactory) -> Iterator[InProcess]:
    settings = make_settings(
        tmp_path_factory.mktemp("sessions"),
        max_sessions=1,
        max_session_cells=30,
        session_ttl_s=0.5,
        extra_planners=("faulty_session_planner:FaultySessionPlanner",),
    )
    wrapper = InProcess(create_app(settings))
    yield wrapper
    wrapper.close()


def test_limits_and_expiry(limited: InProcess) -> None:
    big = ["." * 10] * 4
    assert_problem(_open(limited, "astar", big, (0, 0), (1, 1)), 422, "session_grid_too_large")
    first = _open(limited, "astar", ROWS, (0, 0), (5, 3))
    assert first.status_code == 201
    full = assert_problem(_open(limited, "astar", ROWS, (0, 0), (5, 3)), 503, "too_many_sessions")
    assert full["limit"] == 1
    time.sleep(0.7)  # idle past the TTL: expired, and its slot is free again
    assert_problem(limited.get(f"/v1/sessions/{first.json()['id']}"), 404, "session_not_found")
    second = _open(limited, "astar", ROWS, (0, 0), (5, 3))
    assert second.status_code == 201
    limited.delete(f"/v1/sessions/{second.json()['id']}")


def test_a_failed_session_is_lost_never_wrong(limited: InProcess) -> None:
    sid = _open(limited, "faulty_session", ROWS, (0, 0), (5, 3)).json()["id"]
    failed = limited.post(f"/v1/sessions/{sid}/replan", json={"start": {"x": 1, "y": 0}})
    assert_problem(failed, 500, "planner_fault")
    assert_problem(limited.get(f"/v1/sessions/{sid}"), 410, "session_lost")
    lost = limited.post(f"/v1/sessions/{sid}/replan", json={"start": {"x": 1, "y": 0}})
    assert_problem(lost, 410, "session_lost")
    assert limited.delete(f"/v1/sessions/{sid}").status_code == 204


def test_store_expires_by_its_clock() -> None:
    now = [0.0]
    store = InProcessSessionStore(2, 10.0, clock=lambda: now[0])
    a = OpenSession(replanner=_dummy_replanner(), decision=None, map_ref=None)
    store.add(a)
    now[0] = 9.0
    assert store.get(a.id) is a  # touched at 9
    now[0] = 18.5
    assert store.idle_s(store.get(a.id, touch=False)) == pytest.approx(9.5)
    now[0] = 19.5
    assert len(store) == 0


def _dummy_replanner() -> Any:
    from gridpilot.plugins.replanner import Replanner

    astar = default_registry().get("astar")
    return Replanner(astar, Problem(Grid.empty(3, 3), (0, 0), (2, 2)), astar.Params())


def test_expansion_limit_holds_for_every_replan(client: InProcess) -> None:
    body = {"grid": {"rows": ROWS}, "start": {"x": 0, "y": 0}, "goal": {"x": 5, "y": 3},
            "planner": "astar", "max_expansions": 1}  # fmt: skip
    opened = client.post("/v1/sessions", json=body).json()
    assert opened["status"] == "budget_exhausted" and opened["path"] == []
    again = client.post(f"/v1/sessions/{opened['id']}/replan", json={}).json()
    assert again["status"] == "budget_exhausted" and again["metrics"]["path_cost"] is None
    client.delete(f"/v1/sessions/{opened['id']}")


def test_sessions_in_a_served_process(server: str) -> None:
    with httpx.Client(base_url=server, timeout=120) as http:
        body = {"grid": {"rows": ROWS}, "start": {"x": 0, "y": 0}, "goal": {"x": 5, "y": 3},
                "planner": "dstar_lite"}  # fmt: skip
        opened = http.post("/v1/sessions", json=body)
        assert opened.status_code == 201, opened.text
        sid = opened.json()["id"]
        moved = http.post(
            f"/v1/sessions/{sid}/replan",
            json={"changes": [{"x": 2, "y": 2, "blocked": True}], "start": {"x": 0, "y": 2}},
        ).json()
        grid = Grid.from_array(np.array([[c == "#" for c in r] for r in ROWS])).with_cells(
            {(2, 2): True}
        )
        assert moved["metrics"]["reused_state"] is True
        _check_step("incremental", moved, grid, (0, 2), (5, 3))
        assert http.delete(f"/v1/sessions/{sid}").status_code == 204

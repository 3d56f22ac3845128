"""POST /v1/navigate: whole episodes in the service, checked move by move against
the true world (the dynamic-core validator's rules, applied here to the HTTP reply)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from service_helpers import InProcess, assert_problem

from gridpilot.benchmarks import oracle
from gridpilot.plugins.contract import Problem
from gridpilot.plugins.dynamic import EpisodeSpec, run_episode
from gridpilot.plugins.formats import grid_from_rows
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.harness import path_cost
from gridpilot.plugins.registry import default_registry

pytest_plugins = ["service_fixtures"]

ROWS = ["........", ".######.", "......#.", ".####.#.", "........"]
START, GOAL = (0, 0), (7, 4)
PLANNERS = sorted(info.name for info in default_registry())


def _body(planner: str, episode: dict[str, Any], rows: list[str] = ROWS) -> dict[str, Any]:
    start, goal = {"x": START[0], "y": START[1]}, {"x": GOAL[0], "y": GOAL[1]}
    return {"grid": {"rows": rows}, "start": start, "goal": goal, "planner": planner,
            "episode": episode}  # fmt: skip


def _check_moves(reply: dict[str, Any], rows: list[str]) -> None:
    # Replay the true world from the reply's world changes; every move must be legal
    # on the world as it was then (adjacent, free, no corner cutting).
    truth = grid_from_rows(rows).blocked.copy()
    trajectory = [tuple(c) for c in reply["trajectory"]]
    assert trajectory[0] == START and len(reply["moves"]) == len(trajectory)
    for i, move in enumerate(reply["moves"]):
        assert move["move"] == i and tuple(move["cell"]) == trajectory[i]
        for x, y, blocked in move["world_changes"]:
            truth[y, x] = blocked
        if i + 1 < len(trajectory):
            step = np.array([trajectory[i], trajectory[i + 1]], dtype=np.int64)
            if tuple(step[0]) != tuple(step[1]):  # waiting in place is allowed
                path_cost(Problem(Grid(truth), START, GOAL), step)


@pytest.mark.parametrize("planner", PLANNERS)
@pytest.mark.parametrize(
    "episode",
    [
        pytest.param({"kind": "unknown", "sensor_radius": 1}, id="unknown"),
        pytest.param(
            {"kind": "changes", "changes": {"cells": 3, "every": 2}, "seed": 4}, id="changes"
        ),
    ],
)
def test_every_planner_navigates(client: InProcess, planner: str, episode: dict[str, Any]) -> None:
    response = client.post("/v1/navigate", json=_body(planner, episode))
    assert response.status_code == 200, response.text
    reply = response.json()
    assert reply["planner"] == planner and reply["selection"]["method"] == "explicit"
    _check_moves(reply, ROWS)
    metrics = reply["metrics"]
    assert metrics["moves"] == len(reply["trajectory"]) - 1
    optimum = oracle.cost(grid_from_rows(ROWS).blocked, START, GOAL)
    assert metrics["optimal_cost"] == pytest.approx(optimum)
    if episode["kind"] == "unknown":  # the truth never changes and the goal is reachable
        assert reply["status"] == "reached"
        assert tuple(reply["trajectory"][-1]) == GOAL
        assert metrics["traversed_cost"] >= optimum - 1e-9
    else:
        assert reply["status"] in {"reached", "gave_up", "unreachable", "budget_exhausted"}


def test_reply_is_the_episode_loop_s(client: InProcess) -> None:
    episode = {"kind": "unknown", "sensor_radius": 2}
    reply = client.post("/v1/navigate", json=_body("dstar_lite", episode)).json()
    planner = default_registry().get("dstar_lite")
    local = run_episode(
        planner, Problem(grid_from_rows(ROWS), START, GOAL), EpisodeSpec(**episode)
    ).to_json()
    assert reply["trajectory"] == local["trajectory"] and reply["status"] == local["status"]
    assert [m["observed"] for m in reply["moves"]] == [m["observed"] for m in local["moves"]]
    assert set(reply) == set(local) | {"selection", "map"}


def test_unreachable_goal_and_dynamic_priority(client: InProcess) -> None:
    walled = ["...#....", "...#....", "...#....", "...#....", "...#...."]
    body = _body("astar", {"kind": "unknown", "sensor_radius": 1}, walled)
    del body["planner"]
    body["priority"] = "reaction_time"
    reply = client.post("/v1/navigate", json=body).json()
    assert reply["status"] == "unreachable"
    assert reply["selection"]["method"] == "selector"
    assert reply["selection"]["priority"] == "reaction_time"
    body["priority"] = "memory"  # a static priority: not one of navigation's
    assert_problem(client.post("/v1/navigate", json=body), 422, "validation_error")
    assert math.isinf(oracle.cost(grid_from_rows(walled).blocked, START, GOAL))


def test_navigate_errors(client: InProcess) -> None:
    bad_event = _body("astar", {"kind": "events", "events": [{"move": 1, "x": 7, "y": 4,
                                                              "blocked": True}]})  # fmt: skip
    response = client.post("/v1/navigate", json=bad_event)
    assert response.status_code == 422, response.text
    assert_problem(client.post("/v1/navigate", json=_body("nope", {})), 422, "unknown_planner")
    body = _body("astar", {})
    body["time_limit_ms"] = 1e9
    assert_problem(client.post("/v1/navigate", json=body), 422, "time_limit_too_large")
    body = _body("astar", {"kind": "sideways"})
    assert_problem(client.post("/v1/navigate", json=body), 422, "validation_error")

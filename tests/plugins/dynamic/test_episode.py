"""The navigation loop: every installed planner, every kind of episode, checked move by
move by the independent validator; statuses sound; the JSON shape."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from validator import check_episode

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.dynamic import EpisodeSpec, Event, parse_events, run_episode
from gridpilot.plugins.errors import BadEpisodeError
from gridpilot.plugins.grid import Grid, Movement
from gridpilot.plugins.registry import default_registry

REGISTRY = default_registry()
NAMES = REGISTRY.names()
MOVE_KEYS = {"move", "cell", "observed", "world_changes", "replanned", "planning_ms", "expansions"}
METRIC_KEYS = {
    "moves", "traversed_cost", "optimal_cost", "cost_ratio", "total_planning_ms",
    "max_move_planning_ms", "p95_move_planning_ms", "replans", "expansions", "peak_memory_kb",
}  # fmt: skip


def random_grid(seed: int, size: int = 30, density: float = 0.25) -> np.ndarray:
    blocked = np.random.default_rng(seed).random((size, size)) < density
    blocked[0, 0] = blocked[-1, -1] = False
    return blocked


def run(name: str, blocked: np.ndarray, start, goal, **spec):  # type: ignore[no-untyped-def]
    planner = REGISTRY.get(name)
    problem = Problem(Grid(blocked), start, goal)
    return run_episode(planner, problem, EpisodeSpec(**spec)).to_json()


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("kind", ["unknown", "changes"])
def test_every_planner_completes_and_is_legal(name: str, kind: str) -> None:
    for seed in range(3):
        blocked = random_grid(seed)
        goal = (29, 29)
        reply = run(name, blocked, (0, 0), goal, kind=kind, seed=seed, wait_moves=4,
                    changes={"cells": 2, "every": 5})  # fmt: skip
        check_episode(reply, blocked, (0, 0), goal, changing=kind == "changes")
        assert reply["status"] != "budget_exhausted"


def test_json_shape() -> None:
    reply = run("dstar_lite", random_grid(0), (0, 0), (29, 29))
    assert set(reply) == {"status", "planner", "trajectory", "moves", "metrics"}
    assert reply["planner"] == "dstar_lite"
    assert all(set(m) == MOVE_KEYS for m in reply["moves"])
    assert set(reply["metrics"]) == METRIC_KEYS
    first = reply["moves"][0]
    assert first["replanned"] and first["observed"]  # it sensed and planned at the start
    assert all(len(o) == 3 and isinstance(o[2], bool) for o in first["observed"])
    assert reply["metrics"]["cost_ratio"] >= 1.0 - 1e-9


@pytest.mark.parametrize("name", NAMES)
def test_walled_goal_is_unreachable_in_unknown_terrain(name: str) -> None:
    blocked = np.zeros((20, 20), dtype=bool)
    blocked[10:13, 10] = blocked[10:13, 12] = blocked[10, 10:13] = blocked[12, 10:13] = True
    reply = run(name, blocked, (0, 0), (11, 11), sensor_radius=2)
    check_episode(reply, blocked, (0, 0), (11, 11))
    assert reply["status"] == "unreachable"


def test_prior_obstacles_that_are_wrong_do_not_make_it_unreachable() -> None:
    blocked = np.zeros((12, 12), dtype=bool)
    prior = np.zeros_like(blocked)
    prior[:, 6] = True  # the prior claims a wall that does not exist
    planner = REGISTRY.get("astar")
    problem = Problem(Grid(blocked), (0, 0), (11, 11))
    result = run_episode(planner, problem, EpisodeSpec(sensor_radius=1), prior=Grid(prior))
    check_episode(result.to_json(), blocked, (0, 0), (11, 11))
    assert result.status == "reached"


@pytest.mark.parametrize("name", ["astar", "dstar_lite", "lpastar", "rtaastar", "dstar"])
def test_scripted_door_closes_and_opens(name: str) -> None:
    blocked = np.zeros((9, 15), dtype=bool)
    blocked[:, 7] = True
    blocked[4, 7] = False  # one door
    events = parse_events("2 7 4 blocked\n12 7 4 free  # the door reopens\n")
    reply = run(name, blocked, (0, 4), (14, 4), kind="events", events=events, wait_moves=20)
    check_episode(reply, blocked, (0, 4), (14, 4), changing=True)
    assert reply["status"] == "reached"
    assert any(m["world_changes"] for m in reply["moves"])
    # Closed for good: with no event left the verdict is a proof.
    events = (Event(move=1, x=7, y=4, blocked=True),)
    reply = run(name, blocked, (0, 4), (14, 4), kind="events", events=events, wait_moves=5)
    assert reply["status"] == "unreachable"


def test_changing_world_waits_then_gives_up() -> None:
    blocked = np.zeros((5, 9), dtype=bool)
    blocked[:, 4] = True
    blocked[2, 4] = False
    events = (Event(move=0, x=4, y=2, blocked=True), Event(move=50, x=4, y=2, blocked=False))
    reply = run("dstar_lite", blocked, (0, 2), (8, 2), kind="events", events=events, wait_moves=3)
    check_episode(reply, blocked, (0, 2), (8, 2), changing=True)
    assert reply["status"] == "gave_up"
    assert reply["trajectory"][-4:] == [[0, 2]] * 4  # three waits in place


def test_line_of_sight_sensor_and_movements() -> None:
    blocked = random_grid(5)
    for movement in Movement:
        planner = REGISTRY.get("dstar_lite")
        problem = Problem(Grid(blocked), (0, 0), (29, 29), movement)
        spec = EpisodeSpec(sensor="line_of_sight", sensor_radius=4)
        reply = run_episode(planner, problem, spec).to_json()
        check_episode(reply, blocked, (0, 0), (29, 29), movement=movement)


def test_bad_events_are_input_errors() -> None:
    with pytest.raises(BadEpisodeError, match="line 2"):
        parse_events("1 2 3 blocked\n1 2 three free\n")
    blocked = np.zeros((5, 5), dtype=bool)
    with pytest.raises(BadEpisodeError, match="goal"):
        run(
            "astar",
            blocked,
            (0, 0),
            (4, 4),
            kind="events",
            events=[Event(move=1, x=4, y=4, blocked=True)],
        )


def test_max_moves_ends_budget_exhausted() -> None:
    reply = run("astar", random_grid(1), (0, 0), (29, 29), max_moves=5)
    assert reply["status"] == "budget_exhausted" and reply["metrics"]["moves"] == 5


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    density=st.floats(0.0, 0.45),
    radius=st.integers(1, 4),
    name=st.sampled_from(["dstar_lite", "dstar", "lpastar", "astar", "lrtastar", "rtaastar"]),
    kind=st.sampled_from(["unknown", "changes"]),
)
def test_random_grids_property(
    seed: int, density: float, radius: int, name: str, kind: str
) -> None:
    rng = np.random.default_rng(seed)
    size = int(rng.integers(4, 20))
    blocked = rng.random((size, size)) < density
    start = (int(rng.integers(size)), int(rng.integers(size)))
    goal = (int(rng.integers(size)), int(rng.integers(size)))
    blocked[start[1], start[0]] = blocked[goal[1], goal[0]] = False
    reply = run(name, blocked, start, goal, kind=kind, sensor_radius=radius, seed=seed,
                wait_moves=3, changes={"cells": 1, "every": 3})  # fmt: skip
    check_episode(reply, blocked, start, goal, changing=kind == "changes")
    assert reply["status"] != "budget_exhausted"

"""A* and Dijkstra against an independent oracle (scipy's csgraph on the explicit graph)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gridpilot.benchmarks.oracle import distances
from gridpilot.plugins.builtin.astar import AStarPlanner
from gridpilot.plugins.builtin.dijkstra import DijkstraPlanner
from gridpilot.plugins.contract import Budget, Planner, Problem, Status
from gridpilot.plugins.errors import BadParametersError, BlockedEndpointError, OutOfBoundsError
from gridpilot.plugins.formats import grid_from_rows
from gridpilot.plugins.grid import Grid, Heuristic, Movement
from gridpilot.plugins.harness import measure, validate_path
from gridpilot.plugins.kernels.best_first import CLOSED, best_first_search
from gridpilot.plugins.kernels.space import SearchSpace

PLANNERS = [AStarPlanner(), DijkstraPlanner()]
IDS = [p.name for p in PLANNERS]


@st.composite
def problems(draw: Any) -> Problem:
    width = draw(st.integers(1, 64))
    height = draw(st.integers(1, 64))
    density = draw(st.floats(0.0, 0.6))
    seed = draw(st.integers(0, 2**32 - 1))
    blocked = np.random.default_rng(seed).random((height, width)) < density
    start = (draw(st.integers(0, width - 1)), draw(st.integers(0, height - 1)))
    goal = (draw(st.integers(0, width - 1)), draw(st.integers(0, height - 1)))
    blocked[start[1], start[0]] = blocked[goal[1], goal[0]] = False
    movement = draw(st.sampled_from(list(Movement)))
    heuristic = draw(st.sampled_from(list(Heuristic)))
    return Problem(Grid(blocked), start, goal, movement, heuristic)


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)  # fmt: skip
@given(problems())
def test_cost_and_reachability_match_csgraph(problem: Problem) -> None:
    dist = distances(problem.grid.blocked, problem.start, problem.movement)
    optimum = float(dist[problem.goal[1], problem.goal[0]])
    for planner in PLANNERS:
        result = planner.plan(problem, planner.Params(), Budget())
        cost = validate_path(problem, result, planner=planner.name)  # raises on any fault
        if math.isinf(optimum):
            assert result.status is Status.NO_PATH, planner.name
            # Exhausting the start's region means expanding every state in it.
            assert result.expansions == int(np.isfinite(dist).sum())
        else:
            assert result.status is Status.FOUND, planner.name
            assert abs(cost - optimum) <= 1e-9, (planner.name, cost, optimum)


@settings(max_examples=40, deadline=None)
@given(problems(), st.floats(1.0, 5.0))
def test_weighted_best_first_stays_within_its_bound(problem: Problem, weight: float) -> None:
    dist = distances(problem.grid.blocked, problem.start, problem.movement)
    optimum = float(dist[problem.goal[1], problem.goal[0]])
    space = SearchSpace.from_problem(problem)
    outcome = best_first_search(space, Budget(), weight=weight)
    if math.isinf(optimum):
        assert outcome.code != 0
        return
    cost = outcome.g[space.goal]
    assert optimum - 1e-9 <= cost <= weight * optimum + 1e-9


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
@pytest.mark.parametrize("movement", list(Movement), ids=[m.value for m in Movement])
def test_open_grid_costs(planner: Planner, movement: Movement) -> None:
    problem = Problem(Grid.empty(6, 4), (0, 0), (5, 3), movement)
    cost = validate_path(problem, planner.plan(problem, planner.Params(), Budget()))
    expected = {Movement.FOUR: 8.0}.get(movement, 2.0 + 3 * math.sqrt(2.0))
    assert cost == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_start_equals_goal(planner: Planner) -> None:
    problem = Problem(Grid.empty(3, 3), (1, 1), (1, 1))
    result = planner.plan(problem, planner.Params(), Budget())
    assert result.status is Status.FOUND and result.path.tolist() == [[1, 1]]


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_corner_rule_decides_reachability(planner: Planner) -> None:
    grid = grid_from_rows([".#", "#."])
    strict = Problem(grid, (0, 0), (1, 1))
    assert planner.plan(strict, planner.Params(), Budget()).status is Status.NO_PATH
    cutting = Problem(grid, (0, 0), (1, 1), Movement.OCTILE_CORNER_CUTTING)
    result = planner.plan(cutting, planner.Params(), Budget())
    assert result.status is Status.FOUND and result.path.tolist() == [[0, 0], [1, 1]]


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_endpoints_are_checked_before_any_search(planner: Planner) -> None:
    grid = grid_from_rows(["..", ".#"])
    with pytest.raises(OutOfBoundsError, match=r"goal \(2, 0\) is outside the 2x2 grid"):
        planner.plan(Problem(grid, (0, 0), (2, 0)), planner.Params(), Budget())
    with pytest.raises(OutOfBoundsError, match="start"):
        planner.plan(Problem(grid, (0, -1), (0, 0)), planner.Params(), Budget())
    with pytest.raises(BlockedEndpointError, match=r"goal \(1, 1\) is on a blocked cell"):
        planner.plan(Problem(grid, (0, 0), (1, 1)), planner.Params(), Budget())


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_parameters_are_validated(planner: Planner) -> None:
    with pytest.raises(BadParametersError, match="weight") as info:
        planner.parse_params({"weight": 2})
    assert info.value.planner == planner.name and info.value.errors


# --- budgets: the expansion limit is exact, time and cancellation stop between slices ---


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
@pytest.mark.parametrize("limit", [1, 7, 100])
def test_expansion_limit_is_exact(planner: Planner, limit: int) -> None:
    problem = Problem(Grid.empty(60, 60), (0, 0), (59, 59), Movement.FOUR)
    result = planner.plan(problem, planner.Params(), Budget(max_expansions=limit))
    assert result.status is Status.BUDGET_EXHAUSTED
    assert result.expansions == limit and len(result.path) == 0


@pytest.mark.parametrize("planner", PLANNERS, ids=IDS)
def test_time_limit_and_cancellation_stop_the_search(planner: Planner) -> None:
    # The goal is walled in, so either planner would expand all 90k states first.
    walls = {(x, y): True for x in (297, 298, 299) for y in (297, 298, 299)}
    walls[(299, 299)] = False
    problem = Problem(Grid.empty(300, 300).with_cells(walls), (0, 0), (299, 299))
    for budget in (Budget(time_limit_ms=1e-6), Budget(cancelled=lambda: True)):
        result = planner.plan(problem, planner.Params(), budget)
        assert result.status is Status.BUDGET_EXHAUSTED
        assert 0 < result.expansions < 300 * 300


def test_search_resumes_across_slices_without_losing_state() -> None:
    # A cancellation check that never fires forces slicing; the answer must not change.
    rng = np.random.default_rng(11)
    grid = Grid(rng.random((150, 150)) < 0.3)
    grid = grid.with_cells({(0, 0): False, (149, 149): False})
    problem = Problem(grid, (0, 0), (149, 149))
    planner = DijkstraPlanner()
    whole = planner.plan(problem, planner.Params(), Budget())
    sliced = planner.plan(problem, planner.Params(), Budget(cancelled=lambda: False))
    assert sliced.status is whole.status
    assert sliced.expansions == whole.expansions
    assert np.array_equal(sliced.path, whole.path)


def test_memory_counts_the_kernels_working_arrays() -> None:
    # g (8 B), parent (4 B), heap keys (16 B), items and slots (8 B) per padded cell.
    grid = Grid.empty(200, 200)
    m = measure(DijkstraPlanner(), Problem(grid, (0, 0), (199, 199)), memory=True)
    padded = 202 * 202
    assert m.metrics.memory_kb is not None
    assert m.metrics.memory_kb * 1024 >= 30 * padded


@settings(max_examples=40, deadline=None)
@given(problems())
def test_closed_states_carry_their_exact_cost(problem: Problem) -> None:
    # Dijkstra settles states in cost order: every closed state's g is final, and
    # the reached mask and the touched counter agree with each other.
    dist = distances(problem.grid.blocked, problem.start, problem.movement)
    space = SearchSpace.from_problem(problem)
    outcome = best_first_search(space, Budget(), weight=1.0, use_heuristic=False)
    padded = np.full((problem.grid.height + 2, problem.grid.width + 2), np.inf)
    padded[1:-1, 1:-1] = dist
    closed = outcome.pos == CLOSED
    assert np.allclose(outcome.g[closed], padded.ravel()[closed], rtol=0, atol=1e-9)
    assert int(outcome.reached.sum()) == outcome.touched
    assert np.isinf(outcome.g[~outcome.reached]).all()
    assert outcome.cost(space.goal) == pytest.approx(float(dist[problem.goal[1], problem.goal[0]]))

"""JPS: optimal against an independent Dijkstra, legal cell-by-cell paths, right statuses."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.typing import NDArray
from testkit.movingai import movingai_maps

from gridpilot.benchmarks.oracle import distances as oracle_costs
from gridpilot.plugins.builtin.jps import JPSPlanner
from gridpilot.plugins.contract import Budget, Family, PlanResult, Problem, Status
from gridpilot.plugins.errors import BlockedEndpointError, UnsupportedMovementError
from gridpilot.plugins.formats import read_movingai_map, read_scenarios, spread_over_buckets
from gridpilot.plugins.grid import Grid, Heuristic, Movement
from gridpilot.plugins.harness import measure, validate_path
from gridpilot.plugins.registry import load_registry

UNLIMITED = Budget()


@pytest.fixture(scope="module")
def planner() -> JPSPlanner:
    return JPSPlanner()


def run(planner: JPSPlanner, problem: Problem, budget: Budget = UNLIMITED) -> PlanResult:
    return planner.plan(problem, planner.Params(), budget)


def _blocked(shape: tuple[int, int], density: float) -> st.SearchStrategy[NDArray[np.bool_]]:
    return arrays(np.float64, shape, elements=st.floats(0, 1)).map(lambda a: a < density)


@st.composite
def grids(draw: st.DrawFn) -> tuple[Any, ...]:
    """A random grid and a start cell (endpoints may be blocked)."""
    width = draw(st.integers(1, 24))
    height = draw(st.integers(1, 24))
    blocked = draw(_blocked((height, width), draw(st.floats(0.0, 0.5))))
    cells = tuple(draw(st.integers(0, m - 1)) for m in (width, height) * 1)
    return (blocked, *cells)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=grids(), heuristic=st.sampled_from(list(Heuristic)))
def test_cost_equals_dijkstra_to_every_cell(
    planner: JPSPlanner, case: tuple[NDArray[np.bool_], int, int], heuristic: Heuristic
) -> None:
    # One oracle run gives the optimum to every goal, so every free cell is a goal here.
    blocked, sx, sy = case
    blocked = blocked.copy()
    blocked[sy, sx] = False
    grid = Grid(blocked)
    costs = oracle_costs(blocked, (sx, sy))
    for gy, gx in np.argwhere(~blocked):
        problem = Problem(grid, (sx, sy), (int(gx), int(gy)), heuristic=heuristic)
        result = run(planner, problem)
        optimum = float(costs[gy, gx])
        if math.isinf(optimum):
            assert result.status is Status.NO_PATH
            assert len(result.path) == 0
            continue
        assert result.status is Status.FOUND
        cost = validate_path(problem, result, planner="jps")  # legal, cell by cell
        assert math.isclose(cost, optimum, rel_tol=1e-9, abs_tol=1e-9), (
            problem.goal,
            cost,
            optimum,
        )


def test_open_grid_diagonal_is_one_jump(planner: JPSPlanner) -> None:
    problem = Problem(Grid.empty(64, 64), (0, 0), (63, 63))
    result = run(planner, problem)
    assert result.status is Status.FOUND
    assert len(result.path) == 64  # interpolated: every cell of the diagonal
    assert math.isclose(validate_path(problem, result), 63 * math.sqrt(2.0))
    assert result.expansions == 1  # the start alone: its diagonal jump lands on the goal


def test_no_corner_cutting_around_a_pillar(planner: JPSPlanner) -> None:
    blocked = np.zeros((3, 3), dtype=np.bool_)
    blocked[1, 1] = True
    problem = Problem(Grid(blocked), (0, 0), (2, 2))
    result = run(planner, problem)
    assert math.isclose(validate_path(problem, result), 4.0)


def test_squeezing_between_diagonal_blocks_is_illegal(planner: JPSPlanner) -> None:
    blocked = np.array([[False, True], [True, False]])
    problem = Problem(Grid(blocked), (0, 0), (1, 1))
    result = run(planner, problem)
    assert result.status is Status.NO_PATH
    validate_path(problem, result)


def test_unreachable_goal_is_no_path(planner: JPSPlanner) -> None:
    blocked = np.zeros((40, 40), dtype=np.bool_)
    blocked[20, :] = True
    problem = Problem(Grid(blocked), (3, 3), (30, 35))
    result = run(planner, problem)
    assert result.status is Status.NO_PATH
    assert len(result.path) == 0
    validate_path(problem, result)  # the harness's flood fill confirms the claim


def test_start_equals_goal(planner: JPSPlanner) -> None:
    result = run(planner, Problem(Grid.empty(4, 4), (1, 2), (1, 2)))
    assert result.status is Status.FOUND
    assert result.path.tolist() == [[1, 2]]


@pytest.mark.parametrize(
    "movement", [Movement.FOUR, Movement.OCTILE_CORNER_CUTTING], ids=lambda m: str(m)
)
def test_other_movement_models_are_refused(planner: JPSPlanner, movement: Movement) -> None:
    assert movement not in JPSPlanner.capabilities.movements
    problem = Problem(Grid.empty(5, 5), (0, 0), (4, 4), movement=movement)
    with pytest.raises(UnsupportedMovementError, match="8-connected"):
        run(planner, problem)


def test_blocked_start_is_a_typed_error(planner: JPSPlanner) -> None:
    blocked = np.zeros((4, 4), dtype=np.bool_)
    blocked[0, 0] = True
    with pytest.raises(BlockedEndpointError):
        run(planner, Problem(Grid(blocked), (0, 0), (3, 3)))


def test_expansion_budget(planner: JPSPlanner) -> None:
    rng = np.random.default_rng(7)
    blocked = rng.random((80, 80)) < 0.3
    blocked[0, 0] = blocked[79, 79] = False
    problem = Problem(Grid(blocked), (0, 0), (79, 79))
    result = run(planner, problem, Budget(max_expansions=1))
    assert result.status is Status.BUDGET_EXHAUSTED
    assert len(result.path) == 0 and result.expansions == 1


def test_registered_and_measurable(planner: JPSPlanner) -> None:
    assert load_registry().get("jps").family is Family.OPTIMAL
    rng = np.random.default_rng(3)
    blocked = rng.random((50, 50)) < 0.2
    blocked[0, 0] = blocked[49, 49] = False
    optimum = float(oracle_costs(blocked, (0, 0))[49, 49])
    problem = Problem(Grid(blocked), (0, 0), (49, 49))
    m = measure(planner, problem, repeats=2, optimal_cost=optimum).metrics
    if math.isinf(optimum):
        assert m.status is Status.NO_PATH
    else:
        assert m.suboptimality is not None and math.isclose(m.suboptimality, 1.0)
    assert m.memory_kb is not None and m.memory_kb > 0


@pytest.mark.movingai
@pytest.mark.parametrize("map_path", movingai_maps(), ids=lambda p: Path(p).stem)
def test_movingai_subset_optimal(movingai: Path, planner: JPSPlanner, map_path: Path) -> None:
    grid = read_movingai_map(map_path)
    rows = [
        s
        for s in read_scenarios(map_path.with_name(map_path.name + ".scen"), grid)
        if grid.is_free(s.start) and grid.is_free(s.goal)
    ]
    for scenario in spread_over_buckets(rows, 25):
        problem = Problem(grid, scenario.start, scenario.goal)
        result = run(planner, problem)
        assert result.status is Status.FOUND, scenario
        cost = validate_path(problem, result, planner="jps")
        assert scenario.agrees(cost), (scenario, cost)

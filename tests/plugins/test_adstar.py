"""AD*: every solution within its epsilon and the last one optimal, against the scipy
oracle, for one-shot plans, MovingAI scenarios and sessions with changes and moves."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from testkit.movingai import movingai_maps

from gridpilot.benchmarks import oracle
from gridpilot.plugins.builtin.adstar import ADStarPlanner
from gridpilot.plugins.contract import Budget, CellChange, Problem, Status
from gridpilot.plugins.formats import read_movingai_map, read_scenarios, spread_over_buckets
from gridpilot.plugins.grid import Grid, Movement
from gridpilot.plugins.harness import path_cost

PLANNER = ADStarPlanner()
PARAMS = PLANNER.Params()
SLACK = 1e-6


def check(result, problem: Problem, opt: float, slack: float = SLACK) -> None:  # type: ignore[no-untyped-def]
    if not math.isfinite(opt):
        assert result.status is Status.NO_PATH
        return
    assert result.status is Status.FOUND
    assert result.solutions, "every solution is reported"
    for s in result.solutions:
        assert s.cost <= s.epsilon * opt + slack, (s, opt)
    eps = [s.epsilon for s in result.solutions]
    assert eps == sorted(eps, reverse=True) and eps[-1] == 1.0
    assert math.isclose(path_cost(problem, result.path), opt, rel_tol=1e-9, abs_tol=slack)
    assert result.extras["bound"] == 1.0


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 100_000), movement=st.sampled_from(list(Movement)),
       density=st.floats(0.0, 0.4))  # fmt: skip
def test_session_with_changes_and_moves(seed: int, movement: Movement, density: float) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 30))
    blocked = rng.random((n, n)) < density
    start, goal = (0, 0), (n - 1, n - 1)
    blocked[0, 0] = blocked[-1, -1] = False
    session = PLANNER.open_session(Problem(Grid(blocked), start, goal, movement), PARAMS)
    result = session.replan()
    check(result, session.problem, oracle.cost(blocked, start, goal, movement))
    for _ in range(6):
        new_start = None
        if result.status is Status.FOUND and len(result.path) > 2:
            new_start = (int(result.path[1][0]), int(result.path[1][1]))
            start = new_start
        changes = []
        for _ in range(int(rng.integers(1, 4))):
            cell = (int(rng.integers(n)), int(rng.integers(n)))
            if cell in (start, goal) or any(c.cell == cell for c in changes):
                continue
            changes.append(CellChange(cell, not blocked[cell[1], cell[0]]))
            blocked[cell[1], cell[0]] = not blocked[cell[1], cell[0]]
        result = session.replan(changes, new_start)
        assert result.replans >= 1
        check(result, session.problem, oracle.cost(blocked, start, goal, movement))


@pytest.mark.parametrize("path", movingai_maps()[:6], ids=lambda p: p.stem)
def test_movingai_scenarios(movingai: Path, path: Path) -> None:
    grid = read_movingai_map(path)
    for scenario in spread_over_buckets(
        read_scenarios(path.with_name(path.name + ".scen"), grid), 4
    ):
        problem = Problem(grid, scenario.start, scenario.goal)
        result = PLANNER.plan(problem, PARAMS, Budget())
        assert scenario.agrees(path_cost(problem, result.path))
        check(result, problem, scenario.optimal_length, slack=0.01)  # lengths are rounded


def test_first_solution_is_inflated_and_cheaper_in_expansions() -> None:
    blocked = np.random.default_rng(3).random((120, 120)) < 0.2
    blocked[0, 0] = blocked[-1, -1] = False
    assert math.isfinite(oracle.cost(blocked, (0, 0), (119, 119)))
    problem = Problem(Grid(blocked), (0, 0), (119, 119))
    result = PLANNER.plan(problem, PARAMS, Budget())
    first, last = result.solutions[0], result.solutions[-1]
    assert first.epsilon == 2.5 and last.epsilon == 1.0
    assert first.expansions < last.expansions


def test_budget_keeps_the_best_solution_so_far() -> None:
    blocked = np.zeros((200, 200), dtype=bool)
    blocked[20:180, 100] = True
    problem = Problem(Grid(blocked), (0, 100), (199, 100))
    full = PLANNER.plan(problem, PARAMS, Budget())
    first = full.solutions[0].expansions
    cut = PLANNER.plan(problem, PARAMS, Budget(max_expansions=first + 1))
    assert cut.status is Status.FOUND and cut.solutions[-1].epsilon > 1.0
    assert cut.extras["bound"] == cut.solutions[-1].epsilon

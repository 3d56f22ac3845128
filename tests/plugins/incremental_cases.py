"""The test cases both incremental planners must pass, written once.

``tests/plugins/test_dstar_lite.py`` and ``test_lpastar.py`` bind them to their
planner with :func:`make_tests`.
"""

from __future__ import annotations

import math
import os
import time
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from incremental_support import (
    assert_matches_oracle,
    movingai_map_paths,
    oracle_cost,
    problems,
    run_session_case,
    scenario_disagreements,
    session_cases,
)

from gridpilot.plugins.contract import Budget, CellChange, Family, Planner, Problem, Status
from gridpilot.plugins.errors import (
    BlockedEndpointError,
    EndpointChangeError,
    OutOfBoundsError,
    UnsupportedChangeError,
)
from gridpilot.plugins.grid import Grid, Heuristic, Movement
from gridpilot.plugins.harness import validate_path
from gridpilot.plugins.kernels.slicing import SLICE_EXPANSIONS
from gridpilot.plugins.registry import load_registry

__all__ = ["make_tests"]

HYPOTHESIS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
#: Scenarios per map, spread over the buckets. The default keeps the test run short;
#: ``GRIDPILOT_SCEN_PER_MAP=250`` runs the full check (every map, 250 rows or all).
SCENARIOS_PER_MAP = int(os.environ.get("GRIDPILOT_SCEN_PER_MAP", "6"))


def _walled_goal(size: int = 128) -> Problem:
    """Random obstacles, the goal inside a closed ring of blocked cells."""
    blocked = np.random.default_rng(7).random((size, size)) < 0.2
    gx, gy = size - 10, size - 10
    blocked[gy - 3 : gy + 4, gx - 3 : gx + 4] = True
    blocked[gy - 2 : gy + 3, gx - 2 : gx + 3] = False
    blocked[1, 1] = False
    return Problem(Grid(blocked), (1, 1), (gx, gy))


def make_tests(planner_cls: type[Planner], *, moves: bool) -> dict[str, Any]:
    """Test functions for ``planner_cls``; ``moves`` says whether its start may move."""
    planner = planner_cls()

    def test_registered_as_incremental() -> None:
        info = load_registry().planners[planner.name]
        assert isinstance(info.planner, planner_cls)
        assert planner.family is Family.INCREMENTAL
        assert info.describe()["capabilities"]["session"] != "none"

    @HYPOTHESIS
    @given(problems())
    def test_static_optimal_against_scipy(problem: Problem) -> None:
        result = planner.plan(problem, planner.Params(), Budget())
        assert result.replans == 0
        assert_matches_oracle(problem, result, planner.name)

    @pytest.mark.parametrize("movement", list(Movement), ids=str)
    def test_static_optimal_larger_grids(movement: Movement) -> None:
        rng = np.random.default_rng(11)
        for density in (0.1, 0.3):
            blocked = rng.random((60, 80)) < density
            blocked[0, 0] = blocked[59, 79] = False
            for heuristic in Heuristic:
                problem = Problem(Grid(blocked), (0, 0), (79, 59), movement, heuristic)
                result = planner.plan(problem, planner.Params(), Budget())
                assert_matches_oracle(problem, result, planner.name)

    def test_start_equals_goal() -> None:
        problem = Problem(Grid.empty(5, 5), (2, 2), (2, 2))
        result = planner.plan(problem, planner.Params(), Budget())
        assert result.status is Status.FOUND
        assert result.path.tolist() == [[2, 2]]

    @pytest.mark.movingai
    @pytest.mark.parametrize("map_path", movingai_map_paths(), ids=lambda p: p.rsplit("/", 1)[-1])
    def test_movingai_scenarios(movingai: Any, map_path: str) -> None:
        checked, failures, usable = scenario_disagreements(planner, map_path, SCENARIOS_PER_MAP)
        assert checked == min(SCENARIOS_PER_MAP, usable)
        assert failures == []

    @HYPOTHESIS
    @given(session_cases())
    def test_session_replans_equal_fresh_dijkstra(case: Any) -> None:
        problem, ops = case
        run_session_case(planner, problem, ops, moves=moves)

    @pytest.mark.parametrize("movement", list(Movement), ids=str)
    def test_long_session_on_a_larger_grid(movement: Movement) -> None:
        # An agent walks its path and senses changes around it and at random; 25 replans.
        rng = np.random.default_rng(17)
        blocked = rng.random((48, 64)) < 0.25
        blocked[0, 0] = blocked[47, 63] = False
        problem = Problem(Grid(blocked), (0, 0), (63, 47), movement)
        session = planner.open_session(problem, planner.Params())
        result = session.replan()
        for _ in range(25):
            now = session.problem
            start = now.start
            if moves and result.status is Status.FOUND and len(result.path) > 3:
                start = (int(result.path[3][0]), int(result.path[3][1]))
            near = (
                start
                if result.status is not Status.FOUND
                else tuple(int(v) for v in result.path[len(result.path) // 2])
            )
            changes = []
            for _ in range(4):
                c = (
                    int(np.clip(near[0] + rng.integers(-3, 4), 0, 63)),
                    int(np.clip(near[1] + rng.integers(-3, 4), 0, 47)),
                )
                if c not in (start, now.goal):
                    changes.append(CellChange(c, not bool(now.grid.blocked[c[1], c[0]])))
            result = session.replan(list(dict.fromkeys(changes)), start=start if moves else None)
            assert_matches_oracle(session.problem, result, planner.name)

    @pytest.mark.parametrize("movement", list(Movement), ids=str)
    def test_side_cell_toggles_the_diagonal(movement: Movement) -> None:
        # (1, 0) is on no path from (0, 0) to (1, 1), but it is a side cell of the diagonal.
        session = planner.open_session(Problem(Grid.empty(2, 2), (0, 0), (1, 1), movement), None)
        straight = 2.0
        diagonal = straight if movement is Movement.FOUR else math.sqrt(2.0)
        blocked_cost = diagonal if movement is Movement.OCTILE_CORNER_CUTTING else straight
        expected = [diagonal, blocked_cost, diagonal]
        steps: list[list[CellChange]] = [
            [],
            [CellChange((1, 0), True)],
            [CellChange((1, 0), False)],
        ]
        for changes, cost in zip(steps, expected, strict=True):
            result = session.replan(changes)
            assert math.isclose(validate_path(session.problem, result), cost)

    def test_unreachable_goal_no_path_then_found_again() -> None:
        problem = _walled_goal()
        session = planner.open_session(problem, planner.Params())
        t0 = time.perf_counter()
        result = session.replan()
        assert result.status is Status.NO_PATH
        free_cells = int((~problem.grid.blocked).sum())
        assert result.expansions <= 2 * free_cells
        assert time.perf_counter() - t0 < 10.0
        gx, gy = problem.goal
        result = session.replan([CellChange((gx, gy - 3), False)])
        assert_matches_oracle(session.problem, result, planner.name)
        assert result.status is Status.FOUND
        result = session.replan([CellChange((gx, gy - 3), True)])
        assert result.status is Status.NO_PATH
        validate_path(session.problem, result)

    def test_change_walls_off_goal_then_frees_it() -> None:
        problem = Problem(Grid.empty(30, 30), (0, 0), (20, 20))
        session = planner.open_session(problem, planner.Params())
        assert session.replan().status is Status.FOUND
        ring = [(x, y) for x in range(19, 22) for y in range(19, 22) if (x, y) != (20, 20)]
        result = session.replan([CellChange(c, True) for c in ring])
        assert result.status is Status.NO_PATH
        # a freed corner cell opens nothing: its diagonal into the goal squeezes past walls
        result = session.replan([CellChange((21, 21), False)])
        assert result.status is Status.NO_PATH
        result = session.replan([CellChange((20, 21), False)])
        assert_matches_oracle(session.problem, result, planner.name)
        assert result.status is Status.FOUND

    def test_expansion_budget_honoured_and_resumed() -> None:
        blocked = np.random.default_rng(3).random((128, 128)) < 0.2
        blocked[0, 0] = blocked[127, 127] = False
        problem = Problem(Grid(blocked), (0, 0), (127, 127))
        fresh = planner.plan(problem, planner.Params(), Budget())
        session = planner.open_session(problem, planner.Params())
        first = session.replan(budget=Budget(max_expansions=50))
        assert first.status is Status.BUDGET_EXHAUSTED
        assert first.expansions == 50
        assert len(first.path) == 0
        rest = session.replan()
        assert_matches_oracle(problem, rest, planner.name)
        # the second call resumed: together they did the work of one search
        assert first.expansions + rest.expansions == fresh.expansions

    def test_time_budget_and_cancellation() -> None:
        blocked = np.random.default_rng(5).random((400, 400)) < 0.1
        blocked[0, 0] = blocked[399, 399] = False
        problem = Problem(Grid(blocked), (0, 0), (399, 399))
        planner.plan(Problem(Grid.empty(4, 4), (0, 0), (3, 3)), None, Budget())  # compile
        t0 = time.perf_counter()
        result = planner.plan(problem, planner.Params(), Budget(time_limit_ms=1e-3))
        assert result.status is Status.BUDGET_EXHAUSTED
        assert result.expansions <= SLICE_EXPANSIONS
        assert time.perf_counter() - t0 < 5.0
        result = planner.plan(problem, planner.Params(), Budget(cancelled=lambda: True))
        assert result.status is Status.BUDGET_EXHAUSTED
        assert result.expansions <= SLICE_EXPANSIONS

    def test_change_on_start_or_goal_rejected_atomically() -> None:
        problem = Problem(Grid.empty(6, 6), (0, 0), (5, 5))
        session = planner.open_session(problem, planner.Params())
        session.replan()
        for cell, which in (((0, 0), "start"), ((5, 5), "goal")):
            with pytest.raises(EndpointChangeError) as info:
                session.replan([CellChange((2, 2), True), CellChange(cell, True)])
            assert info.value.which == which
        with pytest.raises(OutOfBoundsError):
            session.replan([CellChange((6, 0), True)])
        assert not session.problem.grid.blocked.any()  # nothing was applied
        result = session.replan()
        assert math.isclose(validate_path(session.problem, result), 5 * math.sqrt(2.0))

    if moves:

        def test_start_moves() -> None:
            problem = Problem(Grid.empty(8, 8), (0, 0), (7, 7))
            session = planner.open_session(problem, planner.Params())
            session.replan()
            result = session.replan(start=(7, 0))
            assert math.isclose(validate_path(session.problem, result), 7.0)
            with pytest.raises(EndpointChangeError):
                session.replan([CellChange((6, 0), True)], start=(6, 0))
            with pytest.raises(OutOfBoundsError):
                session.replan(start=(8, 0))
            session.replan([CellChange((3, 3), True)])
            with pytest.raises(BlockedEndpointError):
                session.replan(start=(3, 3))
            result = session.replan(start=(7, 7))
            assert result.path.tolist() == [[7, 7]]

        tests = locals()
    else:

        def test_start_move_is_rejected() -> None:
            problem = Problem(Grid.empty(8, 8), (0, 0), (7, 7))
            session = planner.open_session(problem, planner.Params())
            session.replan()
            with pytest.raises(UnsupportedChangeError):
                session.replan(start=(1, 1))
            result = session.replan(start=(0, 0))  # the same start is fine
            assert math.isclose(validate_path(session.problem, result), 7 * math.sqrt(2.0))

        tests = locals()
    return {k: v for k, v in tests.items() if k.startswith("test_")}


def oracle(problem: Problem) -> float:
    return oracle_cost(problem.grid.blocked, problem.start, problem.goal, problem.movement)

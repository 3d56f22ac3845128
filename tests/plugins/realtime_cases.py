"""Checks shared by the LRTA* and RTAA* tests: subclass ``realtime_checks(...)``.

The oracle is independent of the planners' machinery: true distances to the goal
come from scipy's csgraph Dijkstra over a graph built here straight from the
blocked array and the movement model's rules.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray
from scipy.sparse.csgraph import connected_components

from gridpilot.benchmarks.oracle import distances, move_graph
from gridpilot.plugins.contract import Budget, Family, Planner, PlanResult, Problem, Status
from gridpilot.plugins.errors import BadParametersError
from gridpilot.plugins.formats import read_movingai_map, read_scenarios, spread_over_buckets
from gridpilot.plugins.grid import Grid, Heuristic, Movement
from gridpilot.plugins.harness import validate_path
from gridpilot.plugins.kernels.flood import reachable
from gridpilot.plugins.kernels.realtime import IterationView, effective_h, realtime_search
from gridpilot.plugins.kernels.space import SearchSpace
from gridpilot.plugins.registry import load_registry

__all__ = ["realtime_checks", "true_distances"]

PROPERTY_SETTINGS = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much]
)
TOL = 1e-9


def true_distances(problem: Problem) -> NDArray[np.float64]:
    """Exact distance from every cell to the goal, ``(height, width)``, inf if none."""
    return distances(problem.grid.blocked, problem.goal, problem.movement, to_cell=True)


def component_sizes(problem: Problem) -> tuple[int, int]:
    """Cells in the start's and in the goal's component."""
    grid = problem.grid
    _, labels = connected_components(move_graph(grid.blocked, problem.movement), directed=False)
    labels = labels.reshape(grid.height, grid.width)
    free = ~grid.blocked
    ls = labels[problem.start[1], problem.start[0]]
    lg = labels[problem.goal[1], problem.goal[0]]
    return int(np.sum((labels == ls) & free)), int(np.sum((labels == lg) & free))


@st.composite
def random_problems(draw: st.DrawFn, *, solvable: bool | None) -> Problem:
    """Small random grids under every movement model and heuristic."""
    width = draw(st.integers(1, 14))
    height = draw(st.integers(1, 14))
    density = draw(st.sampled_from([0.0, 0.1, 0.2, 0.3, 0.4]))
    seed = draw(st.integers(0, 2**32 - 1))
    blocked = np.random.default_rng(seed).random((height, width)) < density
    free = np.argwhere(~blocked)
    assume(len(free) >= 1)
    sy, sx = free[draw(st.integers(0, len(free) - 1))]
    gy, gx = free[draw(st.integers(0, len(free) - 1))]
    problem = Problem(
        Grid(blocked),
        (int(sx), int(sy)),
        (int(gx), int(gy)),
        movement=draw(st.sampled_from(list(Movement))),
        heuristic=draw(st.sampled_from(list(Heuristic))),
    )
    if solvable is not None:
        assume(reachable(problem) == solvable)
    return problem


@st.composite
def walled_off_problems(draw: st.DrawFn) -> Problem:
    """A random grid cut in two by a fully blocked column; start left, goal right."""
    width = draw(st.integers(3, 30))
    height = draw(st.integers(1, 30))
    density = draw(st.sampled_from([0.0, 0.1, 0.25]))
    seed = draw(st.integers(0, 2**32 - 1))
    blocked = np.random.default_rng(seed).random((height, width)) < density
    wall = draw(st.integers(1, width - 2))
    blocked[:, wall] = True
    left = np.argwhere(~blocked[:, :wall])
    right = np.argwhere(~blocked[:, wall + 1 :])
    assume(len(left) and len(right))
    sy, sx = left[draw(st.integers(0, len(left) - 1))]
    gy, gx = right[draw(st.integers(0, len(right) - 1))]
    return Problem(
        Grid(blocked),
        (int(sx), int(sy)),
        (int(gx) + wall + 1, int(gy)),
        movement=draw(st.sampled_from(list(Movement))),
        heuristic=draw(st.sampled_from(list(Heuristic))),
    )


lookaheads = st.integers(1, 40) | st.just(250)


def corridor(length: int) -> Problem:
    """A one-cell-high corridor: the goal is ``length - 1`` moves away."""
    return Problem(Grid.empty(length, 1), (0, 0), (length - 1, 0))


def realtime_checks(planner: type[Planner], learning_rule: int) -> type:
    """A test base class for ``planner`` (whose kernel rule is ``learning_rule``).

    Each call builds fresh test functions, so hypothesis sees one executor per
    planner and keeps their example databases apart.
    """

    class RealTimeChecks:
        """The real-time family's guarantees for one planner."""

        planner_cls: ClassVar[type[Planner]] = planner
        rule: ClassVar[int] = learning_rule

        def run(
            self, problem: Problem, lookahead: int = 250, budget: Budget | None = None
        ) -> PlanResult:
            planner = self.planner_cls()
            params = planner.parse_params({"lookahead": lookahead})
            return planner.plan(problem, params, budget or Budget())

        # -- solvable grids ---------------------------------------------------------

        @PROPERTY_SETTINGS
        @given(problem=random_problems(solvable=True), lookahead=lookaheads)
        def test_reaches_goal_legally_with_admissible_nondecreasing_h(
            self, problem: Problem, lookahead: int
        ) -> None:
            space = SearchSpace.from_problem(problem)
            free = ~problem.grid.blocked
            dist = true_distances(problem)
            finite = free & np.isfinite(dist)
            previous = effective_h(space, np.zeros(space.size))
            views: list[IterationView] = []
            last_agent = problem.start

            def watch(view: IterationView) -> None:
                nonlocal previous, last_agent
                views.append(view)
                assert 1 <= view.expansions <= lookahead
                # Every iteration moves the agent: the chosen state was open, not expanded.
                assert view.agent != last_agent
                last_agent = view.agent
                current = effective_h(space, view.learned_h)
                assert np.all(current[finite] <= dist[finite] + TOL), "learned h overestimates"
                assert np.all(current[free] >= previous[free] - TOL), "learned h decreased"
                previous = current

            result = realtime_search(space, rule=self.rule, lookahead=lookahead, budget=Budget(),
                                     on_iteration=watch)  # fmt: skip
            assert result.status is Status.FOUND
            cost = validate_path(problem, result, planner=self.planner_cls.name)
            opt = float(dist[problem.start[1], problem.start[0]])
            assert cost >= opt - TOL
            assert result.lookahead_iterations == len(views)
            assert result.extras["max_iteration_expansions"] <= lookahead
            assert result.extras["trajectory_moves"] == len(result.path) - 1
            assert result.expansions == sum(v.expansions for v in views)
            if problem.start == problem.goal:
                assert len(result.path) == 1 and result.lookahead_iterations == 0
            # The planner is a thin shell over the same kernel: same trajectory.
            planned = self.run(problem, lookahead)
            assert planned.status is Status.FOUND
            np.testing.assert_array_equal(planned.path, result.path)

        @PROPERTY_SETTINGS
        @given(problem=random_problems(solvable=True))
        def test_lookahead_covering_the_grid_is_optimal_in_one_iteration(
            self, problem: Problem
        ) -> None:
            assume(problem.start != problem.goal)
            result = self.run(problem, lookahead=problem.grid.cells)
            assert result.status is Status.FOUND
            assert result.lookahead_iterations == 1
            opt = float(true_distances(problem)[problem.start[1], problem.start[0]])
            assert math.isclose(validate_path(problem, result), opt, rel_tol=1e-9)

        @pytest.mark.parametrize("movement", list(Movement), ids=str)
        def test_perfect_heuristic_walks_an_optimal_path(self, movement: Movement) -> None:
            # On an empty grid the octile heuristic is exact for 8-connected moves
            # (and Manhattan-bounded otherwise): the trajectory cost must equal the optimum.
            problem = Problem(Grid.empty(60, 40), (2, 3), (55, 37), movement=movement)
            result = self.run(problem, lookahead=5)
            opt = float(true_distances(problem)[3, 2])
            assert result.status is Status.FOUND
            assert result.lookahead_iterations > 1
            cost = validate_path(problem, result)
            if movement is Movement.FOUR:
                assert cost >= opt - TOL
            else:
                assert math.isclose(cost, opt, rel_tol=1e-9)

        def test_never_cuts_corners(self) -> None:
            # The only way down is around the blocks; a diagonal between two of them
            # would be a corner cut under the default movement model.
            rows = [
                "....#....",
                "....#....",
                "..#.#.#..",
                "...#.#...",
                ".........",
            ]
            blocked = np.array([[c == "#" for c in row] for row in rows])
            problem = Problem(Grid(blocked), (0, 0), (8, 0))
            for lookahead in (1, 2, 3, 250):
                result = self.run(problem, lookahead=lookahead)
                assert result.status is Status.FOUND
                validate_path(problem, result)

        # -- unreachable goals --------------------------------------------------------

        @PROPERTY_SETTINGS
        @given(problem=random_problems(solvable=False), lookahead=lookaheads)
        def test_unreachable_goal_is_no_path(self, problem: Problem, lookahead: int) -> None:
            self._check_no_path(problem, lookahead)

        @PROPERTY_SETTINGS
        @given(problem=walled_off_problems(), lookahead=lookaheads)
        def test_walled_off_goal_is_no_path(self, problem: Problem, lookahead: int) -> None:
            self._check_no_path(problem, lookahead)

        def _check_no_path(self, problem: Problem, lookahead: int) -> None:
            result = self.run(problem, lookahead)
            assert result.status is Status.NO_PATH
            assert len(result.path) == 0
            validate_path(problem, result)  # re-checks the claim by flood fill
            # Bounded: the floods decide within (smaller component) pops, at least one
            # pop per side per iteration, so no more iterations than that.
            from_start, from_goal = component_sizes(problem)
            assert result.lookahead_iterations <= min(from_start, from_goal) + 1

        def test_large_split_map_is_no_path_quickly(self) -> None:
            blocked = np.zeros((300, 300), dtype=np.bool_)
            blocked[:, 150] = True
            problem = Problem(Grid(blocked), (10, 150), (290, 150))
            self.run(problem)  # warm-up (compilation)
            t0 = time.perf_counter()
            result = self.run(problem)
            elapsed = time.perf_counter() - t0
            assert result.status is Status.NO_PATH
            assert elapsed < 20.0  # generous: the point is that it returns at all

        def test_start_in_small_pocket_is_no_path_in_one_iteration(self) -> None:
            blocked = np.zeros((50, 50), dtype=np.bool_)
            blocked[0:4, 3] = True
            blocked[3, 0:4] = True
            problem = Problem(Grid(blocked), (0, 0), (40, 40))
            result = self.run(problem)
            assert result.status is Status.NO_PATH
            assert result.lookahead_iterations == 1

        # -- budgets -------------------------------------------------------------------

        def test_expansion_budget_returns_partial_trajectory(self) -> None:
            problem = corridor(200)
            result = self.run(problem, lookahead=3, budget=Budget(max_expansions=20))
            assert result.status is Status.BUDGET_EXHAUSTED
            assert result.expansions <= 20
            assert len(result.path) > 1
            validate_path(problem, result)  # partial: starts at the start, legal moves
            assert tuple(result.path[0]) == problem.start

        def test_time_budget_returns_partial_trajectory(self) -> None:
            problem = corridor(500)
            result = self.run(problem, lookahead=2, budget=Budget(time_limit_ms=0.0))
            assert result.status is Status.BUDGET_EXHAUSTED
            assert result.lookahead_iterations == 1
            validate_path(problem, result)

        def test_cancellation_stops_between_iterations(self) -> None:
            calls = 0

            def cancelled() -> bool:
                nonlocal calls
                calls += 1
                return calls >= 3

            result = self.run(corridor(500), lookahead=2, budget=Budget(cancelled=cancelled))
            assert result.status is Status.BUDGET_EXHAUSTED
            assert result.lookahead_iterations == 3

        def test_budget_ends_a_hopeless_search(self) -> None:
            blocked = np.zeros((200, 200), dtype=np.bool_)
            blocked[:, 100] = True
            problem = Problem(Grid(blocked), (5, 5), (190, 190))
            result = self.run(problem, lookahead=10, budget=Budget(max_expansions=500))
            assert result.status is Status.BUDGET_EXHAUSTED
            assert result.expansions <= 500

        # -- parameters and metadata -----------------------------------------------------

        def test_params(self) -> None:
            planner = self.planner_cls()
            assert planner.parse_params({}).lookahead == 250
            for bad in ({"lookahead": 0}, {"lookahead": -3}, {"lookahead": "many"}, {"depth": 3}):
                with pytest.raises(BadParametersError):
                    planner.parse_params(bad)

        def test_registered_under_its_name(self) -> None:
            planner = load_registry(strict=True).get(self.planner_cls.name)
            assert type(planner) is self.planner_cls
            assert planner.family is Family.REAL_TIME

        def test_start_is_goal(self) -> None:
            problem = Problem(Grid.empty(5, 5), (2, 2), (2, 2))
            result = self.run(problem)
            assert result.status is Status.FOUND
            np.testing.assert_array_equal(result.path, [[2, 2]])

        # -- MovingAI maps ------------------------------------------------------------------

        def check_movingai_map(self, map_path: Path, count: int = 4) -> None:
            grid = read_movingai_map(map_path)
            scenarios = [
                s
                for s in read_scenarios(map_path.with_name(map_path.name + ".scen"), grid)
                if grid.is_free(s.start) and grid.is_free(s.goal) and 20 <= s.optimal_length <= 250
            ]
            for scenario in spread_over_buckets(scenarios, count):
                problem = Problem(grid, scenario.start, scenario.goal)
                result = self.run(problem)
                assert result.status is Status.FOUND, scenario
                cost = validate_path(problem, result, planner=self.planner_cls.name)
                tol = 0.005 if scenario.version == "1.0" else 1e-4 * scenario.optimal_length
                assert cost >= scenario.optimal_length - tol, scenario
                assert result.extras["max_iteration_expansions"] <= 250

    return RealTimeChecks

"""The shared real-time kernel: how its two learning rules relate to each other."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from realtime_cases import PROPERTY_SETTINGS, random_problems, true_distances

from gridpilot.plugins.contract import Budget, Problem, Status
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.harness import validate_path
from gridpilot.plugins.kernels.realtime import (
    LEARN_DIJKSTRA,
    LEARN_RTAA,
    IterationView,
    effective_h,
    realtime_search,
)
from gridpilot.plugins.kernels.space import SearchSpace


def first_iteration_h(problem: Problem, rule: int, lookahead: int) -> np.ndarray:
    space = SearchSpace.from_problem(problem)
    seen: list[np.ndarray] = []

    def watch(view: IterationView) -> None:
        if not seen:
            seen.append(effective_h(space, view.learned_h))

    realtime_search(space, rule=rule, lookahead=lookahead, budget=Budget(), on_iteration=watch)
    return seen[0]


@PROPERTY_SETTINGS
@given(problem=random_problems(solvable=True))
def test_one_expansion_lookahead_is_classic_lrta_for_both_rules(problem: Problem) -> None:
    # With one expansion both updates reduce to h(s) := min over s' of c(s, s') + h(s').
    space = SearchSpace.from_problem(problem)
    a = realtime_search(space, rule=LEARN_DIJKSTRA, lookahead=1, budget=Budget())
    b = realtime_search(space, rule=LEARN_RTAA, lookahead=1, budget=Budget())
    assert a.status is b.status is Status.FOUND
    np.testing.assert_array_equal(a.path, b.path)


@PROPERTY_SETTINGS
@given(problem=random_problems(solvable=True))
def test_dijkstra_learning_dominates_rtaa_learning(problem: Problem) -> None:
    # Koenig and Likhachev (2006): from the same h and the same lookahead, LSS-LRTA*'s
    # update is at least as large as RTAA*'s everywhere (and both stay admissible).
    if problem.start == problem.goal:
        return
    free = ~problem.grid.blocked
    dist = true_distances(problem)
    for lookahead in (2, 7, 30):
        lss = first_iteration_h(problem, LEARN_DIJKSTRA, lookahead)
        rtaa = first_iteration_h(problem, LEARN_RTAA, lookahead)
        assert np.all(lss[free] >= rtaa[free] - 1e-9)
        finite = free & np.isfinite(dist)
        assert np.all(lss[finite] <= dist[finite] + 1e-9)


def test_dead_end_is_learned_and_left() -> None:
    # A pocket opening toward the goal: the heuristic pulls the agent in, learning
    # must raise h inside the pocket until the agent walks out around the wall.
    rows = [
        "..........",
        ".#######..",
        ".#.....#..",
        ".#.....#..",
        ".####.##..",
        "..........",
        "..........",
    ]
    blocked = np.array([[c == "#" for c in row] for row in rows])
    problem = Problem(Grid(blocked), (4, 3), (4, 0))
    for rule in (LEARN_DIJKSTRA, LEARN_RTAA):
        h = first_iteration_h(problem, rule, 3)
        assert h[3, 4] > 3.0  # the heuristic said 3; the way out is far longer
        result = realtime_search(
            SearchSpace.from_problem(problem), rule=rule, lookahead=3, budget=Budget()
        )
        assert result.status is Status.FOUND
        validate_path(problem, result)


def test_long_trajectory_grows_its_buffer() -> None:
    problem = Problem(Grid.empty(3000, 1), (0, 0), (2999, 0))
    result = realtime_search(
        SearchSpace.from_problem(problem), rule=LEARN_RTAA, lookahead=1, budget=Budget()
    )
    assert result.status is Status.FOUND
    assert len(result.path) == 3000
    assert validate_path(problem, result) == 2999.0

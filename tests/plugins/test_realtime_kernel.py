"""The shared real-time kernel: how its two learning rules relate to each other, and
the one-shot plan's reused working arrays (a plan after others on the thread is the
plan on new arrays)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from realtime_cases import (
    PROPERTY_SETTINGS,
    lookaheads,
    random_problems,
    true_distances,
    walled_off_problems,
)

from gridpilot.plugins.builtin.lrtastar import LRTAStarPlanner
from gridpilot.plugins.builtin.rtaastar import RTAAStarPlanner
from gridpilot.plugins.contract import Budget, Planner, PlanResult, Problem, Status
from gridpilot.plugins.grid import Grid, Movement
from gridpilot.plugins.harness import measure, validate_path
from gridpilot.plugins.kernels import realtime, workspace
from gridpilot.plugins.kernels.realtime import (
    LEARN_DIJKSTRA,
    LEARN_RTAA,
    IterationView,
    effective_h,
    realtime_search,
)
from gridpilot.plugins.kernels.space import SearchSpace

PLANNERS = [LRTAStarPlanner(), RTAAStarPlanner()]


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


# -- the one-shot plan's reused arrays ----------------------------------------------


def _plan(planner: Planner, problem: Problem, lookahead: int, budget: Budget) -> PlanResult:
    return planner.plan(problem, planner.parse_params({"lookahead": lookahead}), budget)


def _figures(result: PlanResult) -> dict[str, Any]:
    # Everything a plan reports but its wall times.
    extras = {k: v for k, v in result.extras.items() if k != "max_iteration_ms"}
    return {
        "status": result.status,
        "path": result.path.tolist(),
        "counters": (result.expansions, result.generated, result.touched, result.peak_open),
        "iterations": result.lookahead_iterations,
        "extras": extras,
    }


def _check_same_as_fresh(
    planner: Planner, problem: Problem, lookahead: int, budget: Budget
) -> PlanResult:
    # The plan on the thread's reused set, then the same plan on new arrays.
    reused = _plan(planner, problem, lookahead, budget)
    with workspace.fresh():
        new = _plan(planner, problem, lookahead, budget)
    assert _figures(reused) == _figures(new), problem
    return reused


def _assert_kept_set_clean() -> None:
    _, arrays, in_use = workspace._local.sets[realtime.KIND]
    assert not in_use
    for name in ("h", "state", "mark"):
        assert not getattr(arrays, name).any(), f"a plan left {name} behind"


#: Finite budgets, so a reset that loses a no-path proof (a stale flood mark) ends
#: as budget_exhausted rather than searching forever. A correct no-path run on these
#: grids takes at most a few 100_000 expansions (96_000 on 300 x 200).
ENOUGH = Budget(max_expansions=500_000)
budgets = st.sampled_from([500_000, 1, 7, 40, 300]).map(lambda m: Budget(max_expansions=m))


@PROPERTY_SETTINGS
@given(
    runs=st.lists(
        st.tuples(
            random_problems(solvable=None) | walled_off_problems(),
            lookaheads,
            budgets,
            st.sampled_from(PLANNERS),
        ),
        min_size=2,
        max_size=6,
    )
)
def test_a_plan_after_others_is_the_plan_on_new_arrays(
    runs: list[tuple[Problem, int, Budget, Planner]],
) -> None:
    # Grids of every size from 1x1 to 30x30 in turn, found, no-path (the floods) and
    # budget-exhausted runs, both rules sharing the thread's set.
    for problem, lookahead, budget, planner in runs:
        _check_same_as_fresh(planner, problem, lookahead, budget)
    _assert_kept_set_clean()


def _split(width: int, height: int, *, wall: bool) -> Problem:
    # Random obstacles; with ``wall`` a blocked column cuts the start from the goal.
    blocked = np.random.default_rng(width * height).random((height, width)) < 0.2
    blocked[:, width // 2] = wall
    blocked[height // 2, :] = False  # a free row: start and goal join unless walled
    blocked[height // 2, width // 2] = wall
    return Problem(Grid(blocked), (1, height // 2), (width - 2, height // 2))


@pytest.mark.parametrize("planner", PLANNERS, ids=lambda p: p.name)
def test_a_reachable_goal_after_an_unreachable_one_on_the_same_grid_size(
    planner: Planner,
) -> None:
    # The no-path run marks both floods' components and gives h to the whole start
    # side; a reset that missed marks would stop the next run's floods early (or
    # prove a false no-path), one that missed h cells would change its trajectory.
    cut = _split(90, 70, wall=True)
    joined = _split(90, 70, wall=False)
    assert _check_same_as_fresh(planner, cut, 250, ENOUGH).status is Status.NO_PATH
    found = _check_same_as_fresh(planner, joined, 20, ENOUGH)  # iterations: floods run
    assert found.status is Status.FOUND
    assert found.extras["flood_visits"] > 0
    _assert_kept_set_clean()


@pytest.mark.parametrize("planner", PLANNERS, ids=lambda p: p.name)
def test_a_smaller_map_after_a_bigger_one(planner: Planner) -> None:
    # The set keeps the bigger map's capacity; the smaller map uses its first cells
    # (the floods' queue ends at the smaller map's last cell).
    runs = [
        (_split(300, 200, wall=True), 250, ENOUGH),
        (_split(300, 200, wall=False), 30, Budget(max_expansions=100)),
        (_split(300, 200, wall=False), 250, ENOUGH),
        (_split(40, 25, wall=True), 250, ENOUGH),
        (_split(40, 25, wall=False), 250, ENOUGH),
        (_split(40, 25, wall=False), 5, Budget(max_expansions=20)),
    ]
    statuses = [_check_same_as_fresh(planner, *run).status for run in runs]
    assert statuses == [Status.NO_PATH, Status.BUDGET_EXHAUSTED, Status.FOUND,
                        Status.NO_PATH, Status.FOUND, Status.BUDGET_EXHAUSTED]  # fmt: skip
    _assert_kept_set_clean()


def test_the_plan_reads_the_shared_padded_grid_and_leaves_it() -> None:
    problem = Problem(
        Grid(np.random.default_rng(5).random((50, 60)) < 0.3), (0, 0), (59, 49),
        movement=Movement.FOUR,
    )  # fmt: skip
    free = SearchSpace.shared(problem).free
    before = free.copy()
    for planner in PLANNERS:
        _plan(planner, problem, 20, Budget())
    assert SearchSpace.shared(problem).free is free
    np.testing.assert_array_equal(free, before)


def test_the_memory_run_sees_the_per_cell_arrays() -> None:
    # After reused runs, the harness's memory run (inside workspace.fresh()) still
    # allocates every per-cell array anew: h, g (8 bytes), parent, pos, queue (4),
    # state, mark (1) -- 30 bytes a padded cell -- and the padded grid.
    problem = _split(200, 150, wall=False)
    planner = PLANNERS[1]
    _plan(planner, problem, 250, Budget())
    m = measure(planner, problem, memory=True, warmup=False)
    assert m.metrics.memory_kb is not None
    assert m.metrics.memory_kb * 1024 >= 31 * 202 * 152

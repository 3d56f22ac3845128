"""Focussed D* (``dstar``): static optimality, sessions, unreachable goals, budgets.

The oracle is scipy's Dijkstra on an explicit graph built here from the blocked
array, independently of the kernels' padded neighbour table.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray
from testkit.movingai import movingai_maps

from gridpilot.benchmarks.oracle import distances
from gridpilot.plugins.builtin.dstar import DStarPlanner
from gridpilot.plugins.contract import Budget, CellChange, Family, Problem, Status
from gridpilot.plugins.errors import (
    BlockedEndpointError,
    EndpointChangeError,
    EndpointError,
    OutOfBoundsError,
)
from gridpilot.plugins.formats import read_movingai_map, read_scenarios, spread_over_buckets
from gridpilot.plugins.grid import Cell, Grid, Heuristic, Movement
from gridpilot.plugins.harness import validate_path
from gridpilot.plugins.kernels.changes import affected_vertices, max_affected_vertices
from gridpilot.plugins.kernels.slicing import SLICE_EXPANSIONS
from gridpilot.plugins.kernels.space import SearchSpace
from gridpilot.plugins.registry import load_registry

PLANNER = DStarPlanner()
MOVEMENTS = list(Movement)
#: Scenarios per map in the test run; GRIDPILOT_SCEN_PER_MAP=200 runs the full check.
SCEN_PER_MAP = int(os.environ.get("GRIDPILOT_SCEN_PER_MAP", "4"))


# -- the oracle ------------------------------------------------------------------------


def check_against_oracle(problem: Problem, status: Status, path: NDArray[np.int64]) -> None:
    from gridpilot.plugins.contract import PlanResult

    truth = distances(problem.grid.blocked, problem.goal, problem.movement, to_cell=True)
    optimum = truth[problem.start[1], problem.start[0]]
    cost = validate_path(problem, PlanResult(status=status, path=path), planner="dstar")
    if math.isinf(optimum):
        assert status is Status.NO_PATH
    else:
        assert status is Status.FOUND
        assert cost == pytest.approx(optimum, abs=1e-9)


# -- strategies --------------------------------------------------------------------------


@st.composite
def problems(draw: st.DrawFn, max_side: int = 12) -> Problem:
    w = draw(st.integers(1, max_side))
    h = draw(st.integers(1, max_side))
    density = draw(st.sampled_from([0.0, 0.15, 0.3, 0.45]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    blocked = rng.random((h, w)) < density
    start = (draw(st.integers(0, w - 1)), draw(st.integers(0, h - 1)))
    goal = (draw(st.integers(0, w - 1)), draw(st.integers(0, h - 1)))
    blocked[start[1], start[0]] = False
    blocked[goal[1], goal[0]] = False
    movement = draw(st.sampled_from(MOVEMENTS))
    heuristic = draw(st.sampled_from(list(Heuristic)))
    return Problem(Grid(blocked), start, goal, movement, heuristic)


# -- contract and metadata ----------------------------------------------------------------


def test_registered_as_incremental_entry_point() -> None:
    registry = load_registry()
    planner = registry.get("dstar")
    assert isinstance(planner, DStarPlanner)
    assert planner.family is Family.INCREMENTAL
    info = next(i for i in registry if i.name == "dstar")
    assert info.describe()["capabilities"]["session"] != "none"


def test_start_equals_goal() -> None:
    problem = Problem(Grid.empty(3, 3), (1, 1), (1, 1))
    result = PLANNER.plan(problem, PLANNER.Params(), Budget())
    assert result.status is Status.FOUND
    assert result.path.tolist() == [[1, 1]]


def test_bad_endpoints_raise_before_search() -> None:
    grid = Grid.from_array(np.array([[0, 1], [0, 0]]))
    with pytest.raises(BlockedEndpointError):
        PLANNER.plan(Problem(grid, (1, 0), (0, 1)), PLANNER.Params(), Budget())
    with pytest.raises(OutOfBoundsError):
        PLANNER.open_session(Problem(grid, (0, 0), (5, 1)), PLANNER.Params())


# -- static optimality -------------------------------------------------------------------


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=problems(), focussed=st.booleans())
def test_static_plan_is_optimal(problem: Problem, focussed: bool) -> None:
    result = PLANNER.plan(problem, PLANNER.Params(focussed=focussed), Budget())
    check_against_oracle(problem, result.status, result.path)


@pytest.mark.parametrize("movement", MOVEMENTS, ids=lambda m: m.value)
def test_static_plan_on_a_larger_random_grid(movement: Movement) -> None:
    rng = np.random.default_rng(7)
    blocked = rng.random((60, 80)) < 0.3
    blocked[0, 0] = blocked[59, 79] = False
    problem = Problem(Grid(blocked), (0, 0), (79, 59), movement)
    result = PLANNER.plan(problem, PLANNER.Params(), Budget())
    check_against_oracle(problem, result.status, result.path)


@pytest.mark.movingai
@pytest.mark.parametrize("map_path", movingai_maps(), ids=lambda p: p.stem)
def test_movingai_scenarios(movingai: Path, map_path: Path) -> None:
    grid = read_movingai_map(map_path)
    scenarios = read_scenarios(map_path.with_name(map_path.name + ".scen"), grid)
    usable = [s for s in scenarios if grid.is_free(s.start) and grid.is_free(s.goal)]
    checked = 0
    for scen in spread_over_buckets(usable, SCEN_PER_MAP):
        problem = Problem(grid, scen.start, scen.goal)
        result = PLANNER.plan(problem, PLANNER.Params(), Budget())
        cost = validate_path(problem, result, planner="dstar")
        assert scen.agrees(cost), (scen, cost)
        checked += 1
    assert checked == min(SCEN_PER_MAP, len(usable))


# -- the shared affected-vertices helper, as D* uses it ---------------------------------


@pytest.mark.parametrize("movement", MOVEMENTS, ids=lambda m: m.value)
def test_affected_vertices_hold_both_ends_of_every_edge_a_toggle_changes(
    movement: Movement,
) -> None:
    space = SearchSpace.from_problem(Problem(Grid.empty(5, 5), (0, 0), (4, 4), movement))
    p = space.index((2, 2))
    out = np.empty(max_affected_vertices(space.offsets), dtype=np.int64)
    n = affected_vertices(space.offsets, space.side_a, space.side_b, p, out)
    listed = set(out[:n].tolist())

    def legal_edges(free: NDArray[np.uint8]) -> set[tuple[int, int]]:
        edges = set()
        for a in range(space.size):
            for k in range(len(space.offsets)):
                b = a + int(space.offsets[k])
                if not 0 <= b < space.size:
                    continue
                if free[a] and free[b] and free[a + space.side_a[k]] and free[a + space.side_b[k]]:
                    edges.add((a, b))
        return edges

    before = legal_edges(space.free)
    toggled = space.free.copy()
    toggled[p] = 0
    changed = before ^ legal_edges(toggled)
    # D* queues the head of every changed arc: all of them must be listed, and on an
    # empty grid every listed vertex is the head of some changed arc.
    assert {b for _, b in changed} == listed == {a for a, _ in changed}
    expected = {"8-connected": 9, "8-connected-corner-cutting": 9, "4-connected": 5}
    assert n == expected[movement.value] == len(listed)


# -- sessions ----------------------------------------------------------------------------


Script = tuple[Problem, bool, list[tuple[Cell | None, list[CellChange]]]]


@st.composite
def session_scripts(draw: st.DrawFn) -> Script:
    problem = draw(problems(max_side=10))
    focussed = draw(st.booleans())
    w, h = problem.grid.width, problem.grid.height
    cells = st.tuples(st.integers(0, w - 1), st.integers(0, h - 1))
    steps = []
    for _ in range(draw(st.integers(1, 6))):
        start = draw(st.one_of(st.none(), cells))
        changes = draw(st.lists(st.builds(CellChange, cells, st.booleans()), max_size=5))
        steps.append((start, changes))
    return problem, focussed, steps


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(script=session_scripts())
def test_session_replans_match_a_fresh_dijkstra(
    script: Script,
) -> None:
    problem, focussed, steps = script
    session = PLANNER.open_session(problem, PLANNER.Params(focussed=focussed))
    first = session.replan()
    assert first.replans == 0
    check_against_oracle(problem, first.status, first.path)
    searches = 1
    for start, changes in steps:
        current = session.problem
        new_start = start if start is not None else current.start
        # Drop the changes onto the endpoints (tested separately), keep the rest.
        changes = [c for c in changes if c.cell not in (new_start, current.goal)]
        if current.grid.blocked[new_start[1], new_start[0]]:
            with pytest.raises(BlockedEndpointError):
                session.replan(changes, start)
            continue
        result = session.replan(changes, start)
        assert result.replans == searches
        searches += 1
        check_against_oracle(session.problem, result.status, result.path)
        assert session.problem.start == new_start


def _walled_goal_grid(n: int) -> tuple[Grid, list[Cell]]:
    """An ``n x n`` free grid; returns the ring of cells around the goal (n-3, n-3)."""
    gx = gy = n - 3
    ring = [(gx + dx, gy + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx, dy) != (0, 0)]
    return Grid.empty(n, n), ring


@pytest.mark.parametrize("movement", MOVEMENTS, ids=lambda m: m.value)
def test_walling_off_the_goal_gives_no_path_and_freeing_restores_it(movement: Movement) -> None:
    grid, ring = _walled_goal_grid(40)
    problem = Problem(grid, (1, 1), (37, 37), movement)
    session = PLANNER.open_session(problem, PLANNER.Params())
    assert session.replan().status is Status.FOUND
    walled = session.replan([CellChange(c, True) for c in ring])
    assert walled.status is Status.NO_PATH
    assert len(walled.path) == 0
    check_against_oracle(session.problem, walled.status, walled.path)
    # The robot moves while the goal stays walled off: still no path.
    moved = session.replan(start=(20, 5))
    assert moved.status is Status.NO_PATH
    # Open one cell of the ring (a side cell, so 4-connected can use it too).
    opened = session.replan([CellChange((37, 36), False)])
    check_against_oracle(session.problem, opened.status, opened.path)
    assert opened.status is Status.FOUND
    reblocked = session.replan([CellChange((37, 36), True)], start=(2, 30))
    assert reblocked.status is Status.NO_PATH
    all_open = session.replan([CellChange(c, False) for c in ring])
    check_against_oracle(session.problem, all_open.status, all_open.path)


def test_unreachable_goal_terminates_in_bounded_work() -> None:
    # The goal sits in a 3x3 pocket: a static plan expands at most the pocket, and a
    # session that walls the goal off re-processes at most the goal's side of the wall.
    n = 200
    blocked = np.zeros((n, n), dtype=np.bool_)
    blocked[0:5, 5] = True
    blocked[5, 0:6] = True
    problem = Problem(Grid(blocked), (150, 150), (2, 2))
    started = time.perf_counter()
    result = PLANNER.plan(problem, PLANNER.Params(), Budget())
    assert result.status is Status.NO_PATH
    assert result.expansions <= 25
    open_problem = Problem(Grid.empty(n, n), (150, 150), (2, 2))
    session = PLANNER.open_session(open_problem, PLANNER.Params())
    assert session.replan().status is Status.FOUND
    wall = [CellChange((x, 5), True) for x in range(6)] + [
        CellChange((5, y), True) for y in range(5)
    ]
    walled = session.replan(wall)
    assert walled.status is Status.NO_PATH
    assert walled.expansions <= 4 * n * n
    assert time.perf_counter() - started < 30.0


def test_changes_onto_the_endpoints_are_rejected() -> None:
    problem = Problem(Grid.empty(6, 6), (0, 0), (5, 5))
    session = PLANNER.open_session(problem, PLANNER.Params())
    session.replan()
    with pytest.raises(EndpointChangeError, match="goal"):
        session.replan([CellChange((5, 5), True)])
    with pytest.raises(EndpointChangeError, match="start"):
        session.replan([CellChange((0, 0), True)])
    # The start the robot moves to in the same call counts, and nothing is applied.
    with pytest.raises(EndpointChangeError, match="start") as info:
        session.replan([CellChange((2, 2), True), CellChange((3, 3), True)], start=(3, 3))
    assert isinstance(info.value, EndpointError)
    assert not session.problem.grid.blocked.any()
    assert session.problem.start == (0, 0)
    with pytest.raises(OutOfBoundsError):
        session.replan([CellChange((6, 0), True)])
    with pytest.raises(OutOfBoundsError):
        session.replan(start=(-1, 0))
    session.replan([CellChange((2, 2), True)])
    with pytest.raises(BlockedEndpointError):
        session.replan(start=(2, 2))
    assert session.replan(start=(1, 4)).status is Status.FOUND


def test_session_follows_a_robot_along_its_path() -> None:
    # The robot walks its path; every few steps a cell ahead of it becomes blocked.
    rng = np.random.default_rng(3)
    blocked = rng.random((50, 50)) < 0.2
    blocked[0, 0] = blocked[49, 49] = False
    problem = Problem(Grid(blocked), (0, 0), (49, 49))
    session = PLANNER.open_session(problem, PLANNER.Params())
    result = session.replan()
    steps = 0
    while result.status is Status.FOUND and len(result.path) > 1 and steps < 200:
        steps += 1
        nxt = (int(result.path[1][0]), int(result.path[1][1]))
        changes = []
        if steps % 3 == 0 and len(result.path) > 4:
            ahead = (int(result.path[3][0]), int(result.path[3][1]))
            if ahead != problem.goal:
                changes.append(CellChange(ahead, True))
        result = session.replan(changes, start=nxt)
        check_against_oracle(session.problem, result.status, result.path)
    assert steps > 10


# -- budgets -----------------------------------------------------------------------------


def _maze_problem() -> Problem:
    n = 301
    blocked = np.zeros((n, n), dtype=np.bool_)
    for i, x in enumerate(range(2, n - 1, 4)):
        blocked[:, x] = True
        blocked[(n - 1) if i % 2 == 0 else 0, x] = False
    return Problem(Grid(blocked), (0, 0), (n - 1, n - 1))


def test_max_expansions_is_honoured_and_the_search_resumes() -> None:
    problem = _maze_problem()
    session = PLANNER.open_session(problem, PLANNER.Params())
    first = session.replan(budget=Budget(max_expansions=100))
    assert first.status is Status.BUDGET_EXHAUSTED
    assert first.expansions == 100
    assert len(first.path) == 0
    second = session.replan(budget=Budget(max_expansions=1000))
    assert second.status is Status.BUDGET_EXHAUSTED
    assert second.expansions == 1000
    rest = session.replan()
    check_against_oracle(problem, rest.status, rest.path)
    fresh = PLANNER.plan(problem, PLANNER.Params(), Budget())
    assert first.expansions + second.expansions + rest.expansions == fresh.expansions


def test_time_limit_is_honoured() -> None:
    problem = _maze_problem()
    result = PLANNER.plan(problem, PLANNER.Params(), Budget(time_limit_ms=0.01))
    assert result.status is Status.BUDGET_EXHAUSTED
    assert result.expansions <= SLICE_EXPANSIONS
    cancelled = PLANNER.plan(problem, PLANNER.Params(), Budget(cancelled=lambda: True))
    assert cancelled.status is Status.BUDGET_EXHAUSTED


def test_regression_tie_between_the_robot_and_a_raise_state_on_its_chain() -> None:
    # Found by the random session search: the robot's key tied on f with a RAISE state
    # on its own back-pointer chain; stopping at the tie returned a chain through a
    # cell whose cost had just gone up.
    blocked = np.zeros((6, 3), dtype=np.bool_)
    blocked[2, 1] = True
    problem = Problem(Grid(blocked), (2, 0), (2, 4), Movement.OCTILE, Heuristic.EUCLIDEAN)
    session = PLANNER.open_session(problem, PLANNER.Params())
    script: list[tuple[Cell | None, list[CellChange]]] = [
        (None, []),
        ((2, 4), [CellChange((2, 1), False), CellChange((0, 0), True)]),
        (None, [CellChange((1, 2), False)]),
        ((0, 1), []),
        (None, [CellChange((2, 0), False), CellChange((1, 4), True)]),
    ]
    for start, changes in script:
        result = session.replan(changes, start)
        check_against_oracle(session.problem, result.status, result.path)


@pytest.mark.parametrize("focussed", [True, False], ids=["focussed", "unfocussed"])
def test_regression_walled_goal_after_reopening_does_not_count_to_infinity(
    focussed: bool,
) -> None:
    # With exact heuristic ties a LOWER state could be processed before its pending-RAISE
    # parent (float noise in the keys); costs then climbed without end on this script.
    n = 8
    grid, ring = _walled_goal_grid(n)
    problem = Problem(grid, (1, 1), (n - 3, n - 3))
    session = PLANNER.open_session(problem, PLANNER.Params(focussed=focussed))
    session.replan()
    session.replan([CellChange(c, True) for c in ring])
    session.replan(start=(n // 2, 1))
    assert session.replan([CellChange((n - 3, n - 4), False)]).status is Status.FOUND
    result = session.replan(
        [CellChange((n - 3, n - 4), True)], start=(1, n - 4), budget=Budget(max_expansions=10_000)
    )
    assert result.status is Status.NO_PATH
    assert result.expansions <= 4 * n * n

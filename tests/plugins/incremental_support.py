"""Shared checks for the incremental planners (D* Lite, LPA*): an independent
oracle (scipy's csgraph Dijkstra on an edge list built here from the grid, not from
the kernels' neighbour table), hypothesis strategies and scenario loops."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
from hypothesis import strategies as st
from numpy.typing import NDArray

from gridpilot.benchmarks.oracle import cost as oracle_cost
from gridpilot.plugins.contract import Budget, CellChange, Planner, Problem, Status
from gridpilot.plugins.formats import read_movingai_map, read_scenarios, spread_over_buckets
from gridpilot.plugins.grid import Cell, Grid, Heuristic, Movement
from gridpilot.plugins.harness import validate_path

__all__ = [
    "MOVES",
    "assert_matches_oracle",
    "grids",
    "movingai_map_paths",
    "oracle_cost",
    "problems",
    "scenario_disagreements",
]

MOVES = {
    Movement.FOUR: [(1, 0), (-1, 0), (0, 1), (0, -1)],
    Movement.OCTILE: [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)],
}
MOVES[Movement.OCTILE_CORNER_CUTTING] = MOVES[Movement.OCTILE]


def movingai_map_paths() -> list[str]:
    """The MovingAI maps with scenarios, found as ``tests/conftest.py`` finds them.

    Read here rather than imported: with several ``conftest.py`` files in the tree,
    ``import conftest`` may resolve to another folder's.
    """
    repo = Path(__file__).resolve().parents[2]
    default = repo.parent / "shared" / "data" / "movingai"
    root = Path(os.environ.get("GRIDPILOT_MOVINGAI_DIR", default))
    if not root.is_dir():
        return []
    return sorted(str(p) for p in root.rglob("*.map") if p.with_name(p.name + ".scen").exists())


def assert_matches_oracle(problem: Problem, result: object, name: str) -> None:
    """The result's status and recomputed path cost agree with the oracle."""
    from gridpilot.plugins.contract import PlanResult

    assert isinstance(result, PlanResult)
    best = oracle_cost(problem.grid.blocked, problem.start, problem.goal, problem.movement)
    cost = validate_path(problem, result, planner=name)
    if math.isinf(best):
        assert result.status is Status.NO_PATH, (result.status, best)
    else:
        assert result.status is Status.FOUND, (result.status, best)
        assert math.isclose(cost, best, rel_tol=1e-9, abs_tol=1e-9), (cost, best)


@st.composite
def grids(draw: st.DrawFn, max_side: int = 24) -> NDArray[np.bool_]:
    w = draw(st.integers(1, max_side))
    h = draw(st.integers(1, max_side))
    density = draw(st.sampled_from([0.0, 0.1, 0.25, 0.4]))
    seed = draw(st.integers(0, 2**32 - 1))
    return np.random.default_rng(seed).random((h, w)) < density


@st.composite
def problems(draw: st.DrawFn, max_side: int = 24) -> Problem:
    """A random grid with free start and goal, any movement model and heuristic."""
    blocked = draw(grids(max_side))
    h, w = blocked.shape
    start = (draw(st.integers(0, w - 1)), draw(st.integers(0, h - 1)))
    goal = (draw(st.integers(0, w - 1)), draw(st.integers(0, h - 1)))
    blocked[start[1], start[0]] = False
    blocked[goal[1], goal[0]] = False
    movement = draw(st.sampled_from(list(Movement)))
    heuristic = draw(st.sampled_from(list(Heuristic)))
    return Problem(Grid(blocked), start, goal, movement, heuristic)


def random_changes(
    rng: np.random.Generator, problem: Problem, count: int, *, near: Cell | None = None
) -> list[CellChange]:
    """``count`` toggles of random cells (not the start or goal), optionally near a cell."""
    grid = problem.grid
    out = []
    for _ in range(count):
        if near is None:
            cell = (int(rng.integers(grid.width)), int(rng.integers(grid.height)))
        else:
            cell = (
                int(np.clip(near[0] + rng.integers(-2, 3), 0, grid.width - 1)),
                int(np.clip(near[1] + rng.integers(-2, 3), 0, grid.height - 1)),
            )
        if cell in (problem.start, problem.goal):
            continue
        out.append(CellChange(cell, not bool(grid.blocked[cell[1], cell[0]])))
    return out


def scenario_disagreements(
    planner: Planner, map_path: str, limit: int | None
) -> tuple[int, list[str], int]:
    """Run ``planner`` on ``limit`` scenarios spread over the buckets.

    Returns (checked, failures, usable rows in the file); rows whose start or goal is
    not passable (another kind of unit's problems, see the data README) are skipped.
    """
    grid = read_movingai_map(map_path)
    scenarios = read_scenarios(map_path + ".scen", grid)
    scenarios = [s for s in scenarios if grid.is_free(s.start) and grid.is_free(s.goal)]
    failures = []
    chosen = spread_over_buckets(scenarios, limit)
    for sc in chosen:
        problem = Problem(grid, sc.start, sc.goal)
        result = planner.plan(problem, planner.Params(), Budget())
        cost = validate_path(problem, result, planner=planner.name)
        if result.status is not Status.FOUND or not sc.agrees(cost):
            failures.append(f"line {sc.line}: {result.status} {cost} != {sc.optimal_length}")
    return len(chosen), failures, len(scenarios)


@st.composite
def session_cases(
    draw: st.DrawFn, max_side: int = 12
) -> tuple[Problem, list[tuple[str, list[Cell]]]]:
    """A problem and a sequence of operations: ``("change", cells)`` toggles the cells,
    ``("move", [])`` moves the start one step along the current path, ``("jump", [cell])``
    moves it to that cell (if free)."""
    problem = draw(problems(max_side))
    w, h = problem.grid.width, problem.grid.height
    cell = st.tuples(st.integers(0, w - 1), st.integers(0, h - 1))
    op: st.SearchStrategy[tuple[str, list[Cell]]] = st.one_of(
        st.tuples(st.just("change"), st.lists(cell, min_size=1, max_size=6)),
        st.tuples(st.just("move"), st.just([])),
        st.tuples(st.just("jump"), st.lists(cell, min_size=1, max_size=1)),
    )
    return problem, draw(st.lists(op, min_size=1, max_size=8))


def run_session_case(
    planner: Planner, problem: Problem, ops: list[tuple[str, list[Cell]]], *, moves: bool
) -> None:
    """Replay ``ops`` in one session; every replan must equal a fresh oracle search.

    With ``moves=False`` (LPA*) start moves are turned into plain replans.
    """
    session = planner.open_session(problem, planner.Params())
    result = session.replan()
    assert result.replans == 0
    assert_matches_oracle(session.problem, result, planner.name)
    blocked = problem.grid.blocked.copy()
    start, goal = problem.start, problem.goal
    for i, (kind, cells) in enumerate(ops, start=1):
        new_start = start
        changes: list[CellChange] = []
        if kind == "move" and moves and result.status is Status.FOUND and len(result.path) > 1:
            new_start = (int(result.path[1][0]), int(result.path[1][1]))
        elif kind == "jump" and moves and not blocked[cells[0][1], cells[0][0]]:
            new_start = cells[0]
        elif kind == "change":
            for c in dict.fromkeys(cells):
                if c not in (start, goal):
                    changes.append(CellChange(c, not bool(blocked[c[1], c[0]])))
        for ch in changes:
            blocked[ch.cell[1], ch.cell[0]] = ch.blocked
        start = new_start
        result = session.replan(changes, start=new_start if moves else None)
        assert result.replans == i
        now = session.problem
        assert now.start == start and now.goal == goal
        assert np.array_equal(now.grid.blocked, blocked)
        assert_matches_oracle(now, result, planner.name)

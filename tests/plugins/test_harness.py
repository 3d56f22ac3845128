"""The measuring harness trusts no planner: illegal paths and false claims are faults."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.typing import NDArray

from gridpilot.plugins import harness
from gridpilot.plugins.builtin.astar import AStarPlanner
from gridpilot.plugins.contract import (
    Budget,
    Family,
    Planner,
    PlannerParams,
    PlanResult,
    Problem,
    Status,
)
from gridpilot.plugins.errors import BlockedEndpointError, OutOfBoundsError, PlannerFault
from gridpilot.plugins.formats import grid_from_rows
from gridpilot.plugins.grid import SQRT2, Grid, Movement
from gridpilot.plugins.harness import measure, path_cost, validate_path

# x: 0123
GRID = grid_from_rows([
    "....",  # y=0
    ".#..",  # y=1
    "....",  # y=2
])  # fmt: skip
WALLED = grid_from_rows(["..#.", "..#.", "..#."])


def problem(start: tuple[int, int], goal: tuple[int, int], **kw: Any) -> Problem:
    return Problem(GRID, start, goal, **kw)


def found(*cells: tuple[int, int]) -> PlanResult:
    return PlanResult(Status.FOUND, np.array(cells, dtype=np.int64).reshape(-1, 2))


class Scripted(Planner):
    """Returns whatever result it was built with, whatever the problem."""

    name: ClassVar[str] = "scripted"
    family: ClassVar[Family] = Family.OPTIMAL

    class Params(PlannerParams):
        pass

    def __init__(self, result: Any) -> None:
        self.result = result
        self.calls = 0

    def plan(self, problem: Problem, params: Any, budget: Budget) -> Any:
        self.calls += 1
        return self.result


# --- the validator ---


def test_legal_path_cost_is_recomputed() -> None:
    p = problem((0, 0), (3, 2))
    cost = validate_path(p, found((0, 0), (1, 0), (2, 0), (3, 1), (3, 2)))
    assert cost == pytest.approx(3 + SQRT2)


def test_corner_cut_is_a_fault() -> None:
    # (0, 1) -> (1, 2) passes between (1, 1), blocked, and (0, 2): a corner cut.
    p = problem((0, 1), (1, 2))
    with pytest.raises(PlannerFault, match="cuts a corner"):
        validate_path(p, found((0, 1), (1, 2)))
    # The same move is legal when corner cutting is allowed.
    cutting = problem((0, 1), (1, 2), movement=Movement.OCTILE_CORNER_CUTTING)
    assert validate_path(cutting, found((0, 1), (1, 2))) == pytest.approx(SQRT2)


@pytest.mark.parametrize(
    ("path", "fragment"),
    [
        (((0, 0), (2, 0)), "not a neighbour"),
        (((0, 0), (0, 0)), "not a neighbour"),  # standing still is not a move
        (((0, 0), (1, 0), (1, 1), (2, 2)), "blocked cell"),
        (((0, 0), (-1, 0)), "outside the grid"),
    ],
    ids=["jump", "stay", "blocked", "outside"],
)
def test_illegal_moves_are_faults(path: tuple[tuple[int, int], ...], fragment: str) -> None:
    with pytest.raises(PlannerFault, match=fragment):
        path_cost(problem((0, 0), (2, 2)), np.array(path))


def test_diagonal_is_not_a_neighbour_when_4_connected() -> None:
    p = problem((2, 0), (3, 1), movement=Movement.FOUR)
    with pytest.raises(PlannerFault, match=r"from \(2, 0\) to \(3, 1\), not a neighbour"):
        validate_path(p, found((2, 0), (3, 1)))
    assert validate_path(p, found((2, 0), (3, 0), (3, 1))) == 2.0


@pytest.mark.parametrize(
    ("result", "fragment"),
    [
        (found((1, 0), (2, 0)), "starts at"),
        (found((0, 0), (1, 0)), "ends at"),
        (PlanResult(Status.FOUND), "path is empty"),
        (PlanResult(Status.NO_PATH, np.array([[0, 0]])), "but a path was returned"),
    ],
    ids=["wrong-start", "wrong-goal", "found-but-empty", "no-path-with-path"],
)
def test_wrong_endpoints_and_inconsistent_results(result: PlanResult, fragment: str) -> None:
    with pytest.raises(PlannerFault, match=fragment):
        validate_path(problem((0, 0), (2, 0)), result)


def test_false_no_path_claim_is_a_fault() -> None:
    with pytest.raises(PlannerFault, match="goal is reachable"):
        validate_path(problem((0, 0), (3, 2)), PlanResult(Status.NO_PATH))


def test_true_no_path_claim_passes() -> None:
    p = Problem(WALLED, (0, 0), (3, 0))
    assert math.isnan(validate_path(p, PlanResult(Status.NO_PATH)))


def test_no_path_is_checked_under_the_movement_model() -> None:
    # Two free cells touching only at a corner: reachable only with corner cutting.
    grid = grid_from_rows([".#", "#."])
    assert math.isnan(validate_path(Problem(grid, (0, 0), (1, 1)), PlanResult(Status.NO_PATH)))
    with pytest.raises(PlannerFault):
        validate_path(
            Problem(grid, (0, 0), (1, 1), movement=Movement.OCTILE_CORNER_CUTTING),
            PlanResult(Status.NO_PATH),
        )


def test_partial_trajectory_must_start_at_the_start() -> None:
    p = problem((0, 0), (3, 2))
    partial = PlanResult(Status.BUDGET_EXHAUSTED, np.array([[0, 0], [1, 0]]))
    assert math.isnan(validate_path(p, partial))
    with pytest.raises(PlannerFault, match="begin at the start"):
        validate_path(p, PlanResult(Status.BUDGET_EXHAUSTED, np.array([[1, 0], [2, 0]])))


# --- measure ---


def test_measure_reports_the_recomputed_cost_not_the_planners() -> None:
    p = problem((0, 0), (3, 2))
    m = measure(AStarPlanner(), p, repeats=3, optimal_cost=3 + SQRT2)
    metrics = m.metrics
    assert metrics.status is Status.FOUND
    assert metrics.path_cost == pytest.approx(3 + SQRT2)
    assert metrics.path_length == len(m.result.path) == 5
    assert metrics.repeats == 3
    assert metrics.solving_time_ms_min <= metrics.solving_time_ms <= metrics.solving_time_ms_max
    assert metrics.memory_kb is not None and metrics.memory_kb > 0
    assert metrics.suboptimality == pytest.approx(1.0)
    assert metrics.expansions >= 1


def test_measure_makes_one_warm_up_and_one_memory_call() -> None:
    planner = Scripted(found((0, 0), (1, 0)))
    measure(planner, problem((0, 0), (1, 0)), repeats=4)
    assert planner.calls == 1 + 4 + 1
    planner = Scripted(found((0, 0), (1, 0)))
    measure(planner, problem((0, 0), (1, 0)), repeats=2, warmup=False, memory=False)
    assert planner.calls == 2


def test_measure_turns_an_illegal_result_into_a_fault() -> None:
    with pytest.raises(PlannerFault, match=r"'scripted'.*not a neighbour"):
        measure(Scripted(found((0, 0), (2, 0))), problem((0, 0), (2, 0)))
    with pytest.raises(PlannerFault, match="not a PlanResult"):
        measure(Scripted([(0, 0), (1, 0)]), problem((0, 0), (1, 0)))


def test_measure_checks_endpoints_before_running() -> None:
    planner = Scripted(found((0, 0)))
    with pytest.raises(OutOfBoundsError):
        measure(planner, problem((0, 0), (4, 0)))
    with pytest.raises(BlockedEndpointError):
        measure(planner, problem((1, 1), (0, 0)))
    assert planner.calls == 0


def test_metrics_as_dict_is_json_ready() -> None:
    import json

    m = measure(AStarPlanner(), Problem(WALLED, (0, 0), (3, 0)), memory=False)
    d = m.metrics.as_dict()
    assert d["status"] == "no_path" and d["path_cost"] is None and d["memory_kb"] is None
    json.dumps(d, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(
    blocked=arrays(np.bool_, (5, 6)),
    start=st.tuples(st.integers(-1, 6), st.integers(-1, 5)),
    steps=st.lists(st.tuples(st.integers(-2, 2), st.integers(-2, 2)), max_size=20),
    movement=st.sampled_from(list(Movement)),
)
def test_short_and_long_paths_are_checked_alike(
    blocked: NDArray[np.bool_], start: tuple[int, int], steps: list[tuple[int, int]],
    movement: Movement,
) -> None:  # fmt: skip
    # Paths of up to 16 cells are checked cell by cell in Python, longer ones with
    # numpy: the same walk gets the same cost, or the same fault, either way.
    walk = np.cumsum(np.array([start, *steps], dtype=np.int64), axis=0)
    p = Problem(Grid(blocked), (0, 0), (5, 4), movement)

    def outcome(limit: int) -> float | str:
        old, harness._SHORT_PATH = harness._SHORT_PATH, limit
        try:
            return path_cost(p, walk)
        except PlannerFault as exc:
            return str(exc)
        finally:
            harness._SHORT_PATH = old

    assert outcome(len(walk)) == outcome(0)

"""Time limits count from the ``plan()`` call: setup (O(cells) arrays) is inside the limit."""

from __future__ import annotations

import time
import tracemalloc

import numpy as np
import pytest

from gridpilot.plugins.contract import Budget, Planner, Problem, Status
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.harness import validate_path
from gridpilot.plugins.registry import load_registry

BUILTINS = [
    info.planner
    for info in load_registry()
    if info.planner.__module__.startswith("gridpilot.plugins.")
]


def _walled(side: int) -> Grid:
    """Long walls to wind around, so a search from corner to corner takes long."""
    blocked = np.zeros((side, side), dtype=np.bool_)
    for i, y in enumerate(range(20, side, 40)):
        if i % 2:
            blocked[y, 30:] = True
        else:
            blocked[y, :-30] = True
    return Grid(blocked)


class _WatchedBudget(Budget):
    """A budget that notes how much memory was traced when its deadline was first taken."""

    def deadline_ns(self) -> int | None:
        seen: list[int] = self.__dict__.setdefault("traced_at_deadline", [])
        if not seen:
            seen.append(tracemalloc.get_traced_memory()[0])
        return super().deadline_ns()


def _warm(planner: Planner) -> None:
    planner.plan(Problem(Grid.empty(4, 4), (0, 0), (3, 3)), planner.Params(), Budget())


@pytest.fixture(scope="module")
def big() -> Grid:
    return _walled(1000)


@pytest.mark.parametrize("planner", BUILTINS, ids=lambda p: p.name)
def test_deadline_is_taken_before_any_per_cell_array(planner: Planner, big: Grid) -> None:
    _warm(planner)  # compilation (and its allocations) stays out
    problem = Problem(big, (0, 0), (big.width - 1, big.height - 1))
    budget = _WatchedBudget(time_limit_ms=5.0)
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        result = planner.plan(problem, planner.Params(), budget)
    finally:
        tracemalloc.stop()
    seen = budget.__dict__.get("traced_at_deadline")
    assert seen, "plan() never took the budget's deadline"
    # Any working array is at least one byte per cell (1e6 bytes here); a few KB of
    # Python objects before the clock starts are fine.
    assert seen[0] - before < 64 * 1024, f"{seen[0] - before} bytes allocated before the deadline"
    assert result.status in (Status.FOUND, Status.BUDGET_EXHAUSTED)


SIDE, LIMIT_MS, SLACK_MS = 2000, 100.0, 50.0


@pytest.fixture(scope="module")
def huge() -> Grid:
    return _walled(SIDE)


@pytest.mark.parametrize("planner", BUILTINS, ids=lambda p: p.name)
def test_big_grid_small_limit_returns_within_limit_plus_slack(
    planner: Planner, huge: Grid
) -> None:
    # 2000 x 2000: the O(cells) setup alone is tens of milliseconds for some planners,
    # so a clock started after it overshoots the limit by that much.
    _warm(planner)
    problem = Problem(huge, (0, 0), (SIDE - 1, SIDE - 1))
    times: list[float] = []
    for _ in range(3):  # load only adds time: the fastest attempt is the fair figure
        t0 = time.perf_counter()
        result = planner.plan(problem, planner.Params(), Budget(time_limit_ms=LIMIT_MS))
        times.append((time.perf_counter() - t0) * 1e3)
        assert result.status is not Status.NO_PATH
        if result.status is Status.FOUND:
            validate_path(problem, result, planner=planner.name)
        if times[-1] <= LIMIT_MS + SLACK_MS:
            break
    assert min(times) <= LIMIT_MS + SLACK_MS, f"took {times} ms for a {LIMIT_MS} ms limit"

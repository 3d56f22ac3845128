"""Batches (``Planner.plan_many`` through ``harness.plan_many``): every query's figures
are those of its own single plan, its cost is the independent oracle's, a bad query
fails alone, per-query limits and the batch's deadline hold, and the reused working
arrays are clean after every search. Also the kernels' memory accounting and the
shared padded grid that make batches cheap."""

from __future__ import annotations

import math
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from testkit.movingai import movingai_maps

from gridpilot.benchmarks.oracle import distances as oracle_costs
from gridpilot.plugins.contract import Budget, Planner, Problem, Status
from gridpilot.plugins.errors import BlockedEndpointError, BudgetExceededError, OutOfBoundsError
from gridpilot.plugins.formats import read_movingai_map, read_scenarios, spread_over_buckets
from gridpilot.plugins.grid import Grid, Heuristic, Movement
from gridpilot.plugins.harness import ACCOUNTED, PlanOutcome, measure, plan_many, plan_once
from gridpilot.plugins.kernels import workspace
from gridpilot.plugins.kernels.space import SearchSpace, layout_cache_info
from gridpilot.plugins.registry import load_registry

REGISTRY = load_registry()
#: The planners with a compiled batch path.
BATCHED = ["astar", "dijkstra", "jps"]


def _planner(name: str) -> Planner:
    return REGISTRY.get(name)


def _same_as_single(
    planner: Planner, problem: Problem, outcome: PlanOutcome, budget: Budget
) -> None:
    single = measure(planner, problem, None, budget, warmup=False, memory=False)
    m = single.metrics
    assert outcome.status is m.status, problem
    for key in ("expansions", "generated", "touched", "peak_open"):
        assert outcome.metrics[key] == getattr(m, key), (key, problem)
    assert outcome.metrics["extras"] == dict(m.extras)  # JPS's scanned cells
    if math.isnan(m.path_cost):
        assert outcome.metrics["path_cost"] is None
    else:
        assert outcome.metrics["path_cost"] == m.path_cost  # exactly: same path, same sum
    assert np.array_equal(outcome.path, single.result.path)


@pytest.mark.parametrize("name", BATCHED)
@pytest.mark.parametrize("map_path", movingai_maps()[:4], ids=lambda p: p.stem)
def test_batch_is_the_single_plans_and_the_scen_optimum(
    movingai: Path, map_path: Path, name: str
) -> None:
    grid = read_movingai_map(map_path)
    scens = spread_over_buckets(
        read_scenarios(map_path.with_name(map_path.name + ".scen"), grid), 60
    )
    scens = [s for s in scens if grid.is_free(s.start) and grid.is_free(s.goal)]
    problems = [Problem(grid, s.start, s.goal) for s in scens]
    planner = _planner(name)
    outcomes = plan_many(planner, problems, planner.Params(), Budget())
    assert len(outcomes) == len(problems)
    for sc, problem, outcome in zip(scens, problems, outcomes, strict=True):
        assert isinstance(outcome, PlanOutcome), outcome
        assert outcome.status is Status.FOUND
        assert sc.agrees(outcome.metrics["path_cost"]), (sc, outcome.metrics["path_cost"])
        _same_as_single(planner, problem, outcome, Budget())


@pytest.mark.parametrize("movement", list(Movement), ids=str)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batch_costs_are_dijkstras_on_random_grids(movement: Movement, seed: int) -> None:
    # Density 0.35: many goals walled off, so no_path answers are in the batch too.
    rng = np.random.default_rng(seed)
    grid = Grid(rng.random((40, 50)) < 0.35)
    free = np.argwhere(~grid.blocked)
    picks = free[rng.integers(0, len(free), size=(40, 2))]
    problems = [
        Problem(
            grid, (int(s[1]), int(s[0])), (int(g[1]), int(g[0])), movement, Heuristic.EUCLIDEAN
        )
        for s, g in picks
    ]
    for name in ("astar", "dijkstra"):
        planner = _planner(name)
        outcomes = plan_many(planner, problems, planner.Params(), Budget())
        for problem, outcome in zip(problems, outcomes, strict=True):
            assert isinstance(outcome, PlanOutcome)
            truth = oracle_costs(grid.blocked, problem.start, movement)[
                problem.goal[1], problem.goal[0]
            ]
            if math.isinf(truth):
                assert outcome.status is Status.NO_PATH
            else:
                assert outcome.status is Status.FOUND
                assert outcome.metrics["path_cost"] == pytest.approx(truth, abs=1e-9)
            _same_as_single(planner, problem, outcome, Budget())


@pytest.mark.parametrize("name", BATCHED)
def test_a_bad_query_fails_alone_with_its_typed_error(name: str) -> None:
    blocked = np.zeros((10, 12), dtype=bool)
    blocked[4, 4] = True
    grid = Grid(blocked)
    problems = [
        Problem(grid, (0, 0), (11, 9)),
        Problem(grid, (4, 4), (11, 9)),  # the start is blocked
        Problem(grid, (0, 0), (12, 9)),  # the goal is outside
        Problem(grid, (11, 0), (0, 9)),
    ]
    planner = _planner(name)
    out = plan_many(planner, problems, planner.Params(), Budget())
    assert isinstance(out[1], BlockedEndpointError)
    assert isinstance(out[2], OutOfBoundsError)
    for i in (0, 3):
        outcome = out[i]
        assert isinstance(outcome, PlanOutcome) and outcome.status is Status.FOUND
        _same_as_single(planner, problems[i], outcome, Budget())


@pytest.mark.parametrize("name", BATCHED)
def test_each_query_has_its_own_expansion_limit(name: str) -> None:
    rng = np.random.default_rng(7)
    grid = Grid(rng.random((60, 60)) < 0.2)
    free = np.argwhere(~grid.blocked)
    picks = free[rng.integers(0, len(free), size=(30, 2))]
    problems = [Problem(grid, (int(s[1]), int(s[0])), (int(g[1]), int(g[0]))) for s, g in picks]
    budget = Budget(time_limit_ms=60_000, max_expansions=12)
    planner = _planner(name)
    outcomes = plan_many(planner, problems, planner.Params(), budget)
    statuses = set()
    for problem, outcome in zip(problems, outcomes, strict=True):
        assert isinstance(outcome, PlanOutcome)
        statuses.add(outcome.status)
        assert outcome.metrics["expansions"] <= 12
        _same_as_single(planner, problem, outcome, budget)
    assert Status.BUDGET_EXHAUSTED in statuses  # the limit bit, query by query


def _slow(side: int) -> Grid:
    """Random obstacles (many jump points for JPS too), the far corner walled in: a
    search to it floods the whole grid before it can say no_path."""
    blocked = np.random.default_rng(5).random((side, side)) < 0.25
    blocked[:3, :3] = False
    blocked[side - 3, side - 3 :] = blocked[side - 3 :, side - 3] = True
    blocked[side - 1, side - 1] = False
    return Grid(blocked)


@pytest.mark.parametrize("name", BATCHED)
def test_a_query_over_its_time_limit_is_budget_exhausted(name: str) -> None:
    grid = _slow(1200)
    problems = [Problem(grid, (0, 0), (1, 1)), Problem(grid, (0, 0), (1199, 1199))]
    budget = Budget(time_limit_ms=2.0)
    planner = _planner(name)
    short, long = plan_many(planner, problems, planner.Params(), budget)
    assert isinstance(short, PlanOutcome) and short.status is Status.FOUND
    assert isinstance(long, PlanOutcome) and long.status is Status.BUDGET_EXHAUSTED


@pytest.mark.parametrize("name", BATCHED)
def test_the_batch_deadline_ends_the_rest_with_budget_exceeded(name: str) -> None:
    grid = _slow(1200)
    problems = [Problem(grid, (0, 0), (1199, 1199))] * 40  # each a long search
    planner = _planner(name)
    passed = plan_many(planner, problems[:3], planner.Params(), Budget(),
                       deadline_ns=time.perf_counter_ns())  # fmt: skip
    assert all(isinstance(o, BudgetExceededError) for o in passed)
    soon = time.perf_counter_ns() + 30_000_000  # 30 ms: a few of the 40 at most
    out = plan_many(planner, problems, planner.Params(), Budget(), deadline_ns=soon)
    late = [isinstance(o, BudgetExceededError) for o in out]
    assert any(late)
    first_late = late.index(True)
    assert all(late[first_late:]), "after the deadline no query runs"
    for outcome in out[:first_late]:
        assert isinstance(outcome, PlanOutcome) and outcome.status is Status.NO_PATH
    assert "time limit" in str(out[-1])


def test_the_reused_arrays_are_clean_after_each_search() -> None:
    rng = np.random.default_rng(3)
    grid = Grid(rng.random((80, 70)) < 0.3)
    free = np.argwhere(~grid.blocked)
    picks = free[rng.integers(0, len(free), size=(25, 2))]
    problems = [Problem(grid, (int(s[1]), int(s[0])), (int(g[1]), int(g[0]))) for s, g in picks]
    for name in BATCHED:
        planner = _planner(name)
        for problem in problems[:5]:
            planner.plan(problem, planner.Params(), Budget())
        plan_many(planner, problems, planner.Params(), Budget(max_expansions=40))
        plan_many(planner, problems, planner.Params(), Budget())
    sets = workspace._local.sets  # this thread's kept sets
    assert {"best_first", "jps"} <= set(sets)
    for kind, (_, arrays, in_use) in sets.items():
        assert not in_use, kind
        marks = arrays.pos if kind == "best_first" else arrays.slot_of
        assert not marks.any(), f"{kind}: a search left marks behind"


def test_the_memory_run_allocates_anew() -> None:
    # Inside workspace.fresh() a search gets new arrays, so tracemalloc sees them.
    grid = Grid.empty(120, 120)
    problem = Problem(grid, (0, 0), (119, 119))
    planner = _planner("astar")
    planner.plan(problem, planner.Params(), Budget())
    assert workspace.reusing()
    with workspace.fresh():
        assert not workspace.reusing()
        m = measure(planner, problem, memory=True, warmup=False)
    assert workspace.reusing()
    assert m.metrics.memory_kb is not None and m.metrics.memory_kb * 1024 >= 36 * 122 * 122


@pytest.mark.parametrize("name", BATCHED)
def test_the_kernels_memory_accounting_is_what_tracemalloc_sees(name: str) -> None:
    # A first call's arrays (inside fresh()): the accounting counts every numpy array
    # the search allocates; tracemalloc adds only a few Python objects to it.
    rng = np.random.default_rng(11)
    grid = Grid(rng.random((150, 150)) < 0.2)
    free = np.argwhere(~grid.blocked)
    (sy, sx), (gy, gx) = free[0], free[-1]
    problem = Problem(grid, (int(sx), int(sy)), (int(gx), int(gy)))
    planner = _planner(name)
    planner.plan(problem, planner.Params(), Budget())
    tracemalloc.start()
    try:
        with workspace.fresh():
            before = tracemalloc.get_traced_memory()[0]
            result = planner.plan(problem, planner.Params(), Budget())
            peak = tracemalloc.get_traced_memory()[1] - before
    finally:
        tracemalloc.stop()
    assert result.memory_bytes is not None
    assert result.memory_bytes <= peak <= result.memory_bytes + 16 * 1024


def test_the_default_reply_takes_memory_from_the_accounting() -> None:
    grid = Grid.empty(64, 64)
    problem = Problem(grid, (0, 0), (63, 40))
    astar = _planner("astar")
    outcome = plan_once(astar, problem, astar.Params())
    direct = astar.plan(problem, astar.Params(), Budget())
    assert direct.memory_bytes is not None
    assert outcome.metrics["memory_kb"] == direct.memory_bytes / 1024
    assert outcome.measured["memory_kb"] == ACCOUNTED
    # A planner that keeps no account: no figure unless asked, then a run of its own.
    rtaa = _planner("rtaastar")
    assert rtaa.plan(problem, rtaa.Params(), Budget()).memory_bytes is None
    plain = plan_once(rtaa, problem, rtaa.Params())
    assert plain.metrics["memory_kb"] is None and "not measured" in plain.measured["memory_kb"]
    asked = plan_once(rtaa, problem, rtaa.Params(), memory=True)
    assert asked.metrics["memory_kb"] and "tracemalloc" in asked.measured["memory_kb"]


def test_the_padded_grid_is_shared_per_content_and_bounded() -> None:
    blocked = np.random.default_rng(2).random((30, 40)) < 0.3
    blocked[0, 0] = blocked[-1, -1] = False
    a = Problem(Grid(blocked), (0, 0), (39, 29))
    b = Problem(Grid(blocked.copy()), (0, 0), (39, 29))  # another object, same cells
    shared_a, shared_b = SearchSpace.shared(a), SearchSpace.shared(b)
    assert shared_a.free is shared_b.free
    with pytest.raises(ValueError, match="read-only"):
        shared_a.set_blocked((1, 1), True)
    own = SearchSpace.from_problem(a)
    assert own.free is not shared_a.free and np.array_equal(own.free, shared_a.free)
    own.set_blocked((1, 1), True)  # a session's own space may change
    assert SearchSpace.shared(a).free[own.index((1, 1))] == (0 if blocked[1, 1] else 1)
    four = SearchSpace.shared(Problem(a.grid, (0, 0), (39, 29), Movement.FOUR))
    assert four.free is not shared_a.free  # keyed by movement model too
    for seed in range(20):
        SearchSpace.shared(Problem(Grid.empty(5 + seed, 5), (0, 0), (1, 1)))
    assert layout_cache_info()["layouts"] <= 16


@pytest.mark.parametrize("name", ["astar", "dijkstra"])
def test_paths_longer_than_the_batch_buffer_guessed(name: str) -> None:
    # A serpentine: start and goal a few cells apart across walls, the path some
    # thousands of cells; the kernel's path buffer (sized from straight-line
    # distances) runs out, grows, and the query runs again with the same answer.
    side = 60
    blocked = np.zeros((side, side), dtype=np.bool_)
    for i, x in enumerate(range(2, side - 1, 2)):  # walls open at the bottom, top, ...
        if i % 2:
            blocked[1:, x] = True
        else:
            blocked[:-1, x] = True
    grid = Grid(blocked)
    problems = [Problem(grid, (0, 0), (side - 1, side - 1)), Problem(grid, (1, 0), (3, 0))] * 3
    planner = _planner(name)
    outcomes = plan_many(planner, problems, planner.Params(), Budget())
    assert len(outcomes[0].path) > 1500  # type: ignore[union-attr]
    for problem, outcome in zip(problems, outcomes, strict=True):
        assert isinstance(outcome, PlanOutcome) and outcome.status is Status.FOUND
        _same_as_single(planner, problem, outcome, Budget())


@pytest.mark.parametrize(
    ("name", "budget"),
    [
        ("arastar", Budget()),  # no batch path: the contract's default, a plan() a query
        ("astar", Budget(cancelled=lambda: False)),  # a callback: the default path too
    ],
    ids=["default-path", "cancellable"],
)
def test_the_default_plan_many_is_plan_once_per_query(name: str, budget: Budget) -> None:
    rng = np.random.default_rng(9)
    grid = Grid(rng.random((40, 40)) < 0.2)
    free = np.argwhere(~grid.blocked)
    picks = free[rng.integers(0, len(free), size=(12, 2))]
    problems = [Problem(grid, (int(s[1]), int(s[0])), (int(g[1]), int(g[0]))) for s, g in picks]
    problems.insert(4, Problem(grid, (-1, 0), (3, 3)))
    planner = _planner(name)
    out = plan_many(planner, problems, planner.Params(), budget)
    assert isinstance(out[4], OutOfBoundsError)
    for problem, outcome in zip(problems, out, strict=True):
        if problem.start == (-1, 0):
            continue
        assert isinstance(outcome, PlanOutcome)
        assert "plan() call" in outcome.measured["solving_time_ms"]
        single = plan_once(planner, problem, planner.Params(), budget)
        assert outcome.status is single.status
        assert outcome.metrics["expansions"] == single.metrics["expansions"]
        assert outcome.metrics["path_cost"] == single.metrics["path_cost"]
    late = plan_many(planner, problems[:3], planner.Params(), budget,
                     deadline_ns=time.perf_counter_ns())  # fmt: skip
    assert all(isinstance(o, BudgetExceededError) for o in late)

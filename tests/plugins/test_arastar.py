"""ARA*: every solution within its epsilon, the bound holds, the last pass is optimal."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.typing import NDArray
from testkit.movingai import movingai_maps

from gridpilot.benchmarks.oracle import cost as oracle_cost
from gridpilot.plugins.builtin.arastar import ARAStarPlanner
from gridpilot.plugins.contract import Budget, Family, PlanResult, Problem, Status
from gridpilot.plugins.errors import BadParametersError
from gridpilot.plugins.formats import read_movingai_map, read_scenarios, spread_over_buckets
from gridpilot.plugins.grid import Grid, Heuristic
from gridpilot.plugins.harness import measure, validate_path
from gridpilot.plugins.kernels.slicing import SLICE_EXPANSIONS
from gridpilot.plugins.registry import load_registry

TOL = 1e-9
UNLIMITED = Budget()


@pytest.fixture(scope="module")
def planner() -> ARAStarPlanner:
    return ARAStarPlanner()


def run(
    planner: ARAStarPlanner, problem: Problem, budget: Budget = UNLIMITED, **raw: float
) -> PlanResult:
    return planner.plan(problem, ARAStarPlanner.Params.model_validate(raw), budget)


def check_guarantees(problem: Problem, result: PlanResult, optimum: float) -> None:
    """The anytime family's promises, checked against a known optimum."""
    assert result.status is Status.FOUND
    cost = validate_path(problem, result, planner="arastar")
    assert result.solutions, "a found result reports at least one solution"
    epsilons = [s.epsilon for s in result.solutions]
    assert epsilons == sorted(epsilons, reverse=True)
    assert all(e >= 1.0 for e in epsilons)
    for s in result.solutions:
        assert s.cost <= s.epsilon * optimum + TOL
        assert s.cost >= optimum - TOL
    assert [s.expansions for s in result.solutions] == sorted(
        s.expansions for s in result.solutions
    )
    assert [s.elapsed_ms for s in result.solutions] == sorted(
        s.elapsed_ms for s in result.solutions
    )
    assert math.isclose(result.solutions[-1].cost, cost, rel_tol=1e-12, abs_tol=1e-12)
    bound = result.extras["bound"]
    assert 1.0 <= bound <= result.solutions[-1].epsilon
    assert cost <= bound * optimum + TOL


def serpentine(width: int, height: int) -> Grid:
    """Walls on every other row with the gap alternating sides: one long corridor."""
    blocked = np.zeros((height, width), dtype=np.bool_)
    for i, y in enumerate(range(1, height - 1, 2)):
        blocked[y, :] = True
        blocked[y, width - 1 if i % 2 == 0 else 0] = False
    return Grid(blocked)


def _blocked(shape: tuple[int, int], density: float) -> st.SearchStrategy[NDArray[np.bool_]]:
    return arrays(np.float64, shape, elements=st.floats(0, 1)).map(lambda a: a < density)


@st.composite
def grids(draw: st.DrawFn) -> tuple[Any, ...]:
    """A random grid and start and goal cell (endpoints may be blocked)."""
    width = draw(st.integers(2, 18))
    height = draw(st.integers(2, 18))
    blocked = draw(_blocked((height, width), draw(st.floats(0.0, 0.45))))
    cells = tuple(draw(st.integers(0, m - 1)) for m in (width, height) * 2)
    return (blocked, *cells)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    case=grids(),
    heuristic=st.sampled_from(list(Heuristic)),
    decrement=st.sampled_from([0.5, 0.3, 2.0]),
)
def test_solutions_within_epsilon_and_final_optimal(
    planner: ARAStarPlanner,
    case: tuple[NDArray[np.bool_], int, int, int, int],
    heuristic: Heuristic,
    decrement: float,
) -> None:
    blocked, sx, sy, gx, gy = case
    blocked = blocked.copy()
    blocked[sy, sx] = blocked[gy, gx] = False
    problem = Problem(Grid(blocked), (sx, sy), (gx, gy), heuristic=heuristic)
    optimum = oracle_cost(blocked, (sx, sy), (gx, gy))
    result = run(planner, problem, epsilon_decrement=decrement)
    if math.isinf(optimum):
        assert result.status is Status.NO_PATH
        assert len(result.path) == 0 and not result.solutions
        return
    check_guarantees(problem, result, optimum)
    # Unlimited budget: the search ends proven optimal, at epsilon 1.0 or by the bound.
    assert result.extras["bound"] == 1.0
    assert math.isclose(result.solutions[-1].cost, optimum, rel_tol=1e-12, abs_tol=1e-12)


def random_problem(seed: int, size: int = 60, density: float = 0.3) -> tuple[Problem, float]:
    rng = np.random.default_rng(seed)
    while True:
        blocked = rng.random((size, size)) < density
        start, goal = (1, 1), (size - 2, size - 2)
        blocked[1, 1] = blocked[size - 2, size - 2] = False
        optimum = oracle_cost(blocked, start, goal)
        if math.isfinite(optimum):
            return Problem(Grid(blocked), start, goal, heuristic=Heuristic.EUCLIDEAN), optimum


def test_schedule_ends_at_exactly_final_epsilon(planner: ARAStarPlanner) -> None:
    # A decrement that does not divide 1.5 evenly: the last pass is clamped to 1.0.
    seen_full_schedule = False
    for seed in range(6):
        problem, optimum = random_problem(seed)
        result = run(planner, problem, epsilon_decrement=0.4)
        check_guarantees(problem, result, optimum)
        epsilons = [round(s.epsilon, 9) for s in result.solutions]
        schedule = [2.5, 2.1, 1.7, 1.3, 1.0]
        assert epsilons == schedule[: len(epsilons)]
        # Stopping before 1.0 is only allowed when the bound already proves optimality.
        assert epsilons[-1] == 1.0 or result.extras["bound"] == 1.0
        seen_full_schedule |= epsilons == schedule
        assert math.isclose(result.solutions[-1].cost, optimum, rel_tol=1e-12)
    assert seen_full_schedule


def test_final_epsilon_above_one_keeps_its_bound(planner: ARAStarPlanner) -> None:
    problem, optimum = random_problem(3)
    result = run(planner, problem, initial_epsilon=3.0, final_epsilon=1.5)
    check_guarantees(problem, result, optimum)
    assert result.solutions[-1].epsilon >= 1.5
    assert result.extras["bound"] <= 1.5


def test_expansion_budget_returns_completed_passes_only(planner: ARAStarPlanner) -> None:
    problem, optimum = random_problem(1)
    full = run(planner, problem)
    first = full.solutions[0].expansions
    assert first > 1
    starved = run(planner, problem, Budget(max_expansions=first - 1))
    assert starved.status is Status.BUDGET_EXHAUSTED
    assert len(starved.path) == 0 and not starved.solutions
    one_pass = run(planner, problem, Budget(max_expansions=first))
    check_guarantees(problem, one_pass, optimum)
    assert one_pass.solutions[0].epsilon == 2.5
    prefix = [(s.epsilon, s.cost) for s in one_pass.solutions]
    assert prefix == [(s.epsilon, s.cost) for s in full.solutions[: len(prefix)]]
    assert one_pass.expansions <= first


def test_tiny_time_budget_still_returns_first_solution(planner: ARAStarPlanner) -> None:
    # The first pass fits in one slice, so it completes before the clock is read.
    problem, optimum = random_problem(2, size=40)
    result = run(planner, problem, Budget(time_limit_ms=1e-6))
    check_guarantees(problem, result, optimum)
    assert [s.epsilon for s in result.solutions] == [2.5]
    assert result.solutions[0].expansions < SLICE_EXPANSIONS


def test_tiny_time_budget_without_a_solution_is_budget_exhausted(planner: ARAStarPlanner) -> None:
    grid = serpentine(200, 200)
    problem = Problem(grid, (0, 0), (0, 199))
    full = run(planner, problem)
    assert full.solutions[0].expansions > SLICE_EXPANSIONS  # the first pass needs several slices
    result = run(planner, problem, Budget(time_limit_ms=1e-6))
    assert result.status is Status.BUDGET_EXHAUSTED
    assert len(result.path) == 0 and not result.solutions
    assert math.isnan(validate_path(problem, result))


def test_cancellation_stops_between_passes(planner: ARAStarPlanner) -> None:
    problem, optimum = random_problem(4)
    result = run(planner, problem, Budget(cancelled=lambda: True))
    check_guarantees(problem, result, optimum)
    assert len(result.solutions) == 1


def test_unreachable_goal_is_no_path(planner: ARAStarPlanner) -> None:
    blocked = np.zeros((30, 30), dtype=np.bool_)
    blocked[10:20, 10] = blocked[10:20, 19] = blocked[10, 10:20] = blocked[19, 10:20] = True
    problem = Problem(Grid(blocked), (0, 0), (15, 15))
    result = run(planner, problem)
    assert result.status is Status.NO_PATH
    assert not result.solutions and len(result.path) == 0
    validate_path(problem, result)  # the harness's flood fill confirms the claim
    assert result.expansions == int((~blocked).sum()) - 64  # the outside region, once each


def test_start_equals_goal(planner: ARAStarPlanner) -> None:
    problem = Problem(Grid.empty(5, 5), (2, 2), (2, 2))
    result = run(planner, problem)
    assert result.status is Status.FOUND
    assert result.path.tolist() == [[2, 2]]
    assert result.solutions[0].cost == 0.0 and result.extras["bound"] == 1.0


@pytest.mark.parametrize(
    "raw",
    [
        {"initial_epsilon": 0.9},
        {"epsilon_decrement": 0.0},
        {"final_epsilon": 0.5},
        {"initial_epsilon": 2.0, "final_epsilon": 3.0},
        {"w": 2.0},
    ],
    ids=["initial-below-1", "zero-decrement", "final-below-1", "final-above-initial", "unknown"],
)
def test_bad_params_are_typed_errors(planner: ARAStarPlanner, raw: dict[str, float]) -> None:
    with pytest.raises(BadParametersError):
        planner.parse_params(raw)


def test_weight_role_reaches_initial_epsilon(planner: ARAStarPlanner) -> None:
    # The declared role's name is accepted for its field: presets and --param say weight.
    assert planner.parse_params({"weight": 3.0}).initial_epsilon == 3.0
    with pytest.raises(BadParametersError):
        planner.parse_params({"weight": 0.5})


def test_registered_with_paper_defaults() -> None:
    registry = load_registry()
    planner = registry.get("arastar")
    assert planner.family is Family.ANYTIME
    defaults = planner.Params().model_dump()
    assert defaults == {"initial_epsilon": 2.5, "epsilon_decrement": 0.5, "final_epsilon": 1.0}


def test_harness_measures_it(planner: ARAStarPlanner) -> None:
    problem, optimum = random_problem(5)
    m = measure(planner, problem, repeats=2, optimal_cost=optimum).metrics
    assert m.suboptimality is not None and math.isclose(m.suboptimality, 1.0)
    assert m.memory_kb is not None and m.memory_kb > 0
    assert m.solutions and m.extras["bound"] == 1.0


@pytest.mark.movingai
@pytest.mark.parametrize("map_path", movingai_maps(), ids=lambda p: Path(p).stem)
def test_movingai_final_solution_optimal(
    movingai: Path, planner: ARAStarPlanner, map_path: Path
) -> None:
    grid = read_movingai_map(map_path)
    rows = [
        s
        for s in read_scenarios(map_path.with_name(map_path.name + ".scen"), grid)
        if grid.is_free(s.start) and grid.is_free(s.goal)
    ]
    for scenario in spread_over_buckets(rows, 6):
        problem = Problem(grid, scenario.start, scenario.goal)
        result = run(planner, problem)
        assert result.status is Status.FOUND
        final = result.solutions[-1].cost
        assert scenario.agrees(final), (scenario, result.solutions)
        check_guarantees(problem, result, final)  # final agrees with the oracle: it is the optimum

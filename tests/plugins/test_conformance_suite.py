"""The conformance suite itself: each check fails on a planner that breaks its rule,
and passes on honest planners of every family (positive controls built on A*)."""

from __future__ import annotations

import math
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
import pydantic
import pytest
from numba import njit

from gridpilot.plugins.builtin.astar import AStarPlanner
from gridpilot.plugins.capabilities import (
    Capabilities,
    Execution,
    ParamRole,
    SessionKind,
    role,
)
from gridpilot.plugins.conformance import (
    Check,
    check_names,
    checks_for,
    options_for,
    parametrize_with_checks,
    reference_cost,
)
from gridpilot.plugins.contract import (
    Budget,
    CellChange,
    Family,
    Planner,
    PlannerParams,
    PlanResult,
    Problem,
    Solution,
    Status,
)
from gridpilot.plugins.errors import UnsupportedChangeError, UnsupportedMovementError
from gridpilot.plugins.grid import Cell, Grid, Heuristic, Movement
from gridpilot.plugins.harness import path_cost
from gridpilot.plugins.kernels.best_first import best_first_search, plan_result
from gridpilot.plugins.kernels.space import SearchSpace

UNLIMITED = Budget()
COMMON = [
    "metadata",
    "params_defaults",
    "params_rejected",
    "declared_movements",
    "declared_heuristics",
    "declared_sessions",
    "declared_param_roles",
    "result_types",
    "legal_paths",
    "endpoints",
    "start_is_goal",
    "no_path_walled_off",
    "no_path_closed_room",
    "out_of_bounds_endpoints",
    "blocked_endpoints",
    "budget_max_expansions",
    "budget_time_limit",
    "concurrent_calls",
    "execution_process",
]


def _weighted(problem: Problem, budget: Budget, weight: float) -> PlanResult:
    space = SearchSpace.from_problem(problem)
    return plan_result(space, best_first_search(space, budget, weight=weight))


def _run(planner: Planner, name: str, **overrides: Any) -> None:
    (check,) = [c for c in checks_for(planner, **overrides) if c.name == name]
    check(planner)


# --- positive controls: honest planners of each family -----------------------------


class BoundedPlanner(Planner):
    name: ClassVar[str] = "ctl_bounded"
    version: ClassVar[str] = "1"
    family: ClassVar[Family] = Family.BOUNDED_SUBOPTIMAL
    description: ClassVar[str] = "weighted A*, bound = weight"

    class Params(PlannerParams):
        weight: float = pydantic.Field(
            default=3.0, ge=1.0, json_schema_extra=role(ParamRole.WEIGHT)
        )

    def plan(self, problem: Problem, params: Params, budget: Budget) -> PlanResult:
        problem.check()
        return _weighted(problem, budget, params.weight)


class AnytimePlanner(Planner):
    """Weighted A* rerun from scratch for each epsilon of a schedule."""

    name: ClassVar[str] = "ctl_anytime"
    version: ClassVar[str] = "1"
    family: ClassVar[Family] = Family.ANYTIME
    description: ClassVar[str] = "restarting weighted A*"

    class Params(PlannerParams):
        schedule: tuple[float, ...] = (2.5, 1.5, 1.0)

    def plan(self, problem: Problem, params: Params, budget: Budget) -> PlanResult:
        problem.check()
        solutions: list[Solution] = []
        best: PlanResult | None = None
        expansions = 0
        for eps in params.schedule:
            r = _weighted(problem, budget, eps)
            expansions += r.expansions
            if r.status is not Status.FOUND:
                if best is None:
                    return r
                break
            cost = path_cost(problem, r.path)
            if best is None or cost <= solutions[-1].cost:
                best = r
                solutions.append(Solution(eps, cost, 0.0, expansions))
        assert best is not None
        return PlanResult(
            Status.FOUND,
            best.path,
            expansions=expansions,
            solutions=tuple(solutions),
            extras={"bound": solutions[-1].epsilon},
        )


class RealTimePlanner(Planner):
    """A* cut into pieces of ``lookahead`` expansions: the trajectory is the A* path.

    Not a real real-time search; it only gives the real-time checks something honest
    to accept.
    """

    name: ClassVar[str] = "ctl_realtime"
    version: ClassVar[str] = "1"
    family: ClassVar[Family] = Family.REAL_TIME
    description: ClassVar[str] = "A* reported in lookahead-sized iterations"

    class Params(PlannerParams):
        lookahead: int = pydantic.Field(
            default=250, ge=1, json_schema_extra=role(ParamRole.LOOKAHEAD)
        )

    def plan(self, problem: Problem, params: Params, budget: Budget) -> PlanResult:
        problem.check()
        r = _weighted(problem, budget, 1.0)
        iterations = max(1, math.ceil(r.expansions / params.lookahead))
        most = min(r.expansions, params.lookahead)
        return PlanResult(
            r.status,
            r.path,
            expansions=r.expansions,
            lookahead_iterations=iterations if problem.start != problem.goal else 0,
            extras={"max_iteration_expansions": float(most), "max_iteration_ms": 0.0},
        )


class ScratchSession:
    """A session that replans from scratch: correct, though it reuses nothing."""

    def __init__(
        self, problem: Problem, ignore_changes: bool = False, refuse_moves: bool = False
    ) -> None:
        self._problem = self._first = problem
        self._ignore = ignore_changes
        self._refuse = refuse_moves
        self._replans = 0

    @property
    def problem(self) -> Problem:
        return self._problem

    def replan(
        self,
        changes: Sequence[CellChange] = (),
        start: Cell | None = None,
        budget: Budget = UNLIMITED,
    ) -> PlanResult:
        p = self._problem
        if self._refuse and start is not None and tuple(start) != p.start:
            raise UnsupportedChangeError("ctl", "this session's start is fixed")
        grid = p.grid.with_cells({c.cell: c.blocked for c in changes})
        self._problem = Problem(grid, start or p.start, p.goal, p.movement, p.heuristic)
        solve = self._problem
        if self._ignore:  # the stale variant keeps planning on the grid it started with
            solve = Problem(self._first.grid, solve.start, p.goal, p.movement, p.heuristic)
        if changes or start is not None:
            self._replans += 1
        r = _weighted(solve, budget, 1.0)
        return PlanResult(r.status, r.path, expansions=r.expansions, replans=self._replans)


class IncrementalPlanner(AStarPlanner):
    name: ClassVar[str] = "ctl_incremental"
    family: ClassVar[Family] = Family.INCREMENTAL
    capabilities: ClassVar[Capabilities] = Capabilities(session=SessionKind.MOVING_START)

    def open_session(self, problem: Problem, params: Any) -> ScratchSession:
        problem.check()
        return ScratchSession(problem)


class SlowPurePlanner(Planner):
    """Pure-Python Dijkstra that honours the clock: the suite's time checks accept it."""

    name: ClassVar[str] = "ctl_pure"
    version: ClassVar[str] = "1"
    family: ClassVar[Family] = Family.OPTIMAL
    description: ClassVar[str] = "pure-Python uniform-cost search"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        problem.check()
        deadline = budget.deadline_ns()
        for n in range(10**9):
            if budget.max_expansions is not None and n >= budget.max_expansions:
                return PlanResult(Status.BUDGET_EXHAUSTED, expansions=n)
            if deadline is not None and time.perf_counter_ns() > deadline:
                return PlanResult(Status.BUDGET_EXHAUSTED, expansions=n)
            if problem.grid.cells < 5000:
                return AStarPlanner().plan(problem, params, Budget())
            time.sleep(0.0005)  # a slow search of a big grid, one "expansion" at a time
        raise AssertionError("unreachable")


class GreedyPlanner(Planner):
    """Greedy best-first search (a huge weight): legal paths, no cost bound."""

    name: ClassVar[str] = "ctl_greedy"
    version: ClassVar[str] = "1"
    family: ClassVar[Family] = Family.UNBOUNDED
    description: ClassVar[str] = "greedy best-first search"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        self.check_problem(problem)
        return _weighted(problem, budget, 1e6)


class ThreadedPurePlanner(SlowPurePlanner):
    """Declares THREAD honestly: it sleeps (releasing the GIL) and polls the clock."""

    name: ClassVar[str] = "ctl_thread"
    capabilities: ClassVar[Capabilities] = Capabilities(execution=Execution.THREAD)


CONTROLS = [
    AStarPlanner,
    GreedyPlanner,
    ThreadedPurePlanner,
    BoundedPlanner,
    AnytimePlanner,
    RealTimePlanner,
    IncrementalPlanner,
    SlowPurePlanner,
]


@parametrize_with_checks(CONTROLS)
def test_honest_planners_pass(planner: Planner, check: Check) -> None:
    check(planner)


def test_family_chooses_checks() -> None:
    # A* declares Execution.THREAD (nogil kernels): the thread check replaces the
    # pickling one that COMMON's process planners get.
    threaded = [*COMMON[:-1], "execution_thread"]
    assert check_names(AStarPlanner) == [*threaded, "optimal_cost"]
    assert check_names(BoundedPlanner) == [*COMMON, "bounded_cost"]
    assert check_names(AnytimePlanner) == [*COMMON, "anytime_solutions"]
    assert check_names(RealTimePlanner) == [*COMMON, "real_time_trajectory"]
    assert check_names(IncrementalPlanner) == [*COMMON, "optimal_cost", "incremental_sessions"]
    assert check_names(GreedyPlanner) == COMMON
    # An override of the family re-derives the flags; single flags can be turned off.
    assert options_for(AStarPlanner, family=Family.ANYTIME).anytime
    assert "optimal_cost" not in check_names(AStarPlanner, optimal=False)


def test_reference_dijkstra_on_known_grids() -> None:
    squeeze = Grid(np.array([[0, 1], [1, 0]], dtype=np.bool_))
    assert reference_cost(squeeze, (0, 0), (1, 1), Movement.OCTILE) == math.inf
    assert reference_cost(squeeze, (0, 0), (1, 1), Movement.OCTILE_CORNER_CUTTING) == math.sqrt(2)
    assert reference_cost(squeeze, (0, 0), (1, 1), Movement.FOUR) == math.inf
    empty = Grid.empty(5, 3)
    assert reference_cost(empty, (0, 0), (4, 2), Movement.OCTILE) == pytest.approx(
        2 + 2 * math.sqrt(2)
    )
    assert reference_cost(empty, (0, 0), (4, 2), Movement.FOUR) == 6.0


# --- negative controls: each breaks one rule, and the matching check says so -------


class SuboptimalClaimsOptimal(AStarPlanner):
    name: ClassVar[str] = "bad_subopt"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        problem.check()
        return _weighted(problem, budget, 4.0)


class BoundTooTight(BoundedPlanner):
    name: ClassVar[str] = "bad_bound"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        r = super().plan(problem, params, budget)
        return PlanResult(r.status, r.path, expansions=r.expansions, extras={"bound": 1.0})


class IgnoresBudget(AStarPlanner):
    name: ClassVar[str] = "bad_budget"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        return super().plan(problem, params, Budget())


class IgnoresClock(SlowPurePlanner):
    name: ClassVar[str] = "bad_clock"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        return super().plan(problem, params, Budget(max_expansions=budget.max_expansions or 2000))


class SharedState(AStarPlanner):
    """Keeps the problem on the instance between two steps of a call."""

    name: ClassVar[str] = "bad_shared"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        problem.check()
        self.current = problem
        time.sleep(0.002)  # another thread's call overwrites self.current meanwhile
        return _weighted(self.current, budget, 1.0)


class NoEndpointCheck(AStarPlanner):
    name: ClassVar[str] = "bad_endpoints"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        if not problem.grid.in_bounds(problem.start) or not problem.grid.in_bounds(problem.goal):
            return PlanResult(Status.NO_PATH)
        return _weighted(problem, budget, 1.0)


class BudgetBeforeInput(AStarPlanner):
    name: ClassVar[str] = "bad_order"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        if budget.max_expansions == 0:
            return PlanResult(Status.BUDGET_EXHAUSTED)
        return super().plan(problem, params, budget)


class CutsCorners(AStarPlanner):
    name: ClassVar[str] = "bad_corners"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        problem.check()
        cutting = Problem(
            problem.grid, problem.start, problem.goal, Movement.OCTILE_CORNER_CUTTING
        )
        return _weighted(problem if problem.movement is Movement.FOUR else cutting, budget, 1.0)


class GivesUpEarly(AStarPlanner):
    name: ClassVar[str] = "bad_no_path"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        r = super().plan(problem, params, budget)
        return PlanResult(Status.NO_PATH) if r.expansions > 40 else r


class TwoCellStart(AStarPlanner):
    name: ClassVar[str] = "bad_start_goal"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        r = super().plan(problem, params, budget)
        if problem.start == problem.goal:
            return PlanResult(Status.FOUND, np.array([problem.start, problem.start]))
        return r


class LoopsForever(AStarPlanner):
    name: ClassVar[str] = "bad_loop"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        r = super().plan(problem, params, budget)
        if r.status is Status.NO_PATH and problem.grid.cells > 1000:
            threading.Event().wait(5.0)  # "never" returns, as far as a 1 s timeout knows
        return r


class LaxParams(AStarPlanner):
    name: ClassVar[str] = "bad_params"

    class Params(pydantic.BaseModel):
        model_config = pydantic.ConfigDict(extra="allow")


class FloatPath(AStarPlanner):
    name: ClassVar[str] = "bad_types"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        r = super().plan(problem, params, budget)
        return PlanResult(r.status, r.path.astype(np.float64), expansions=r.expansions)


class RisingEpsilon(AnytimePlanner):
    name: ClassVar[str] = "bad_anytime"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        r = super().plan(problem, params, budget)
        flipped = tuple(Solution(s.epsilon + i, s.cost, 0.0, 0) for i, s in enumerate(r.solutions))
        return PlanResult(r.status, r.path, solutions=flipped)


class OverLookahead(RealTimePlanner):
    name: ClassVar[str] = "bad_lookahead"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        r = super().plan(problem, params, budget)
        return PlanResult(r.status, r.path, expansions=r.expansions, lookahead_iterations=1)


class StaleSession(IncrementalPlanner):
    name: ClassVar[str] = "bad_session"

    def open_session(self, problem: Problem, params: Any) -> ScratchSession:
        return ScratchSession(problem, ignore_changes=True)


class HandlesUndeclaredMovement(AStarPlanner):
    name: ClassVar[str] = "bad_movements"
    capabilities: ClassVar[Capabilities] = Capabilities(movements=frozenset({Movement.OCTILE}))

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        problem.check()  # skips the declared-capability check
        return _weighted(problem, budget, 1.0)


class RefusesDeclaredMovement(AStarPlanner):
    name: ClassVar[str] = "bad_refusal"

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        if problem.movement is Movement.FOUR:
            raise UnsupportedMovementError(self.name, "four", ["octile"])
        return super().plan(problem, params, budget)


class HandlesUndeclaredHeuristic(HandlesUndeclaredMovement):
    name: ClassVar[str] = "bad_heuristics"
    capabilities: ClassVar[Capabilities] = Capabilities(heuristics=frozenset({Heuristic.OCTILE}))


class SessionsWhileNone(AStarPlanner):
    name: ClassVar[str] = "bad_undeclared_session"

    def open_session(self, problem: Problem, params: Any) -> ScratchSession:
        return ScratchSession(problem)


class IncrementalWithoutSessions(AStarPlanner):
    name: ClassVar[str] = "bad_incremental"
    family: ClassVar[Family] = Family.INCREMENTAL


class FixedStartMoves(IncrementalPlanner):
    name: ClassVar[str] = "bad_fixed_start"
    capabilities: ClassVar[Capabilities] = Capabilities(session=SessionKind.FIXED_START)


class MovingStartRefuses(IncrementalPlanner):
    name: ClassVar[str] = "bad_moving_start"

    def open_session(self, problem: Problem, params: Any) -> ScratchSession:
        return ScratchSession(problem, refuse_moves=True)


class FixedStartHonest(MovingStartRefuses):
    """Refuses start moves and says so: the positive control of fixed-start."""

    name: ClassVar[str] = "ctl_fixed_start"
    capabilities: ClassVar[Capabilities] = Capabilities(session=SessionKind.FIXED_START)


class DuplicateRoles(AStarPlanner):
    name: ClassVar[str] = "bad_roles"

    class Params(PlannerParams):
        a: float = pydantic.Field(1.0, json_schema_extra=role(ParamRole.WEIGHT))
        b: float = pydantic.Field(2.0, json_schema_extra=role(ParamRole.WEIGHT))


class UnknownRole(AStarPlanner):
    name: ClassVar[str] = "bad_role_name"

    class Params(PlannerParams):
        speed: float = pydantic.Field(1.0, json_schema_extra={"gridpilot_role": "speed"})


class TextRole(AStarPlanner):
    name: ClassVar[str] = "bad_role_type"

    class Params(PlannerParams):
        mode: str = pydantic.Field("fast", json_schema_extra=role(ParamRole.LOOKAHEAD))


class RealTimeWithoutRole(RealTimePlanner):
    name: ClassVar[str] = "bad_no_lookahead_role"

    class Params(PlannerParams):
        lookahead: int = 250


class HoldsTheGil(AStarPlanner):
    """Declares THREAD but computes in pure Python: other threads wait for the GIL."""

    name: ClassVar[str] = "bad_gil"
    capabilities: ClassVar[Capabilities] = Capabilities(execution=Execution.THREAD)

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        deadline = budget.deadline_ns()
        self.check_problem(problem)
        if problem.grid.cells > 5000:
            while deadline is None or time.perf_counter_ns() < deadline:
                sum(range(100))
            return PlanResult(Status.BUDGET_EXHAUSTED)
        return super().plan(problem, params, budget)


@njit(nogil=True)
def _spin_releasing(n: int) -> float:
    total = 0.0
    for i in range(n):
        total += (i % 7) * 0.5
    return total


@njit(nogil=False)
def _spin_holding(n: int) -> float:
    total = 0.0
    for i in range(n):
        total += (i % 7) * 0.5
    return total


class CompiledSlicesPlanner(AStarPlanner):
    """Declares THREAD; on big grids it runs compiled slices until its deadline."""

    name: ClassVar[str] = "ctl_nogil"
    capabilities: ClassVar[Capabilities] = Capabilities(execution=Execution.THREAD)

    @staticmethod
    def spin(n: int) -> float:
        return float(_spin_releasing(n))

    def plan(self, problem: Problem, params: Any, budget: Budget) -> PlanResult:
        deadline = budget.deadline_ns()
        self.check_problem(problem)
        if problem.grid.cells < 5000:
            return super().plan(problem, params, budget)
        while deadline is None or time.perf_counter_ns() < deadline:
            self.spin(1_000_000)  # one slice of compiled work, then the clock
        return PlanResult(Status.BUDGET_EXHAUSTED)


class CompiledSlicesHoldingGil(CompiledSlicesPlanner):
    """The same slices compiled without ``nogil``: the GIL stays held."""

    name: ClassVar[str] = "bad_compiled_gil"

    @staticmethod
    def spin(n: int) -> float:
        return float(_spin_holding(n))


def _unpicklable() -> Planner:
    class LocalPlanner(AStarPlanner):  # a worker process cannot import it
        name: ClassVar[str] = "bad_local"
        capabilities: ClassVar[Capabilities] = Capabilities(execution=Execution.PROCESS)

    return LocalPlanner()


@pytest.mark.parametrize(
    ("planner", "check", "message", "overrides"),
    [
        pytest.param(
            SuboptimalClaimsOptimal(), "optimal_cost", "but the optimum is", {}, id="optimal"
        ),
        pytest.param(BoundTooTight(), "bounded_cost", "exceeds bound", {}, id="bounded"),
        pytest.param(
            IgnoresBudget(), "budget_max_expansions", "over the limit", {}, id="expansions"
        ),
        pytest.param(IgnoresClock(), "budget_time_limit", "returned after", {}, id="clock"),
        pytest.param(SharedState(), "concurrent_calls", "concurrent", {}, id="threads"),
        pytest.param(
            NoEndpointCheck(), "out_of_bounds_endpoints", "OutOfBoundsError", {}, id="bounds"
        ),
        pytest.param(
            NoEndpointCheck(), "blocked_endpoints", "BlockedEndpointError", {}, id="blocked"
        ),
        pytest.param(BudgetBeforeInput(), "blocked_endpoints", "zero expansions", {}, id="order"),
        pytest.param(CutsCorners(), "legal_paths", "cuts a corner", {}, id="corners"),
        pytest.param(GivesUpEarly(), "endpoints", "goal reachable", {}, id="gives-up"),
        pytest.param(TwoCellStart(), "start_is_goal", "expected [", {}, id="start-goal"),
        pytest.param(
            LoopsForever(),
            "no_path_closed_room",
            "did not return",
            {"call_timeout_s": 1.0},
            id="hang",
        ),
        pytest.param(LaxParams(), "params_rejected", "was accepted", {}, id="params"),
        pytest.param(FloatPath(), "result_types", "integer type", {}, id="types"),
        pytest.param(RisingEpsilon(), "anytime_solutions", "epsilon rises", {}, id="anytime"),
        pytest.param(OverLookahead(), "real_time_trajectory", "exceed the lookahead", {}, id="rt"),
        pytest.param(
            HandlesUndeclaredMovement(), "declared_movements", "not declared", {}, id="movement"
        ),
        pytest.param(
            RefusesDeclaredMovement(), "declared_movements", "refused it", {}, id="refusal"
        ),
        pytest.param(
            HandlesUndeclaredHeuristic(), "declared_heuristics", "not declared", {}, id="heur"
        ),
        pytest.param(
            SessionsWhileNone(), "declared_sessions", "returned a session", {}, id="no-session"
        ),
        pytest.param(
            IncrementalWithoutSessions(), "declared_sessions", "promises", {}, id="incr-none"
        ),
        pytest.param(FixedStartMoves(), "declared_sessions", "moved the start", {}, id="fixed"),
        pytest.param(MovingStartRefuses(), "declared_sessions", "refused", {}, id="moving"),
        pytest.param(DuplicateRoles(), "declared_param_roles", "both claim", {}, id="dup-role"),
        pytest.param(UnknownRole(), "declared_param_roles", "unknown role", {}, id="role-name"),
        pytest.param(TextRole(), "declared_param_roles", "no number", {}, id="role-type"),
        pytest.param(
            RealTimeWithoutRole(), "declared_param_roles", "LOOKAHEAD", {}, id="role-missing"
        ),
        pytest.param(HoldsTheGil(), "execution_thread", "Execution.THREAD", {}, id="gil"),
        pytest.param(
            CompiledSlicesHoldingGil(), "execution_thread", "Execution.THREAD", {}, id="numba-gil"
        ),
        pytest.param(_unpicklable(), "execution_process", "cannot be pickled", {}, id="pickle"),
        pytest.param(
            StaleSession(),
            "incremental_sessions",
            "fresh reference|blocked cell",
            {},
            id="session",
        ),
    ],
)
def test_broken_planner_fails_its_check(
    planner: Planner, check: str, message: str, overrides: dict[str, Any]
) -> None:
    with pytest.raises(AssertionError, match=message.replace("[", r"\[")):
        _run(planner, check, **overrides)


@parametrize_with_checks([AStarPlanner], random_cases=2)
class TestSuiteOnATestClass:
    """The decorator parametrizes every method of a class, as in fsspec's test classes."""

    def test_check(self, planner: Planner, check: Check) -> None:
        check(planner)


def test_pytest_is_no_runtime_dependency() -> None:
    code = (
        "import sys, gridpilot.plugins.registry, gridpilot.plugins.harness\n"
        "import gridpilot.plugins.builtin.astar\n"
        "gridpilot.plugins.registry.load_registry(strict=True)\n"
        "assert 'pytest' not in sys.modules, 'pytest was imported'\n"
        "assert 'gridpilot.plugins.conformance' not in sys.modules, 'the suite was imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("check", ["declared_sessions", "incremental_sessions"])
def test_honest_fixed_start_session_passes(check: str) -> None:
    _run(FixedStartHonest(), check)


def test_compiled_nogil_slices_pass_the_thread_check() -> None:
    # The positive control for the speed work: numba nogil=True kernels in slices.
    _run(CompiledSlicesPlanner(), "execution_thread")

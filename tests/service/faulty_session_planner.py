"""A planner whose sessions fail on their second replan, for the session_lost test
(registered only by the tests, through the ``extra_planners`` setting)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

from gridpilot.plugins.capabilities import Capabilities, SessionKind
from gridpilot.plugins.contract import (
    Budget,
    CellChange,
    Family,
    Planner,
    PlannerSession,
    PlanResult,
    Problem,
)
from gridpilot.plugins.grid import Cell
from gridpilot.plugins.registry import default_registry


class _FailingSession:
    def __init__(self, problem: Problem) -> None:
        self._problem = problem
        self._calls = 0

    @property
    def problem(self) -> Problem:
        return self._problem

    def replan(
        self,
        changes: Sequence[CellChange] = (),
        start: Cell | None = None,
        budget: Budget = Budget(),  # noqa: B008 (frozen)
    ) -> PlanResult:
        self._calls += 1
        if self._calls > 1:
            raise RuntimeError("the search state is corrupt")
        astar = default_registry().get("astar")
        return astar.plan(self._problem, astar.Params(), budget)


class FaultySessionPlanner(Planner):
    name: ClassVar[str] = "faulty_session"
    version: ClassVar[str] = "0"
    family: ClassVar[Family] = Family.INCREMENTAL
    description: ClassVar[str] = "sessions fail on their second replan (test only)"
    capabilities: ClassVar[Capabilities] = Capabilities(session=SessionKind.MOVING_START)

    def plan(self, problem: Problem, params: Planner.Params, budget: Budget) -> PlanResult:
        astar = default_registry().get("astar")
        return astar.plan(problem, astar.Params(), budget)

    def open_session(self, problem: Problem, params: Planner.Params) -> PlannerSession:
        return _FailingSession(problem)

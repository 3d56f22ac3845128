"""A deliberately misbehaving planner for the backstop test: with ``stall_s > 0`` it
ignores its budget and sleeps (it is registered only by the tests, through the
``extra_planners`` setting)."""

from __future__ import annotations

import time
from typing import ClassVar

from gridpilot.plugins.contract import (
    Budget,
    Family,
    Planner,
    PlannerParams,
    PlanResult,
    Problem,
    Status,
)


class StallingPlanner(Planner):
    name: ClassVar[str] = "stalling"
    version: ClassVar[str] = "0"
    family: ClassVar[Family] = Family.OPTIMAL
    description: ClassVar[str] = "ignores its time limit (test only)"

    class Params(PlannerParams):
        stall_s: float = 0.0

    def plan(self, problem: Problem, params: Params, budget: Budget) -> PlanResult:
        problem.check()
        time.sleep(params.stall_s)
        return PlanResult(status=Status.BUDGET_EXHAUSTED)

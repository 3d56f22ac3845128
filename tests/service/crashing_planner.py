"""A planner that raises an arbitrary exception whose message holds a path of the
server's machine (registered only by the tests, through ``extra_planners``)."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from gridpilot.plugins.contract import Budget, Family, Planner, PlanResult, Problem

SECRET = str(Path(__file__).resolve())


class CrashingPlanner(Planner):
    name: ClassVar[str] = "crashing"
    version: ClassVar[str] = "0"
    family: ClassVar[Family] = Family.OPTIMAL
    description: ClassVar[str] = "raises a RuntimeError naming a file (test only)"

    def plan(self, problem: Problem, params: Planner.Params, budget: Budget) -> PlanResult:
        problem.check()
        raise RuntimeError(f"could not open {SECRET}")

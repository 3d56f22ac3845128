"""A* (Hart, Nilsson, Raphael 1968): optimal with an admissible, consistent heuristic."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

from gridpilot.plugins.capabilities import Capabilities, Execution
from gridpilot.plugins.contract import (
    Budget,
    Family,
    PlannerParams,
    PlanResult,
    Problem,
    Timed,
)
from gridpilot.plugins.errors import GridpilotError
from gridpilot.plugins.kernels.batch import BatchPlanner, plan_best_first_many
from gridpilot.plugins.kernels.best_first import plan_best_first

__all__ = ["AStarPlanner"]


class AStarPlanner(BatchPlanner):
    """A* over the padded grid with an indexed binary heap, ties broken toward low h.

    Parameters
    ----------
    None: A* takes no parameters; the heuristic comes with the problem.
    """

    name: ClassVar[str] = "astar"
    version: ClassVar[str] = "1.0.0"
    family: ClassVar[Family] = Family.OPTIMAL
    description: ClassVar[str] = "A*: optimal best-first search guided by the heuristic"
    capabilities: ClassVar[Capabilities] = Capabilities(execution=Execution.THREAD)

    Params = PlannerParams

    def plan(self, problem: Problem, params: PlannerParams, budget: Budget) -> PlanResult:
        return plan_best_first(self, problem, budget, weight=1.0)

    def _plan_batch(
        self, problems: Sequence[Problem], budget: Budget, deadline_ns: int | None
    ) -> list[Timed | GridpilotError]:
        return plan_best_first_many(self, problems, budget, deadline_ns, weight=1.0)

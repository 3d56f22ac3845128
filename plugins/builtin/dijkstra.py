"""Dijkstra's algorithm (1959): uniform-cost search, the heuristic-free reference."""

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

__all__ = ["DijkstraPlanner"]


class DijkstraPlanner(BatchPlanner):
    """Uniform-cost search from the start, stopping when the goal is popped.

    Parameters
    ----------
    None: Dijkstra ignores the problem's heuristic.
    """

    name: ClassVar[str] = "dijkstra"
    version: ClassVar[str] = "1.0.0"
    family: ClassVar[Family] = Family.OPTIMAL
    description: ClassVar[str] = "Dijkstra: uniform-cost search, no heuristic"
    capabilities: ClassVar[Capabilities] = Capabilities(execution=Execution.THREAD)

    Params = PlannerParams

    def plan(self, problem: Problem, params: PlannerParams, budget: Budget) -> PlanResult:
        return plan_best_first(self, problem, budget, weight=1.0, use_heuristic=False)

    def _plan_batch(
        self, problems: Sequence[Problem], budget: Budget, deadline_ns: int | None
    ) -> list[Timed | GridpilotError]:
        return plan_best_first_many(
            self, problems, budget, deadline_ns, weight=1.0, use_heuristic=False
        )

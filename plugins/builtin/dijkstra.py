"""Dijkstra's algorithm (1959): uniform-cost search, the heuristic-free reference."""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

from gridpilot.plugins.capabilities import Capabilities, Execution
from gridpilot.plugins.contract import (
    Budget,
    Family,
    Planner,
    PlannerParams,
    PlanResult,
    Problem,
    Timed,
)
from gridpilot.plugins.errors import GridpilotError
from gridpilot.plugins.kernels.batch import can_batch, plan_best_first_many
from gridpilot.plugins.kernels.best_first import plan_best_first

__all__ = ["DijkstraPlanner"]


class DijkstraPlanner(Planner[PlannerParams]):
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

    def plan_many(
        self,
        problems: Sequence[Problem],
        params: PlannerParams,
        budget: Budget,
        deadline_ns: int | None,
    ) -> list[Timed | GridpilotError]:
        """All queries in one compiled call when they share a grid (see
        :mod:`~gridpilot.plugins.kernels.batch`), else one plan() each."""
        if can_batch(problems, budget):
            return plan_best_first_many(
                self, problems, budget, deadline_ns, weight=1.0, use_heuristic=False
            )
        return super().plan_many(problems, params, budget, deadline_ns)

"""LSS-LRTA* (Koenig and Sun 2009): LRTA* with an A* lookahead and Dijkstra learning."""

from __future__ import annotations

from typing import ClassVar

from gridpilot.plugins.contract import Budget, Family, PlanResult, Problem
from gridpilot.plugins.kernels.realtime import LEARN_DIJKSTRA, LookaheadParams, plan_realtime
from gridpilot.plugins.kernels.realtime_agent import SteppingPlanner

__all__ = ["LRTAStarPlanner"]


class LRTAStarPlanner(SteppingPlanner):
    """Real-time search: A* lookahead, Dijkstra update of h over the closed states.

    Each iteration runs A* from the agent's cell for at most ``lookahead``
    expansions, sets the h of every expanded state to its cheapest estimated way out
    of the local search space (a Dijkstra sweep from the open list), and moves the
    agent along the A* tree to the open state with the smallest f. The returned
    path is the executed trajectory, revisits included.

    Parameters
    ----------
    lookahead : int
        Most expansions of one lookahead (250, as in the paper). The budget's time
        limit and cancellation are checked between iterations, so one iteration is
        the granularity of both.
    """

    name: ClassVar[str] = "lrtastar"
    version: ClassVar[str] = "1.0.0"
    family: ClassVar[Family] = Family.REAL_TIME
    rule: ClassVar[int] = LEARN_DIJKSTRA
    description: ClassVar[str] = "LSS-LRTA*: real-time search, A* lookahead, Dijkstra learning"

    class Params(LookaheadParams):
        pass

    def plan(self, problem: Problem, params: Params, budget: Budget) -> PlanResult:
        return plan_realtime(problem, budget, rule=LEARN_DIJKSTRA, lookahead=params.lookahead)

"""RTAA* (Koenig and Likhachev 2006): real-time adaptive A*."""

from __future__ import annotations

from typing import ClassVar

from gridpilot.plugins.contract import Budget, Family, PlanResult, Problem
from gridpilot.plugins.kernels.realtime import LEARN_RTAA, LookaheadParams, plan_realtime
from gridpilot.plugins.kernels.realtime_agent import SteppingPlanner

__all__ = ["RTAAStarPlanner"]


class RTAAStarPlanner(SteppingPlanner):
    """Real-time search: A* lookahead, then ``h(s) := f(s_best) - g(s)`` on closed states.

    Each iteration runs A* from the agent's cell for at most ``lookahead``
    expansions; ``s_best`` is the open state with the smallest f (the goal, if it
    became the best open state). Every expanded state learns
    ``h(s) = g(s_best) + h(s_best) - g(s)`` and the agent moves along the A* tree to
    ``s_best``. The returned path is the executed trajectory, revisits included.

    Parameters
    ----------
    lookahead : int
        Most expansions of one lookahead (250, as in the paper). The budget's time
        limit and cancellation are checked between iterations, so one iteration is
        the granularity of both.
    """

    name: ClassVar[str] = "rtaastar"
    version: ClassVar[str] = "1.0.0"
    family: ClassVar[Family] = Family.REAL_TIME
    rule: ClassVar[int] = LEARN_RTAA
    description: ClassVar[str] = "RTAA*: real-time adaptive A*, A* lookahead, f-based learning"

    class Params(LookaheadParams):
        pass

    def plan(self, problem: Problem, params: Params, budget: Budget) -> PlanResult:
        return plan_realtime(problem, budget, rule=LEARN_RTAA, lookahead=params.lookahead)

"""RTAA* (Koenig and Likhachev 2006): real-time adaptive A*."""

from __future__ import annotations

from typing import ClassVar

import pydantic

from plugins.contract import Budget, Family, Planner, PlanResult, Problem
from plugins.kernels.realtime import LEARN_RTAA, realtime_search
from plugins.kernels.space import SearchSpace

__all__ = ["RTAAStarPlanner"]


class RTAAStarPlanner(Planner):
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
    description: ClassVar[str] = "RTAA*: real-time adaptive A*, A* lookahead, f-based learning"

    class Params(Planner.Params):
        lookahead: int = pydantic.Field(
            250, ge=1, le=1_000_000, description="most A* expansions per lookahead iteration"
        )

    def plan(self, problem: Problem, params: Params, budget: Budget) -> PlanResult:
        deadline = budget.deadline_ns()  # the limit counts from the call, setup included
        problem.check()
        space = SearchSpace.from_problem(problem)
        return realtime_search(
            space, rule=LEARN_RTAA, lookahead=params.lookahead, budget=budget, deadline_ns=deadline
        )

"""LPA*, Lifelong Planning A* (Koenig, Likhachev and Furcy 2004), with sessions."""

from __future__ import annotations

from typing import ClassVar

from gridpilot.plugins.capabilities import Capabilities, Execution, SessionKind
from gridpilot.plugins.contract import Budget, Family, Planner, PlannerParams, PlanResult, Problem
from gridpilot.plugins.kernels.incremental import IncrementalSession

__all__ = ["LPAStarPlanner"]


class LPAStarPlanner(Planner[PlannerParams]):
    """LPA*: a forward incremental search from a fixed start to the goal.

    Keys are ``[min(g, rhs) + h(s, goal); min(g, rhs)]``; ComputeShortestPath runs
    while ``TopKey < Key(goal)`` or ``rhs(goal) != g(goal)``; the path is traced back
    from the goal by ``argmin over predecessors s' of g(s') + c(s', s)``. A session
    (:meth:`open_session`) accepts cell changes and replans from the kept state;
    the start is the root of the search and cannot move (a different start raises
    :class:`gridpilot.plugins.errors.UnsupportedChangeError`).

    Parameters
    ----------
    None: the heuristic and the movement model come with the problem.
    """

    name: ClassVar[str] = "lpastar"
    version: ClassVar[str] = "1.0.0"
    family: ClassVar[Family] = Family.INCREMENTAL
    description: ClassVar[str] = "LPA*: incremental forward A*, replans after cell changes"
    capabilities: ClassVar[Capabilities] = Capabilities(
        execution=Execution.THREAD, session=SessionKind.FIXED_START
    )

    Params = PlannerParams

    def open_session(self, problem: Problem, params: PlannerParams) -> IncrementalSession:
        """A session rooted at the start; its first ``replan()`` is the initial search."""
        self.check_problem(problem)
        return IncrementalSession(problem, planner=self.name, backward=False)

    def plan(self, problem: Problem, params: PlannerParams, budget: Budget) -> PlanResult:
        deadline = budget.deadline_ns()  # the limit counts from the call, setup included
        return self.open_session(problem, params).replan(budget=budget, deadline_ns=deadline)

"""D* Lite (Koenig and Likhachev 2002), the optimized version, with incremental sessions."""

from __future__ import annotations

from typing import ClassVar

from gridpilot.plugins.capabilities import Capabilities, Execution, SessionKind
from gridpilot.plugins.contract import Budget, Family, Planner, PlannerParams, PlanResult, Problem
from gridpilot.plugins.kernels.incremental import IncrementalSession

__all__ = ["DStarLitePlanner"]


class DStarLitePlanner(Planner[PlannerParams]):
    """D* Lite: a backward incremental search from the goal toward the (moving) start.

    Keys are ``[min(g, rhs) + h(s_start, s) + km; min(g, rhs)]``; ComputeShortestPath
    runs while ``TopKey < Key(s_start)`` or ``rhs(s_start) > g(s_start)``; the path
    follows ``argmin over s' of c(s, s') + g(s')`` from the start. A session
    (:meth:`open_session`) accepts cell changes and a moved start (``km`` grows by
    ``h(s_last, s_start)``) and replans from the kept ``g``/``rhs`` state.

    Parameters
    ----------
    None: the heuristic and the movement model come with the problem.
    """

    name: ClassVar[str] = "dstar_lite"
    version: ClassVar[str] = "1.0.0"
    family: ClassVar[Family] = Family.INCREMENTAL
    description: ClassVar[str] = (
        "D* Lite: incremental backward search, replans after cell changes and start moves"
    )
    capabilities: ClassVar[Capabilities] = Capabilities(
        execution=Execution.THREAD, session=SessionKind.MOVING_START
    )

    Params = PlannerParams

    def open_session(self, problem: Problem, params: PlannerParams) -> IncrementalSession:
        """A session rooted at the goal; its first ``replan()`` is the initial search."""
        self.check_problem(problem)
        return IncrementalSession(problem, planner=self.name, backward=True)

    def plan(self, problem: Problem, params: PlannerParams, budget: Budget) -> PlanResult:
        deadline = budget.deadline_ns()  # the limit counts from the call, setup included
        return self.open_session(problem, params).replan(budget=budget, deadline_ns=deadline)

"""D* (Stentz 1994), in its Focussed form (Stentz 1995): incremental backward search."""

from __future__ import annotations

from typing import ClassVar

import pydantic

from gridpilot.plugins.capabilities import Capabilities, Execution, SessionKind
from gridpilot.plugins.contract import Budget, Family, Planner, PlannerParams, PlanResult, Problem
from gridpilot.plugins.kernels.dstar import DStarSession

__all__ = ["DStarParams", "DStarPlanner"]


class DStarParams(PlannerParams):
    """Whether D* focusses its search on the robot."""

    focussed: bool = pydantic.Field(
        default=True,
        description="focus the search on the robot with the heuristic (Focussed D*)",
    )


class DStarPlanner(Planner[DStarParams]):
    """Focussed D*: a backward search from the goal that repairs itself as cells change.

    Each state holds ``h`` (cost to the goal along its back-pointer), ``k`` (its
    smallest ``h`` since it was queued) and a NEW/OPEN/CLOSED tag; PROCESS-STATE
    spreads RAISE (cost went up) and LOWER (cost settled or went down) waves, ordered
    by ``k`` plus the heuristic toward the robot plus the accumulated bias ``d_curr``.
    A session (:meth:`open_session`) takes cell changes (MODIFY-COST on every
    affected edge) and a moved robot (new focus, bias grows) and replans from the
    kept state. ``plan`` is a session's first search: its path is optimal.

    Parameters
    ----------
    focussed
        Bias the search toward the robot with the problem's heuristic (Focussed D*,
        the default). ``False`` runs the unfocussed D* of 1994, a Dijkstra wave from
        the goal that stops once the start is settled.
    """

    name: ClassVar[str] = "dstar"
    version: ClassVar[str] = "1.0.0"
    family: ClassVar[Family] = Family.INCREMENTAL
    description: ClassVar[str] = (
        "Focussed D*: incremental backward search, replans after cell changes and robot moves"
    )
    capabilities: ClassVar[Capabilities] = Capabilities(
        execution=Execution.THREAD, session=SessionKind.MOVING_START
    )

    Params = DStarParams

    def plan(self, problem: Problem, params: DStarParams, budget: Budget) -> PlanResult:
        deadline = budget.deadline_ns()  # the limit counts from the call, setup included
        return self.open_session(problem, params).replan(budget=budget, deadline_ns=deadline)

    def open_session(self, problem: Problem, params: DStarParams) -> DStarSession:
        """A session whose first ``replan()`` is the initial search (``replans == 0``)."""
        self.check_problem(problem)
        return DStarSession(problem, planner=self.name, focussed=params.focussed)

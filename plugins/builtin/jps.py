"""Jump Point Search (Harabor & Grastien) for 8-connected grids without corner cutting."""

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
from gridpilot.plugins.grid import Movement
from gridpilot.plugins.kernels.batch import BatchPlanner, plan_jps_many
from gridpilot.plugins.kernels.jps import plan_jps

__all__ = ["JPSPlanner"]


class JPSPlanner(BatchPlanner):
    """Jump Point Search: A* over jump points, optimal, with a cell-by-cell path.

    Symmetric paths are pruned by the canonical (diagonal-first) ordering; the rules
    used are those for the no-corner-cutting model (see :mod:`gridpilot.plugins.kernels.jps`).
    Only the default movement model is supported, as :attr:`capabilities`
    says; any other raises :class:`~gridpilot.plugins.errors.UnsupportedMovementError` before
    any search.

    ``expansions`` counts expanded jump points; ``extras['scanned']`` the cells the
    jumps stepped over (JPS's real work).

    Parameters
    ----------
    None: the heuristic comes with the problem.
    """

    name: ClassVar[str] = "jps"
    version: ClassVar[str] = "1.0.0"
    family: ClassVar[Family] = Family.OPTIMAL
    description: ClassVar[str] = "JPS: jump point search, optimal A* without symmetric paths"
    #: The no-corner-cutting, 8-connected model only: the jump rules are its rules.
    capabilities: ClassVar[Capabilities] = Capabilities(
        execution=Execution.THREAD, movements=frozenset({Movement.OCTILE})
    )

    Params = PlannerParams

    def plan(self, problem: Problem, params: PlannerParams, budget: Budget) -> PlanResult:
        return plan_jps(self, problem, budget)

    def _plan_batch(
        self, problems: Sequence[Problem], budget: Budget, deadline_ns: int | None
    ) -> list[Timed | GridpilotError]:
        return plan_jps_many(self, problems, budget, deadline_ns)

"""Weighted A* in plain Python: a complete gridpilot planner plugin in one module.

With a consistent heuristic and weight ``w``, weighted A* without re-expansions
returns a path costing at most ``w`` times the optimum, so the planner's family is
``bounded-suboptimal`` and it reports that bound in ``extras["bound"]``.
"""

from __future__ import annotations

import heapq
import math
import time
from typing import ClassVar

import numpy as np
import pydantic
from gridpilot.plugins.capabilities import Capabilities, Execution, ParamRole, SessionKind, role
from gridpilot.plugins.contract import (
    Budget,
    Family,
    Planner,
    PlannerParams,
    PlanResult,
    Problem,
    Status,
)
from gridpilot.plugins.grid import Cell, Heuristic, Movement

__all__ = ["WeightedAStarParams", "WeightedAStarPlanner"]

SQRT2 = math.sqrt(2.0)
STRAIGHT = ((1, 0), (-1, 0), (0, 1), (0, -1))
DIAGONAL = ((1, 1), (1, -1), (-1, 1), (-1, -1))
#: Expansions between two looks at the clock and the cancellation callback.
CHECK_EVERY = 256


class WeightedAStarParams(PlannerParams):
    """The planner's parameters; ``weight`` declares the role the host reads as the bound."""

    weight: float = pydantic.Field(
        default=2.0, ge=1.0, le=100.0, json_schema_extra=role(ParamRole.WEIGHT)
    )


class WeightedAStarPlanner(Planner[WeightedAStarParams]):
    """Weighted A*: best-first on ``g + weight * h``, each state expanded once.

    Parameters
    ----------
    weight
        Inflation of the heuristic, at least 1; 1 is plain (optimal) A*.
    """

    name: ClassVar[str] = "template_wastar"
    version: ClassVar[str] = "0.1.0"
    family: ClassVar[Family] = Family.BOUNDED_SUBOPTIMAL
    description: ClassVar[str] = "Weighted A* in plain Python (template plugin)"
    # Pure Python holds the GIL while it searches: the service runs it in a worker.
    capabilities: ClassVar[Capabilities] = Capabilities(
        movements=frozenset(Movement),
        heuristics=frozenset(Heuristic),
        session=SessionKind.NONE,
        execution=Execution.PROCESS,
    )
    Params = WeightedAStarParams

    def plan(self, problem: Problem, params: WeightedAStarParams, budget: Budget) -> PlanResult:
        deadline = budget.deadline_ns()
        self.check_problem(problem)  # typed errors before any search
        limit = budget.max_expansions
        blocked: list[list[bool]] = problem.grid.blocked.tolist()
        width, height = problem.grid.width, problem.grid.height
        goal, distance, weight = problem.goal, problem.heuristic.distance, params.weight
        moves = [(dx, dy, 1.0) for dx, dy in STRAIGHT]
        if problem.movement is not Movement.FOUR:
            moves += [(dx, dy, SQRT2) for dx, dy in DIAGONAL]
        corner_rule = problem.movement is Movement.OCTILE

        # All search state is local to this call: one instance serves many threads.
        g: dict[Cell, float] = {problem.start: 0.0}
        parent: dict[Cell, Cell] = {}
        closed: set[Cell] = set()
        h0 = distance(problem.start, goal)
        open_list: list[tuple[float, float, Cell]] = [(weight * h0, h0, problem.start)]
        expansions = generated = peak_open = 0

        def result(status: Status, path: list[Cell] | None = None) -> PlanResult:
            return PlanResult(
                status=status,
                path=np.array(path, dtype=np.int64) if path else np.zeros((0, 2), np.int64),
                expansions=expansions,
                generated=generated,
                touched=len(g),
                peak_open=peak_open,
                extras={"bound": weight},
            )

        while open_list:
            _, _, cell = heapq.heappop(open_list)
            if cell in closed:
                continue  # a stale entry: the cell was reached more cheaply since
            if cell == goal:
                path = [cell]
                while path[-1] in parent:
                    path.append(parent[path[-1]])
                return result(Status.FOUND, path[::-1])
            if limit is not None and expansions >= limit:
                return result(Status.BUDGET_EXHAUSTED)
            if expansions % CHECK_EVERY == 0 and expansions and self._stop(budget, deadline):
                return result(Status.BUDGET_EXHAUSTED)
            closed.add(cell)
            expansions += 1
            x, y = cell
            for dx, dy, cost in moves:
                nx, ny = x + dx, y + dy
                if not (0 <= nx < width and 0 <= ny < height) or blocked[ny][nx]:
                    continue
                if corner_rule and dx and dy and (blocked[y][nx] or blocked[ny][x]):
                    continue  # no corner cutting: both side cells must be free
                nxt = (nx, ny)
                new_g = g[cell] + cost
                if nxt in closed or new_g >= g.get(nxt, math.inf):
                    continue
                g[nxt] = new_g
                parent[nxt] = cell
                h = distance(nxt, goal)
                heapq.heappush(open_list, (new_g + weight * h, h, nxt))
                generated += 1
            peak_open = max(peak_open, len(open_list))
        return result(Status.NO_PATH)

    @staticmethod
    def _stop(budget: Budget, deadline: int | None) -> bool:
        if deadline is not None and time.perf_counter_ns() >= deadline:
            return True
        return budget.cancelled is not None and budget.cancelled()

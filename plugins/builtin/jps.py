"""Jump Point Search (Harabor & Grastien) for 8-connected grids without corner cutting."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from gridpilot.plugins.capabilities import Capabilities, Execution
from gridpilot.plugins.contract import Budget, Family, Planner, PlanResult, Problem, Status
from gridpilot.plugins.errors import UnsupportedMovementError
from gridpilot.plugins.grid import Movement
from gridpilot.plugins.kernels.heap import ABSENT, heap_push
from gridpilot.plugins.kernels.jps import count_jump_path, fill_jump_path, jps_search
from gridpilot.plugins.kernels.slicing import BUDGET, FOUND, run_in_slices
from gridpilot.plugins.kernels.space import SearchSpace, heuristic

__all__ = ["JPSPlanner"]


class JPSPlanner(Planner):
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

    class Params(Planner.Params):
        pass

    def plan(self, problem: Problem, params: Params, budget: Budget) -> PlanResult:
        deadline = budget.deadline_ns()  # the limit counts from the call, setup included
        if problem.movement not in self.capabilities.movements:
            raise UnsupportedMovementError(
                self.name,
                str(problem.movement),
                sorted(str(m) for m in self.capabilities.movements),
            )
        problem.check()
        space = SearchSpace.from_problem(problem)
        n = space.size
        # Per-node state (see plugins.kernels.jps): only ``slot_of`` is per cell and
        # initialised (np.zeros: pages zeroed lazily by the OS); the node arrays are
        # filled densely by the kernel, so a search writes few pages.
        slot_of = np.zeros(n, dtype=np.int32)
        cell = np.empty(n, dtype=np.int32)
        g = np.empty(n, dtype=np.float64)
        parent = np.empty(n, dtype=np.int32)
        k1 = np.empty(n, dtype=np.float64)
        k2 = np.empty(n, dtype=np.float64)
        items = np.empty(n, dtype=np.int32)
        pos = np.empty(n, dtype=np.int32)
        heap_size = np.zeros(1, dtype=np.int64)
        # expansions, generated, peak open, scanned, nodes (= cells touched)
        counters = np.zeros(5, dtype=np.int64)
        wp, goal, hkind = space.wp, space.goal, space.hkind
        slot_of[space.start] = 1  # node 0: the start
        cell[0] = space.start
        g[0] = 0.0
        parent[0] = -1
        h0 = heuristic(space.start, goal, wp, hkind)
        heap_size[0] = heap_push(k1, k2, items, pos, 0, 0, h0, h0, ABSENT)
        counters[1] = counters[2] = counters[4] = 1

        def step(limit: int) -> int:
            return int(
                jps_search(
                    space.free, wp, goal, hkind,
                    slot_of, cell, g, parent, k1, k2, items, pos, heap_size, counters, limit,
                )
            )  # fmt: skip

        code = run_in_slices(step, lambda: int(counters[0]), budget, deadline)
        path = np.zeros((0, 2), dtype=np.int64)
        if code == FOUND:
            status = Status.FOUND
            node = int(slot_of[goal]) - 1
            path = np.empty((count_jump_path(parent, cell, node, wp), 2), dtype=np.int64)
            fill_jump_path(parent, cell, node, wp, path)
        elif code == BUDGET:
            status = Status.BUDGET_EXHAUSTED
        else:
            status = Status.NO_PATH
        return PlanResult(
            status=status,
            path=path,
            expansions=int(counters[0]),
            generated=int(counters[1]),
            touched=int(counters[4]),
            peak_open=int(counters[2]),
            extras={"scanned": float(counters[3])},
        )

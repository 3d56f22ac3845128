"""Best-first search (A*, weighted A*, Dijkstra) over a :class:`SearchSpace`.

Keys are ``(g + weight * h, h)``: among equal f the deeper state goes first, which
on grids with many equal-f ties saves most of the expansions. With a consistent
heuristic a state is final when popped, so each state is expanded at most once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from plugins.contract import Budget, PlanResult, Status
from plugins.kernels.heap import heap_arrays, heap_pop, heap_push
from plugins.kernels.slicing import BUDGET, EXHAUSTED, FOUND, PAUSED, run_in_slices
from plugins.kernels.space import SearchSpace, heuristic

__all__ = ["BestFirstOutcome", "best_first_search", "plan_result", "status_of"]

CLOSED = 1


@njit(cache=True)
def _best_first_kernel(
    free, offsets, costs, side_a, side_b, wp, goal, hkind, weight,
    g, parent, state, k1, k2, items, pos, heap_size, counters, limit,
):  # fmt: skip
    size = heap_size[0]
    done = 0
    n_moves = offsets.shape[0]
    while size > 0:
        if done >= limit:
            heap_size[0] = size
            return PAUSED
        p, size = heap_pop(k1, k2, items, pos, size)
        if p == goal:
            heap_size[0] = size
            return FOUND
        state[p] = CLOSED
        done += 1
        counters[0] += 1
        gp = g[p]
        for k in range(n_moves):
            q = p + offsets[k]
            if free[q] == 0 or free[p + side_a[k]] == 0 or free[p + side_b[k]] == 0:
                continue
            if state[q] == CLOSED:
                continue
            gq = gp + costs[k]
            if gq < g[q]:
                g[q] = gq
                parent[q] = p
                h = heuristic(q, goal, wp, hkind)
                size = heap_push(k1, k2, items, pos, size, q, gq + weight * h, h)
                counters[1] += 1
                if size > counters[2]:
                    counters[2] = size
    heap_size[0] = size
    return EXHAUSTED


@dataclass(frozen=True, slots=True)
class BestFirstOutcome:
    """Where a best-first search ended: a slicing code and its arrays."""

    code: int
    g: NDArray[np.float64]
    parent: NDArray[np.int32]
    expansions: int
    generated: int
    peak_open: int
    touched: int


def best_first_search(
    space: SearchSpace, budget: Budget, *, weight: float, use_heuristic: bool = True
) -> BestFirstOutcome:
    """Search from ``space.start`` to ``space.goal`` within ``budget``."""
    n = space.size
    g = np.full(n, np.inf, dtype=np.float64)
    parent = np.full(n, -1, dtype=np.int32)
    state = np.zeros(n, dtype=np.uint8)
    k1, k2, items, pos = heap_arrays(n, n)
    heap_size = np.zeros(1, dtype=np.int64)
    counters = np.zeros(3, dtype=np.int64)  # expansions, generated, peak open
    hkind = space.hkind if use_heuristic else 0
    g[space.start] = 0.0
    h0 = heuristic(space.start, space.goal, space.wp, hkind)
    heap_size[0] = heap_push(k1, k2, items, pos, 0, space.start, weight * h0, h0)
    counters[1] = counters[2] = 1

    def step(limit: int) -> int:
        return int(
            _best_first_kernel(
                space.free, space.offsets, space.costs, space.side_a, space.side_b,
                space.wp, space.goal, hkind, weight,
                g, parent, state, k1, k2, items, pos, heap_size, counters, limit,
            )
        )  # fmt: skip

    code = run_in_slices(step, lambda: int(counters[0]), budget)
    return BestFirstOutcome(
        code=code,
        g=g,
        parent=parent,
        expansions=int(counters[0]),
        generated=int(counters[1]),
        peak_open=int(counters[2]),
        touched=int(np.count_nonzero(np.isfinite(g))),
    )



def status_of(code: int) -> Status:
    """The contract status for a slicing code."""
    return {FOUND: Status.FOUND, EXHAUSTED: Status.NO_PATH, BUDGET: Status.BUDGET_EXHAUSTED}[code]


def plan_result(space: SearchSpace, outcome: BestFirstOutcome) -> PlanResult:
    """Shape a best-first outcome as a :class:`PlanResult`."""
    status = status_of(outcome.code)
    kwargs = {}
    if status is Status.FOUND:
        kwargs["path"] = space.path(outcome.parent, space.goal)
    return PlanResult(
        status=status,
        expansions=outcome.expansions,
        generated=outcome.generated,
        touched=outcome.touched,
        peak_open=outcome.peak_open,
        **kwargs,
    )

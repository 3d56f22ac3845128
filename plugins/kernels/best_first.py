"""Best-first search (A*, weighted A*, Dijkstra) over a :class:`SearchSpace`.

Keys are ``(g + weight * h, h)``: among equal f the deeper state goes first, which
on grids with many equal-f ties saves most of the expansions. With a consistent
heuristic a state is final when popped, so each state is expanded at most once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.contract import Budget, Planner, PlanResult, Problem
from gridpilot.plugins.grid import SQRT2
from gridpilot.plugins.kernels import workspace
from gridpilot.plugins.kernels.heap import ABSENT, heap_arrays, heap_lower, heap_pop, heap_push
from gridpilot.plugins.kernels.slicing import (
    EXHAUSTED,
    EXPANSIONS,
    FOUND,
    PAUSED,
    TOUCHED,
    new_counters,
    run_in_slices,
    search_result,
)
from gridpilot.plugins.kernels.space import (
    H_ZERO,
    MODE_FOUR,
    MODE_OCTILE,
    STEP_DX,
    STEP_DY,
    STRAIGHT_SIDES,
    SearchSpace,
    heuristic,
    heuristic_xy,
    movement_mode,
)

__all__ = [
    "KIND",
    "Arrays",
    "BestFirstOutcome",
    "best_first_search",
    "plan_best_first",
    "plan_result",
]

#: ``pos[p]`` says what a state is: ``UNSEEN`` (the heap's ``ABSENT``, 0, so
#: ``np.zeros`` initialises it without touching memory), ``CLOSED``, or the heap's
#: ``slot + 1`` while it is on the open list. ``g`` and ``parent`` are only
#: written, and only read, where ``pos != 0``, so they need no O(n) initialisation
#: either.
UNSEEN = ABSENT
CLOSED = -1
U8 = NDArray[np.uint8]
I32 = NDArray[np.int32]
I64 = NDArray[np.int64]
F64 = NDArray[np.float64]


@njit(cache=True, nogil=True)
def _best_first_kernel(
    free: U8, wp: int, mode: int, goal: int, hkind: int, weight: float,
    dxs: I64, dys: I64, sides: I64, g: F64, parent: I32,
    k1: F64, k2: F64, items: I32, pos: I32, seen: I32, heap_size: I64, counters: I64,
    limit: int,
) -> int:  # fmt: skip
    # One compiled function: the heap's functions are inline="always" (heap.py says
    # what keeps them as fast as the loops written out). Straight moves need no side
    # check, and a diagonal's side cells are straight neighbours already read (kept
    # as bits), so each cell is read once.
    size = heap_size[0]
    expansions = counters[0]
    generated = counters[1]
    peak = counters[2]
    touched = counters[3]
    gx = goal % wp
    gy = goal // wp
    n_moves = 4 if mode == MODE_FOUR else 8
    record = seen.shape[0]  # 0: a set used once, whose touched states need no list
    done = 0
    code = EXHAUSTED
    while size > 0:
        if done >= limit:
            code = PAUSED
            break
        p = items[0]
        if p == goal:
            code = FOUND
            break
        _, size = heap_pop(k1, k2, items, pos, size)
        pos[p] = CLOSED
        done += 1
        expansions += 1
        px = p % wp
        py = p // wp
        gp = g[p]
        straight = 0
        for k in range(n_moves):
            dx = dxs[k]
            dy = dys[k]
            q = p + dy * wp + dx
            if k < 4:
                if free[q] == 0:
                    continue
                straight |= 1 << k
                gq = gp + 1.0
            else:
                if free[q] == 0:
                    continue
                if mode == MODE_OCTILE and (straight & sides[k]) != sides[k]:
                    continue
                gq = gp + SQRT2
            pq = pos[q]
            if pq == CLOSED or (pq != UNSEEN and gq >= g[q]):
                continue
            g[q] = gq
            parent[q] = p
            # From coordinates, not flat indices: no integer division per state.
            h = heuristic_xy(px + dx - gx, py + dy - gy, hkind)
            f = gq + weight * h
            if pq == UNSEEN:
                if touched < record:
                    seen[touched] = q
                touched += 1
            # g only drops, h is fixed: the key of a queued state only drops.
            size = heap_lower(k1, k2, items, pos, size, q, f, h, pq)
            generated += 1
        if size > peak:
            peak = size
    heap_size[0] = size
    counters[0] = expansions
    counters[1] = generated
    counters[2] = peak
    counters[3] = touched
    return code


@njit(cache=True, nogil=True, inline="always")
def _begin(
    start: int, goal: int, wp: int, hkind: int, weight: float, g: F64, parent: I32,
    k1: F64, k2: F64, items: I32, pos: I32, seen: I32, heap_size: I64, counters: I64,
) -> None:  # fmt: skip
    """Put the start on the open list and count it: every best-first search's first
    step (one compiled call from ``plan()``, inlined in the batch kernel)."""
    h0 = heuristic(start, goal, wp, hkind)
    g[start] = 0.0
    parent[start] = -1
    if seen.shape[0] > 0:
        seen[0] = start
    heap_size[0] = heap_push(k1, k2, items, pos, 0, start, weight * h0, h0, pos[start])
    counters[0] = 0
    counters[1] = 1  # generated, peak open, touched: the start
    counters[2] = 1
    counters[3] = 1


@njit(cache=True, nogil=True)
def _unmark(pos: I32, seen: I32, count: int) -> None:
    # The reset of a reused set: every state the search gave a pos to is in seen.
    for i in range(count):
        pos[seen[i]] = UNSEEN


@dataclass(frozen=True, slots=True, eq=False)
class Arrays:
    """One search's working arrays (:mod:`~gridpilot.plugins.kernels.workspace`)."""

    g: F64
    parent: I32
    k1: F64
    k2: F64
    items: I32
    pos: I32
    seen: I32  #: the states given a pos, in order (empty: not recorded)

    @classmethod
    def make(cls, capacity: int, kept: bool) -> Arrays:
        k1, k2, items, pos = heap_arrays(capacity, capacity)
        g = np.empty(capacity, dtype=np.float64)
        parent = np.empty(capacity, dtype=np.int32)
        seen = np.empty(capacity if kept else 0, dtype=np.int32)
        return cls(g, parent, k1, k2, items, pos, seen)

    def nbytes(self, n: int) -> int:
        """Bytes of the arrays a search over ``n`` cells uses."""
        return n * (_CELL_BYTES + (4 if len(self.seen) else 0))


#: Bytes a cell of the search arrays takes: g and the heap keys (float64), parent,
#: items and pos (int32); ``seen``, when recorded, 4 more.
_CELL_BYTES = 3 * 8 + 3 * 4


#: The workspace kind of these arrays (:mod:`~gridpilot.plugins.kernels.workspace`).
KIND = "best_first"


@dataclass(frozen=True, slots=True)
class BestFirstOutcome:
    """Where a best-first search ended: a slicing code, its counters and arrays.

    ``g_raw`` and ``parent`` hold values only where ``reached``; elsewhere they are
    uninitialised memory. :attr:`g` is the masked view (``inf`` where not reached).
    ``parent`` is ``-1`` at the start.
    """

    code: int
    g_raw: NDArray[np.float64]
    parent: NDArray[np.int32]
    pos: NDArray[np.int32]
    counters: NDArray[np.int64]

    @property
    def expansions(self) -> int:
        return int(self.counters[EXPANSIONS])

    @property
    def touched(self) -> int:
        return int(self.counters[TOUCHED])

    @property
    def reached(self) -> NDArray[np.bool_]:
        """States that were given a cost (open or closed)."""
        reached: NDArray[np.bool_] = self.pos != UNSEEN
        return reached

    @property
    def g(self) -> NDArray[np.float64]:
        """Cost from the start, ``inf`` where not reached (O(n): built on request)."""
        return np.where(self.reached, self.g_raw, np.inf)

    def cost(self, p: int) -> float:
        """Cost from the start to flat index ``p`` (``inf`` if not reached), O(1)."""
        return float(self.g_raw[p]) if self.pos[p] != UNSEEN else math.inf


def best_first_search(
    space: SearchSpace,
    budget: Budget,
    *,
    weight: float,
    use_heuristic: bool = True,
    deadline_ns: int | None = None,
) -> BestFirstOutcome:
    """Search from ``space.start`` to ``space.goal`` within ``budget``.

    Keys are ``(g + weight * h, h)``; ``weight = 1`` is A*, ``use_heuristic=False``
    is Dijkstra. Every working array is numpy's, so the harness sees it: ``g``,
    ``parent``, ``pos`` and the open list (``k1``, ``k2``, ``items``). Only ``pos``
    is initialised, by ``np.zeros``, whose pages the OS zeroes on first touch, so a
    short search on a large grid does not pay for the whole grid.

    ``deadline_ns`` (absolute ``perf_counter_ns``) replaces the budget's time limit
    counted from here: a planner passes the one it took at ``plan()`` entry, so the
    allocations count against the limit.

    The outcome owns its arrays; :func:`plan_best_first` instead borrows its thread's
    reused set (:mod:`~gridpilot.plugins.kernels.workspace`) for the search.
    """
    arrays = Arrays.make(space.size, False)
    return _search(space, budget, arrays, new_counters(), weight=weight,
                   use_heuristic=use_heuristic, deadline_ns=deadline_ns)  # fmt: skip


def _search(
    space: SearchSpace,
    budget: Budget,
    arrays: Arrays,
    counters: NDArray[np.int64],
    *,
    weight: float,
    use_heuristic: bool,
    deadline_ns: int | None,
) -> BestFirstOutcome:
    if deadline_ns is None:
        deadline_ns = budget.deadline_ns()
    mode = movement_mode(space)
    g, parent, k1, k2, items, pos, seen = (arrays.g, arrays.parent, arrays.k1, arrays.k2,
                                           arrays.items, arrays.pos, arrays.seen)  # fmt: skip
    hkind = space.hkind if use_heuristic else H_ZERO
    heap_size = np.zeros(1, dtype=np.int64)
    _begin(space.start, space.goal, space.wp, hkind, weight, g, parent,
           k1, k2, items, pos, seen, heap_size, counters)  # fmt: skip

    def step(limit: int) -> int:
        return int(
            _best_first_kernel(
                space.free, space.wp, mode, space.goal, hkind, weight, STEP_DX, STEP_DY,
                STRAIGHT_SIDES,
                g, parent, k1, k2, items, pos, seen, heap_size, counters, limit,
            )
        )  # fmt: skip

    code = run_in_slices(step, counters, budget, deadline_ns)
    return BestFirstOutcome(code=code, g_raw=g, parent=parent, pos=pos, counters=counters)


def plan_result(
    space: SearchSpace, outcome: BestFirstOutcome, *, memory_bytes: int | None = None
) -> PlanResult:
    """Shape a best-first outcome as a :class:`PlanResult`.

    ``memory_bytes`` (the search's arrays) defaults to those of
    :func:`best_first_search`; the space, the counters and the path are added.
    """
    if memory_bytes is None:  # best_first_search's arrays, seen not recorded
        memory_bytes = Arrays.make(0, False).nbytes(space.size)
    return search_result(
        outcome.code, outcome.counters, lambda: space.path(outcome.parent, space.goal),
        memory_bytes=memory_bytes + space.nbytes + outcome.counters.nbytes + 8,  # + heap size
    )  # fmt: skip


def plan_best_first(
    planner: Planner,
    problem: Problem,
    budget: Budget,
    *,
    weight: float,
    use_heuristic: bool = True,
) -> PlanResult:
    """The whole ``plan()`` of a best-first planner (A*, Dijkstra).

    The deadline is taken first, so the input checks, the padded grid and the
    working arrays all count against the time limit.
    """
    deadline = budget.deadline_ns()
    planner.check_problem(problem)
    space = SearchSpace.for_plan(problem)
    n = space.size
    arrays, kept = workspace.acquire(KIND, n, Arrays.make)
    counters = new_counters()  # TOUCHED: how many of arrays.seen to reset, at any point
    try:
        outcome = _search(space, budget, arrays, counters, weight=weight,
                          use_heuristic=use_heuristic, deadline_ns=deadline)  # fmt: skip
        return plan_result(space, outcome, memory_bytes=arrays.nbytes(n))
    finally:
        if kept:
            workspace.release(
                KIND, arrays, lambda: _unmark(arrays.pos, arrays.seen, int(counters[TOUCHED]))
            )

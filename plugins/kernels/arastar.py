"""ARA* (Likhachev, Gordon, Thrun 2003) over a :class:`SearchSpace`.

One :func:`improve_path` call is the paper's ImprovePath for one epsilon: expand
the OPEN state with the smallest ``f = g + epsilon * h`` until ``g(goal) <= min f``.
A state whose g drops after it was expanded in this pass (CLOSED) is locally
inconsistent but is not re-expanded in this pass: it goes to INCONS instead, which
is what keeps every pass cheap. Between passes OPEN and INCONS merge and the heap is
re-keyed for the new epsilon (:func:`rekey`); CLOSED empties by bumping a pass
stamp rather than clearing an array.

All arrays are allocated by the caller (so tracemalloc counts them):

* ``g`` (float64), ``parent`` (int32): search values over the padded grid;
* ``closed`` (int32): pass number in which the state was expanded (0: never);
* ``incons_flag`` (uint8), ``incons`` (int32, one slot per cell), ``n_incons``
  (int64[1]): the INCONS list, also used as scratch space while re-keying;
* the heap arrays of :mod:`gridpilot.plugins.kernels.heap` and ``heap_size`` (int64[1]);
* ``counters``: the shared slots of :func:`~gridpilot.plugins.kernels.slicing.new_counters`.

:func:`plan_arastar` drives the passes: one sliced ImprovePath per epsilon, a
solution recorded after each, then the re-key for the next epsilon.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.contract import (
    EMPTY_PATH,
    Budget,
    Planner,
    PlanResult,
    Problem,
    Solution,
)
from gridpilot.plugins.grid import moves_cost
from gridpilot.plugins.kernels.heap import ABSENT, heap_arrays, heap_pop, heap_push
from gridpilot.plugins.kernels.slicing import (
    EXHAUSTED,
    FOUND,
    PAUSED,
    new_counters,
    run_in_slices,
    search_result,
)
from gridpilot.plugins.kernels.space import SearchSpace, heuristic

#: Most passes (solutions) one plan makes; ARA*'s Params refuse schedules that need more.
MAX_PASSES = 1000

__all__ = ["MAX_PASSES", "improve_path", "lower_bound", "plan_arastar", "rekey"]

F64 = NDArray[np.float64]
I32 = NDArray[np.int32]
I64 = NDArray[np.int64]
U8 = NDArray[np.uint8]


@njit(cache=True, nogil=True)
def improve_path(
    free: U8, offsets: I64, costs: F64, side_a: I64, side_b: I64,
    wp: int, goal: int, hkind: int, epsilon: float, pass_id: int,
    g: F64, parent: I32, closed: I32, incons_flag: U8, incons: I32, n_incons: I64,
    k1: F64, k2: F64, items: I32, pos: I32, heap_size: I64, counters: I64, limit: int,
) -> int:  # fmt: skip
    """ImprovePath for ``epsilon``; at most ``limit`` expansions, then PAUSED.

    Returns FOUND when ``g(goal) <= min f`` over OPEN (with a finite ``g(goal)``),
    EXHAUSTED when OPEN ran empty with the goal unreached.
    """
    size = heap_size[0]
    ni = n_incons[0]
    done = 0
    n_moves = offsets.shape[0]
    # The paper's loop condition: while fvalue(goal) > min over OPEN of fvalue.
    while size > 0 and g[goal] > k1[0]:
        if done >= limit:
            heap_size[0] = size
            n_incons[0] = ni
            return PAUSED
        p, size = heap_pop(k1, k2, items, pos, size)
        closed[p] = pass_id
        done += 1
        counters[0] += 1
        gp = g[p]
        for k in range(n_moves):
            q = p + offsets[k]
            if free[q] == 0 or free[p + side_a[k]] == 0 or free[p + side_b[k]] == 0:
                continue
            gq = gp + costs[k]
            if gq < g[q]:
                g[q] = gq
                parent[q] = p
                if closed[q] != pass_id:
                    h = heuristic(q, goal, wp, hkind)
                    size = heap_push(k1, k2, items, pos, size, q, gq + epsilon * h, h, pos[q])
                    counters[1] += 1
                    if size > counters[2]:
                        counters[2] = size
                elif incons_flag[q] == 0:
                    incons_flag[q] = 1
                    incons[ni] = q
                    ni += 1
    heap_size[0] = size
    n_incons[0] = ni
    if math.isinf(g[goal]):
        return EXHAUSTED
    return FOUND


@njit(cache=True, nogil=True)
def rekey(
    wp: int, goal: int, hkind: int, epsilon: float,
    g: F64, incons_flag: U8, incons: I32, n_incons: I64,
    k1: F64, k2: F64, items: I32, pos: I32, heap_size: I64,
) -> None:  # fmt: skip
    """OPEN := OPEN ∪ INCONS, keyed with the new ``epsilon``; INCONS empties.

    OPEN and INCONS are disjoint (INCONS holds only closed states), so their union
    fits in ``incons``, which serves as the scratch list.
    """
    m = n_incons[0]
    for i in range(m):
        incons_flag[incons[i]] = 0
    size = heap_size[0]
    for i in range(size):
        s = items[i]
        pos[s] = ABSENT
        incons[m] = s
        m += 1
    size = 0
    for i in range(m):
        s = incons[i]
        h = heuristic(s, goal, wp, hkind)
        size = heap_push(k1, k2, items, pos, size, s, g[s] + epsilon * h, h, pos[s])
    heap_size[0] = size
    n_incons[0] = 0


@njit(cache=True, nogil=True)
def lower_bound(
    wp: int, goal: int, hkind: int, g: F64, incons: I32, n_incons: I64, items: I32, heap_size: I64
) -> float:
    """``min (g + h)`` over OPEN ∪ INCONS (infinity when both are empty)."""
    best = np.inf
    for i in range(heap_size[0]):
        s = items[i]
        v = g[s] + heuristic(s, goal, wp, hkind)
        if v < best:
            best = v
    for i in range(n_incons[0]):
        s = incons[i]
        v = g[s] + heuristic(s, goal, wp, hkind)
        if v < best:
            best = v
    return best


def _cost(path: NDArray[np.int64]) -> float:
    d = np.abs(np.diff(path, axis=0))
    n_diag = int(np.count_nonzero(d[:, 0] & d[:, 1]))
    return moves_cost(len(d) - n_diag, n_diag)


def plan_arastar(
    planner: Planner,
    problem: Problem,
    budget: Budget,
    *,
    initial_epsilon: float,
    epsilon_decrement: float,
    final_epsilon: float,
) -> PlanResult:
    """The whole ``plan()`` of ARA*: passes of falling epsilon until the schedule ends.

    Stops after the pass at ``final_epsilon``, when the proven bound reaches it, or
    when the budget ends (then the best path so far, status ``found``; status
    ``budget_exhausted`` only if no pass completed). ``extras``: ``bound`` (proven
    suboptimality of the returned path), ``epsilon`` (its pass), ``passes``.
    """
    t0 = time.perf_counter_ns()
    deadline = budget.deadline_ns()  # the limit counts from the call, setup included
    planner.check_problem(problem)
    space = SearchSpace.from_problem(problem)
    n = space.size
    g = np.full(n, np.inf, dtype=np.float64)
    parent = np.full(n, -1, dtype=np.int32)
    closed = np.zeros(n, dtype=np.int32)
    incons_flag = np.zeros(n, dtype=np.uint8)
    incons = np.empty(n, dtype=np.int32)
    n_incons = np.zeros(1, dtype=np.int64)
    k1, k2, items, pos = heap_arrays(n, n)
    heap_size = np.zeros(1, dtype=np.int64)
    counters = new_counters()
    wp, goal, hkind = space.wp, space.goal, space.hkind

    epsilon = initial_epsilon
    g[space.start] = 0.0
    h0 = heuristic(space.start, goal, wp, hkind)
    heap_size[0] = heap_push(k1, k2, items, pos, 0, space.start, epsilon * h0, h0, ABSENT)
    counters[1] = counters[2] = 1

    solutions: list[Solution] = []
    path: NDArray[np.int64] | None = None
    bound = math.inf
    pass_id = 0
    while True:
        pass_id += 1

        def step(limit: int, eps: float = epsilon, pass_id: int = pass_id) -> int:
            return int(
                improve_path(
                    space.free, space.offsets, space.costs, space.side_a, space.side_b,
                    wp, goal, hkind, eps, pass_id,
                    g, parent, closed, incons_flag, incons, n_incons,
                    k1, k2, items, pos, heap_size, counters, limit,
                )
            )  # fmt: skip

        code = run_in_slices(step, counters, budget, deadline)
        if code != FOUND:  # EXHAUSTED only in the first pass: nothing reaches the goal
            break
        path = space.path(parent, goal)
        floor = float(lower_bound(wp, goal, hkind, g, incons, n_incons, items, heap_size))
        # g(goal) / min(g + h) below 1 proves g(goal) optimal (see the paper's theorem).
        bound = max(1.0, min(epsilon, g[goal] / floor)) if floor > 0 else 1.0
        elapsed_ms = (time.perf_counter_ns() - t0) / 1e6
        solutions.append(Solution(epsilon, _cost(path), elapsed_ms, int(counters[0])))
        if epsilon <= final_epsilon or bound <= final_epsilon:
            break
        if deadline is not None and time.perf_counter_ns() >= deadline:
            break
        if budget.cancelled is not None and budget.cancelled():
            break
        lowered = max(epsilon - epsilon_decrement, final_epsilon)
        if lowered >= epsilon or len(solutions) >= MAX_PASSES:
            break  # no progress left to make (ARA*'s Params check makes this rare)
        epsilon = lowered
        rekey(
            wp, goal, hkind, epsilon, g, incons_flag, incons, n_incons,
            k1, k2, items, pos, heap_size,
        )  # fmt: skip

    if path is not None:
        code = FOUND  # a pass completed: its path stands, whatever stopped the next
    extras: dict[str, float] = {"passes": float(len(solutions))}
    if solutions:
        extras["bound"] = bound
        extras["epsilon"] = solutions[-1].epsilon
    best = EMPTY_PATH if path is None else path
    return search_result(
        code,
        counters,
        lambda: best,
        touched=int(np.count_nonzero(np.isfinite(g))),
        solutions=tuple(solutions),
        extras=extras,
    )

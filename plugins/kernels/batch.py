"""Many queries of one planner on one grid in one compiled, GIL-free call (A*,
Dijkstra, JPS).

A MovingAI query of bucket <= 10 expands a few dozen cells: the search takes
microseconds and the Python around one ``plan()`` call several times that. So a
batch runs its queries inside one kernel (:func:`_best_first_batch`,
:func:`_jps_batch`) which, for each query, pushes the start, runs the same search
kernel as ``plan()`` (same keys, same ties: the same expansions and path), writes
the path into one shared buffer, resets what the search touched in the thread's
working arrays, and reads the monotonic clock (:mod:`~gridpilot.plugins.kernels.
clock`) at the query's start and end: that is the query's ``solving_time_ms``. The
clock is read every :data:`CLOCK_EXPANSIONS` expansions as well, so each query's
time limit and the batch's deadline hold inside the call. A path that does not fit
the buffer sends the call back to Python (:func:`_drive`, the one driver), which
grows the buffer and runs that query again.

Without the clock (not Linux), with a cancellation callback, or for problems on
different grids, :func:`can_batch` is false and the planner keeps to one
``plan()`` per query.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.contract import (
    EMPTY_PATH,
    Budget,
    Planner,
    PlannerParams,
    PlanResult,
    Problem,
    Timed,
)
from gridpilot.plugins.contract import LATE as LATE_MESSAGE
from gridpilot.plugins.errors import BudgetExceededError, GridpilotError
from gridpilot.plugins.kernels import best_first, jps, workspace
from gridpilot.plugins.kernels.best_first import _begin, _best_first_kernel, _unmark
from gridpilot.plugins.kernels.clock import HAVE_CLOCK, now_ns
from gridpilot.plugins.kernels.heap import heap_push
from gridpilot.plugins.kernels.jps import count_jump_path, fill_jump_path, jps_search
from gridpilot.plugins.kernels.jps import unmark as _unmark_nodes
from gridpilot.plugins.kernels.slicing import BUDGET, FOUND, PAUSED, status_of
from gridpilot.plugins.kernels.space import (
    H_ZERO,
    STEP_DX,
    STEP_DY,
    STRAIGHT_SIDES,
    SearchSpace,
    count_path,
    endpoint_cells,
    fill_path,
    heuristic,
    movement_mode,
    usable_endpoints,
)

__all__ = [
    "CLOCK_EXPANSIONS",
    "BatchPlanner",
    "can_batch",
    "plan_best_first_many",
    "plan_jps_many",
]

#: Expansions between clock readings inside a query (a few microseconds of work).
CLOCK_EXPANSIONS = 1024
#: Codes beyond the slicing driver's: the batch's deadline passed during or before
#: the query; the path buffer is full (grow it and run the query again).
LATE, ROOM = 4, 5
#: Per-query figures a kernel writes: expansions, generated, peak open, touched,
#: elapsed ns, and JPS's scanned cells.
_STATS = 6
_CLOCK = (
    "this query inside the batch kernel (the monotonic clock, read by the kernel at "
    "its start and end)"
)

U8 = NDArray[np.uint8]
I32 = NDArray[np.int32]
I64 = NDArray[np.int64]
F64 = NDArray[np.float64]


@njit(cache=True, nogil=True)
def _best_first_batch(
    free: U8, wp: int, mode: int, hkind: int, weight: float,
    dxs: I64, dys: I64, sides: I64, starts: I64, goals: I64, first: int,
    max_expansions: int, limit_ns: int, deadline_ns: int,
    g: F64, parent: I32, k1: F64, k2: F64, items: I32, pos: I32, seen: I32,
    codes: I64, stats: I64, path_at: I64, paths: I64, clock: I64,
) -> int:  # fmt: skip
    # Queries first.. in order; returns the index of the first query not answered
    # (len(starts) when all are). -1 limits mean none. The arrays are clean (every
    # pos UNSEEN) on entry and on return.
    heap_size = np.zeros(1, dtype=np.int64)
    counters = np.zeros(4, dtype=np.int64)
    n_queries: int = starts.shape[0]
    for i in range(first, n_queries):
        t0 = now_ns(clock)
        if deadline_ns >= 0 and t0 >= deadline_ns:
            for j in range(i, n_queries):
                codes[j] = LATE
                path_at[j + 1] = path_at[j]
            return n_queries
        goal = goals[i]
        _begin(starts[i], goal, wp, hkind, weight, g, parent, k1, k2, items, pos, seen,
               heap_size, counters)  # fmt: skip
        stop = -1 if limit_ns < 0 else t0 + limit_ns
        while True:
            this = CLOCK_EXPANSIONS
            if max_expansions >= 0:
                remaining = max_expansions - counters[0]
                if remaining <= 0:
                    code = BUDGET
                    break
                this = min(this, remaining)
            code = _best_first_kernel(
                free, wp, mode, goal, hkind, weight, dxs, dys, sides,
                g, parent, k1, k2, items, pos, seen, heap_size, counters, this,
            )  # fmt: skip
            if code != PAUSED:
                break
            t = now_ns(clock)
            if deadline_ns >= 0 and t >= deadline_ns:
                code = LATE
                break
            if stop >= 0 and t >= stop:
                code = BUDGET
                break
        at = path_at[i]
        length = 0
        if code == FOUND:
            length = count_path(parent, goal)
            if at + length > paths.shape[0]:
                _unmark(pos, seen, counters[3])
                codes[i] = ROOM
                return i
            fill_path(parent, goal, wp, paths[at : at + length])
        _unmark(pos, seen, counters[3])
        path_at[i + 1] = at + length
        codes[i] = code
        stats[i, 0] = counters[0]
        stats[i, 1] = counters[1]
        stats[i, 2] = counters[2]
        stats[i, 3] = counters[3]
        stats[i, 4] = now_ns(clock) - t0
    return n_queries


@njit(cache=True, nogil=True)
def _jps_batch(
    free: U8, wp: int, hkind: int, starts: I64, goals: I64, first: int,
    max_expansions: int, limit_ns: int, deadline_ns: int,
    slot_of: I32, cell: I32, g: F64, parent: I32, k1: F64, k2: F64, items: I32, pos: I32,
    codes: I64, stats: I64, path_at: I64, paths: I64, clock: I64,
) -> int:  # fmt: skip
    # _best_first_batch for JPS: its per-node arrays (slot_of zero on entry and on
    # return: the node table lists the cells to reset).
    heap_size = np.zeros(1, dtype=np.int64)
    counters = np.zeros(5, dtype=np.int64)
    n_queries: int = starts.shape[0]
    for i in range(first, n_queries):
        t0 = now_ns(clock)
        if deadline_ns >= 0 and t0 >= deadline_ns:
            for j in range(i, n_queries):
                codes[j] = LATE
                path_at[j + 1] = path_at[j]
            return n_queries
        start = starts[i]
        goal = goals[i]
        slot_of[start] = 1  # node 0: the start
        cell[0] = start
        g[0] = 0.0
        parent[0] = -1
        h0 = heuristic(start, goal, wp, hkind)
        heap_size[0] = heap_push(k1, k2, items, pos, 0, 0, h0, h0, 0)
        counters[0] = 0
        counters[1] = 1  # generated, peak open, nodes: the start
        counters[2] = 1
        counters[3] = 1
        counters[4] = 0
        stop = -1 if limit_ns < 0 else t0 + limit_ns
        while True:
            this = CLOCK_EXPANSIONS
            if max_expansions >= 0:
                remaining = max_expansions - counters[0]
                if remaining <= 0:
                    code = BUDGET
                    break
                this = min(this, remaining)
            code = jps_search(
                free, wp, goal, hkind, slot_of, cell, g, parent, k1, k2, items, pos,
                heap_size, counters, this,
            )  # fmt: skip
            if code != PAUSED:
                break
            t = now_ns(clock)
            if deadline_ns >= 0 and t >= deadline_ns:
                code = LATE
                break
            if stop >= 0 and t >= stop:
                code = BUDGET
                break
        at = path_at[i]
        length = 0
        if code == FOUND:
            node = slot_of[goal] - 1
            length = count_jump_path(parent, cell, node, wp)
            if at + length > paths.shape[0]:
                _unmark_nodes(slot_of, cell, counters[3])
                codes[i] = ROOM
                return i
            fill_jump_path(parent, cell, node, wp, paths[at : at + length])
        _unmark_nodes(slot_of, cell, counters[3])
        path_at[i + 1] = at + length
        codes[i] = code
        for k in range(4):
            stats[i, k] = counters[k]
        stats[i, 4] = now_ns(clock) - t0
        stats[i, 5] = counters[4]
    return n_queries


def can_batch(problems: Sequence[Problem], budget: Budget) -> bool:
    """Whether :func:`plan_best_first_many` can run ``problems`` in one compiled call:
    a clock the kernel can read, no cancellation callback, one grid, movement and
    heuristic for all."""
    if not HAVE_CLOCK or budget.cancelled is not None or not problems:
        return False
    p0 = problems[0]
    return all(
        p.grid is p0.grid and p.movement is p0.movement and p.heuristic is p0.heuristic
        for p in problems
    )


class BatchPlanner(Planner[PlannerParams]):
    """A planner with a compiled batch path: :meth:`plan_many` runs the queries in one
    compiled call when :func:`can_batch` holds, else one ``plan()`` each."""

    def _plan_batch(
        self, problems: Sequence[Problem], budget: Budget, deadline_ns: int | None
    ) -> list[Timed | GridpilotError]:
        """The compiled batch (:func:`plan_best_first_many`, :func:`plan_jps_many`)."""
        raise NotImplementedError

    def plan_many(
        self,
        problems: Sequence[Problem],
        params: PlannerParams,
        budget: Budget,
        deadline_ns: int | None,
    ) -> list[Timed | GridpilotError]:
        """All queries in one compiled call when they share a grid (module docstring),
        else one plan() each."""
        if can_batch(problems, budget):
            return self._plan_batch(problems, budget, deadline_ns)
        return super().plan_many(problems, params, budget, deadline_ns)


def plan_best_first_many(
    planner: Planner,
    problems: Sequence[Problem],
    budget: Budget,
    deadline_ns: int | None,
    *,
    weight: float,
    use_heuristic: bool = True,
) -> list[Timed | GridpilotError]:
    """``plan_many`` of a best-first planner (module docstring); :func:`can_batch`
    must hold. Each query is checked first; a bad one gets its typed error."""

    def run(space: SearchSpace, cells: I64) -> list[Timed | GridpilotError]:
        n = space.size
        arrays, kept = workspace.acquire(best_first.KIND, n, best_first.Arrays.make)
        if not kept:  # a set of its own (thread's in use, grid too large): it must record too
            arrays = best_first.Arrays.make(n, True)
        hkind = space.hkind if use_heuristic else H_ZERO
        mode = movement_mode(space)

        def kernel(first: int, limits: tuple[int, int, int], out: _Out) -> int:
            return int(
                _best_first_batch(
                    space.free, space.wp, mode, hkind, weight, STEP_DX, STEP_DY,
                    STRAIGHT_SIDES, out.starts, out.goals, first, *limits,
                    arrays.g, arrays.parent, arrays.k1, arrays.k2, arrays.items, arrays.pos,
                    arrays.seen, out.codes, out.stats, out.path_at, out.paths, out.clock,
                )
            )  # fmt: skip

        try:
            fixed = arrays.nbytes(n) + space.nbytes + 4 * 8 + 8  # + counters, heap size
            return _drive(space, cells, budget, deadline_ns, kernel, fixed, scanned=False)
        finally:
            if kept:
                workspace.release(best_first.KIND, arrays, lambda: None)  # left clean

    return _checked(planner, problems, run)


def plan_jps_many(
    planner: Planner, problems: Sequence[Problem], budget: Budget, deadline_ns: int | None
) -> list[Timed | GridpilotError]:
    """``plan_many`` of JPS (module docstring); :func:`can_batch` must hold."""

    def run(space: SearchSpace, cells: I64) -> list[Timed | GridpilotError]:
        n = space.size
        arrays, kept = workspace.acquire(jps.KIND, n, jps.Arrays.make)

        def kernel(first: int, limits: tuple[int, int, int], out: _Out) -> int:
            return int(
                _jps_batch(
                    space.free, space.wp, space.hkind, out.starts, out.goals, first, *limits,
                    arrays.slot_of, arrays.cell, arrays.g, arrays.parent, arrays.k1, arrays.k2,
                    arrays.items, arrays.pos,
                    out.codes, out.stats, out.path_at, out.paths, out.clock,
                )
            )  # fmt: skip

        try:
            fixed = arrays.nbytes(n) + space.nbytes + 5 * 8 + 8  # + counters, heap size
            return _drive(space, cells, budget, deadline_ns, kernel, fixed, scanned=True)
        finally:
            if kept:
                workspace.release(jps.KIND, arrays, lambda: None)  # left clean

    return _checked(planner, problems, run)


def _checked(
    planner: Planner,
    problems: Sequence[Problem],
    run: Callable[[SearchSpace, I64], list[Timed | GridpilotError]],
) -> list[Timed | GridpilotError]:
    # The input checks plan() owes, for all queries at once: the declared capabilities
    # (one movement model and heuristic, see can_batch), then the endpoints.
    answers: list[Timed | GridpilotError | None] = [None] * len(problems)
    p0 = problems[0]
    try:
        planner.capabilities.check(planner.name, p0.movement, p0.heuristic)
    except GridpilotError as exc:
        return [exc] * len(problems)
    cells = endpoint_cells(problems)
    runnable: list[int] = []
    for i, ok in enumerate(usable_endpoints(p0.grid.blocked, cells).tolist()):
        if not ok:
            try:
                problems[i].check()  # raises the bad endpoint's typed error
            except GridpilotError as exc:
                answers[i] = exc
                continue
        runnable.append(i)
    if runnable:
        ran = run(SearchSpace.for_plan(p0), cells[runnable])
        for i, timed in zip(runnable, ran, strict=True):
            answers[i] = timed
    return [a for a in answers if a is not None]


@dataclass(slots=True)
class _Out:
    """What a batch kernel reads and writes besides the search arrays."""

    starts: I64
    goals: I64
    codes: I64
    stats: I64
    path_at: I64
    paths: I64
    clock: I64


def _drive(
    space: SearchSpace,
    cells: I64,
    budget: Budget,
    deadline_ns: int | None,
    kernel: Callable[[int, tuple[int, int, int], _Out], int],
    fixed_bytes: int,
    *,
    scanned: bool,
) -> list[Timed | GridpilotError]:
    # The one driver: buffers, the kernel call (again from a query whose path did
    # not fit), and the results.
    wp = space.wp
    n_queries = len(cells)
    # Room for paths four times the straight-line lower bound; grown if short.
    chebyshev = np.maximum(np.abs(cells[:, 2] - cells[:, 0]), np.abs(cells[:, 3] - cells[:, 1]))
    out = _Out(
        starts=(cells[:, 1] + 1) * wp + cells[:, 0] + 1,
        goals=(cells[:, 3] + 1) * wp + cells[:, 2] + 1,
        codes=np.empty(n_queries, dtype=np.int64),
        stats=np.zeros((n_queries, _STATS), dtype=np.int64),
        path_at=np.zeros(n_queries + 1, dtype=np.int64),
        paths=np.empty((int(4 * (chebyshev.sum() + n_queries)) + 1024, 2), dtype=np.int64),
        clock=np.zeros(2, dtype=np.int64),
    )
    limits = (
        -1 if budget.max_expansions is None else budget.max_expansions,
        -1 if budget.time_limit_ms is None else int(budget.time_limit_ms * 1e6),
        -1 if deadline_ns is None else deadline_ns,
    )
    first = 0
    while first < n_queries:
        first = kernel(first, limits, out)
        if first < n_queries:  # ROOM: the path of query `first` did not fit
            out.paths = np.concatenate([out.paths, np.empty_like(out.paths)])
    results: list[Timed | GridpilotError] = []
    for i in range(n_queries):
        code = int(out.codes[i])
        if code == LATE:
            results.append(BudgetExceededError(LATE_MESSAGE))
            continue
        a, b = int(out.path_at[i]), int(out.path_at[i + 1])
        path = out.paths[a:b] if code == FOUND else EMPTY_PATH
        s = out.stats[i]
        result = PlanResult(
            status=status_of(code),
            path=path,
            expansions=int(s[0]),
            generated=int(s[1]),
            touched=int(s[3]),
            peak_open=int(s[2]),
            extras={"scanned": float(s[5])} if scanned else {},
            memory_bytes=fixed_bytes + int(path.nbytes),
        )
        results.append(Timed(result, int(s[4]) / 1e6, _CLOCK))
    return results

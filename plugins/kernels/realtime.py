"""Real-time search with an A* lookahead: the shared core of LSS-LRTA* and RTAA*.

One *lookahead iteration* runs A* from the agent's cell for at most ``lookahead``
expansions (stopping early when the goal is the best open state), learns new h
values for the states it expanded (the local search space), and moves the agent
along the A* tree to the open state with the smallest ``f = g + h``. Two learning
rules share everything else:

* :data:`LEARN_DIJKSTRA` (LSS-LRTA*, Koenig and Sun 2009): a Dijkstra sweep from
  the open list inward sets every closed ``h(s)`` to the smallest
  ``c(s, s') + h(s')`` over paths through the local search space to an open ``s'``.
* :data:`LEARN_RTAA` (RTAA*, Koenig and Likhachev 2006): every closed
  ``h(s) := f(s_best) - g(s)``, where ``s_best`` is the open state with smallest f.

Both keep h consistent, so the learned h is admissible and never decreases; each
update is also clamped at the old value so that floating-point rounding cannot
lower it.

Cost per iteration is O(lookahead), and a run does no per-cell work of its own,
before or after. The learned h is one dense array that starts as 0.0, meaning "not
yet seen: use the heuristic" (no other state can hold 0: learned values never drop
below a heuristic that is positive away from the goal, and the goal's h stays 0),
and is filled in lazily. ``g``, parents and heap positions are only read at states
the current iteration has touched (a state's heap position is cleared when the
iteration first meets it), so they are never initialised; the open/closed flags
start zeroed and each iteration resets those it touched. The kernel does one
iteration per call, so Python reads the clock (time limit, cancellation, the
per-iteration planning time) between iterations.

:func:`plan_realtime` borrows its thread's per-cell arrays
(:mod:`~gridpilot.plugins.kernels.workspace`), so its time does not depend on what
the allocator did before, and gives them back with the h of every cell the run
gave one zeroed again (the kernel logs each cell it gives a first h in ``seen``,
at the ``TOUCHED`` count) and the flood marks cleared from the floods' queue,
whose two ends hold every marked cell. The per-lookahead arrays (heap, touched
and closed lists) are small and allocated per call.

Unreachable goals: when a lookahead's open list empties without the goal, the
agent's whole component has been expanded. For components larger than one
lookahead, two breadth-first floods (one from the start, one from the goal, a
quarter lookahead of pops each per iteration) run beside the search; a flood that
runs dry before meeting the other proves there is no path, in time proportional to
the smaller of the two components.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pydantic
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.capabilities import ParamRole, role
from gridpilot.plugins.contract import Budget, Planner, PlannerParams, PlanResult, Problem
from gridpilot.plugins.kernels import workspace
from gridpilot.plugins.kernels.heap import ABSENT, heap_pop, heap_push
from gridpilot.plugins.kernels.slicing import (
    EXHAUSTED,
    EXPANSIONS,
    FOUND,
    GENERATED,
    PAUSED,
    PEAK_OPEN,
    TOUCHED,
    new_counters,
    run_in_slices,
    search_result,
)
from gridpilot.plugins.kernels.space import (
    MODE_OCTILE,
    SQRT2,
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
    "LEARN_DIJKSTRA",
    "LEARN_RTAA",
    "Arrays",
    "IterationView",
    "LookaheadParams",
    "effective_h",
    "plan_realtime",
    "realtime_search",
]

LEARN_DIJKSTRA, LEARN_RTAA = 0, 1

# Annotations for the kernels (numba ignores them; mypy reads them).
F64 = NDArray[np.float64]
I64 = NDArray[np.int64]
I32 = NDArray[np.int32]
U8 = NDArray[np.uint8]

# Kernel return codes.
_REACHED, _MOVED, _NO_PATH = 0, 1, 2
# Per-iteration state flags.
_NEW, _OPEN, _CLOSED, _LEARNED = 0, 1, 2, 3
# Flood marks (bits) and verdicts.
_FROM_START, _FROM_GOAL = 1, 2
_UNDECIDED, _CONNECTED, _DISCONNECTED = 0, 1, 2

# Slots of the int64 ``counters`` array shared with Python: the driver's shared
# slots first (see plugins.kernels.slicing), then this kernel's own.
AGENT, TRAJ_LEN, ITER_EXPANSIONS = 4, 5, 6
# Slots of the int64 ``flood`` array: queue heads/tails per side, verdict, visits.
F_HEAD_S, F_TAIL_S, F_HEAD_G, F_TAIL_G, F_VERDICT, F_VISITS = range(6)


@njit(cache=True, nogil=True, inline="always")
def _h(h: F64, q: int, goal: int, wp: int, hkind: int, counters: I64, seen: I32) -> float:
    # 0.0 means "never seen" (see the module docstring): fill in the heuristic, and
    # log the cell for a reused set's reset.
    v: float = h[q]
    if v == 0.0 and q != goal:
        v = heuristic(q, goal, wp, hkind)
        h[q] = v
        t = counters[TOUCHED]
        if t < seen.shape[0]:
            seen[t] = q
        counters[TOUCHED] = t + 1
    return v


@njit(cache=True, nogil=True)
def _flood_side(
    free: U8,
    offsets: I64,
    side_a: I64,
    side_b: I64,
    mark: U8,
    queue: I32,
    flood: I64,
    own: int,
    other: int,
    limit: int,
) -> int:
    # One side of the meet-in-the-middle flood; the start side fills ``queue`` from
    # the front, the goal side from the back (the two sides are disjoint until they
    # meet, so one array of n slots holds both).
    n = queue.shape[0]
    if own == _FROM_START:
        head, tail = flood[F_HEAD_S], flood[F_TAIL_S]
    else:
        head, tail = flood[F_HEAD_G], flood[F_TAIL_G]
    verdict = _UNDECIDED
    done = 0
    while head < tail and done < limit:
        p = queue[head] if own == _FROM_START else queue[n - 1 - head]
        head += 1
        done += 1
        for k in range(offsets.shape[0]):
            q = p + offsets[k]
            if free[q] == 0 or free[p + side_a[k]] == 0 or free[p + side_b[k]] == 0:
                continue
            m = mark[q]
            if m & other:
                verdict = _CONNECTED
                break
            if m & own:
                continue
            mark[q] = m | own
            if own == _FROM_START:
                queue[tail] = q
            else:
                queue[n - 1 - tail] = q
            tail += 1
        if verdict != _UNDECIDED:
            break
    if verdict == _UNDECIDED and head >= tail:
        verdict = _DISCONNECTED
    if own == _FROM_START:
        flood[F_HEAD_S], flood[F_TAIL_S] = head, tail
    else:
        flood[F_HEAD_G], flood[F_TAIL_G] = head, tail
    flood[F_VISITS] += done
    return verdict


@njit(cache=True, nogil=True)
def _learn_dijkstra(
    free: U8, offsets: I64, costs: F64, side_a: I64, side_b: I64, h: F64, state: U8,
    k1: F64, k2: F64, items: I32, pos: I32, size: int, touched: I32, n_touched: int,
    closed: I32, n_closed: int, saved: F64,
) -> int:  # fmt: skip
    # Koenig and Sun's update: closed h := infinity, then Dijkstra outward from the
    # open list (keyed by h) assigns each closed state its cheapest way out.
    for i in range(n_closed):
        c = closed[i]
        saved[i] = h[c]
        h[c] = np.inf
    for i in range(n_touched):
        t = touched[i]
        if state[t] == _OPEN:
            size = heap_push(k1, k2, items, pos, size, t, h[t], 0.0, pos[t])
    pending = n_closed
    while size > 0 and pending > 0:
        p, size = heap_pop(k1, k2, items, pos, size)
        if state[p] == _CLOSED:
            state[p] = _LEARNED
            pending -= 1
        hp = h[p]
        for k in range(offsets.shape[0]):
            q = p + offsets[k]
            if state[q] != _CLOSED:
                continue
            if free[q] == 0 or free[p + side_a[k]] == 0 or free[p + side_b[k]] == 0:
                continue
            v = hp + costs[k]
            if v < h[q]:
                h[q] = v
                size = heap_push(k1, k2, items, pos, size, q, v, 0.0, pos[q])
    for i in range(n_closed):
        c = closed[i]
        if saved[i] > h[c]:
            h[c] = saved[i]
    return size


@njit(cache=True, nogil=True)
def _iterate(
    free: U8, offsets: I64, costs: F64, side_a: I64, side_b: I64, wp: int, goal: int,
    hkind: int, rule: int, limit: int, h: F64, g: F64, parent: I32, state: U8, k1: F64,
    k2: F64, items: I32, pos: I32, touched: I32, closed: I32, saved: F64, trajectory: I64,
    counters: I64, mark: U8, queue: I32, flood: I64, flood_limit: int, mode: int,
    sides: I64, dxs: I64, dys: I64, seen: I32,
) -> int:  # fmt: skip
    """One lookahead iteration: A* of at most ``limit`` expansions, learn, move.

    ``mode`` is the table's :func:`~gridpilot.plugins.kernels.space.movement_mode`;
    ``sides``, ``dxs`` and ``dys`` are ``STRAIGHT_SIDES``, ``STEP_DX`` and ``STEP_DY``.
    ``seen[counters[TOUCHED]]`` gets each cell given its first h, while there is
    room (an empty ``seen``: no log).
    """
    s = counters[AGENT]
    g[s] = 0.0
    parent[s] = -1
    state[s] = _OPEN
    touched[0] = s
    n_touched = 1
    hs = _h(h, s, goal, wp, hkind, counters, seen)
    size = heap_push(k1, k2, items, pos, 0, s, hs, hs, ABSENT)
    n_closed = 0
    n_moves = offsets.shape[0]
    peak = 1
    gy = goal // wp
    gx = goal - gy * wp
    generated = 0
    n_seen = counters[TOUCHED]
    record = seen.shape[0]
    # A* lookahead. Ties on f go to the deeper state (smaller h), as in best_first.
    # Legality is read as best_first reads it, each cell once: the straight moves
    # (k < 4) leave their freeness as bits for the diagonals; a new state's
    # heuristic comes from its coordinates (no division), the counters stay in
    # locals.
    while size > 0:
        if items[0] == goal or n_closed >= limit:
            break
        p, size = heap_pop(k1, k2, items, pos, size)
        state[p] = _CLOSED
        closed[n_closed] = p
        n_closed += 1
        gp = g[p]
        py = p // wp
        px = p - py * wp
        straight = 0
        for k in range(n_moves):
            q = p + offsets[k]
            if free[q] == 0:
                continue
            if k < 4:
                straight |= 1 << k
            elif mode == MODE_OCTILE and (straight & sides[k]) != sides[k]:
                continue
            sq = state[q]
            if sq == _CLOSED:
                continue
            gq = gp + costs[k]
            if sq == _NEW:
                state[q] = _OPEN
                pos[q] = ABSENT
                touched[n_touched] = q
                n_touched += 1
            elif gq >= g[q]:
                continue
            g[q] = gq
            parent[q] = p
            hq = h[q]
            if hq == 0.0 and q != goal:  # never seen: fill in the heuristic
                hq = heuristic_xy(px + dxs[k] - gx, py + dys[k] - gy, hkind)
                h[q] = hq
                if n_seen < record:
                    seen[n_seen] = q
                n_seen += 1
            size = heap_push(k1, k2, items, pos, size, q, gq + hq, hq, pos[q])
            generated += 1
        if size > peak:
            peak = size
    counters[GENERATED] += generated
    counters[TOUCHED] = n_seen
    counters[EXPANSIONS] += n_closed
    counters[ITER_EXPANSIONS] = n_closed
    if peak > counters[PEAK_OPEN]:
        counters[PEAK_OPEN] = peak

    code = _MOVED
    if size == 0:
        # Open list empty and the goal never generated: the component is exhausted.
        code = _NO_PATH
    else:
        best = items[0]
        if rule == LEARN_RTAA:
            f_best = g[best] + h[best]
            for i in range(n_closed):
                c = closed[i]
                v = f_best - g[c]
                if v > h[c]:
                    h[c] = v
        else:
            size = _learn_dijkstra(free, offsets, costs, side_a, side_b, h, state,
                                   k1, k2, items, pos, size, touched, n_touched,
                                   closed, n_closed, saved)  # fmt: skip
        # Move along the lookahead tree from s to best (every state but best is
        # closed, so the path has at most n_closed moves and at least one).
        length = 0
        p = best
        while p != s:
            length += 1
            p = parent[p]
        t = counters[TRAJ_LEN]
        i = t + length - 1
        p = best
        while p != s:
            trajectory[i] = p
            i -= 1
            p = parent[p]
        counters[TRAJ_LEN] = t + length
        counters[AGENT] = best
        if best == goal:
            code = _REACHED

    # Reset only what this iteration touched (g, parent and pos are rewritten
    # when the next iteration first meets a state).
    for i in range(n_touched):
        state[touched[i]] = _NEW

    if code == _MOVED and flood[F_VERDICT] == _UNDECIDED:
        verdict = _flood_side(free, offsets, side_a, side_b, mark, queue, flood,
                              _FROM_GOAL, _FROM_START, flood_limit)  # fmt: skip
        if verdict == _UNDECIDED:
            verdict = _flood_side(free, offsets, side_a, side_b, mark, queue, flood,
                                  _FROM_START, _FROM_GOAL, flood_limit)  # fmt: skip
        flood[F_VERDICT] = verdict
        if verdict == _DISCONNECTED:
            code = _NO_PATH
    return code


@dataclass(frozen=True, slots=True)
class IterationView:
    """What the debug hook of :func:`realtime_search` sees after each iteration.

    ``learned_h`` is the live flat (padded) array of learned h values, 0.0 where a
    state has not been seen yet (its h is then the heuristic); copy it to keep it.
    ``agent`` is the agent's cell after the iteration's moves.
    """

    iteration: int
    agent: tuple[int, int]
    expansions: int
    learned_h: NDArray[np.float64]


def effective_h(space: SearchSpace, learned_h: NDArray[np.float64]) -> NDArray[np.float64]:
    """The h in use for every cell, as a ``(height, width)`` array indexed ``[y, x]``.

    Learned values where there are any, the problem's heuristic elsewhere (blocked
    cells included, where it means nothing).
    """
    padded = learned_h.reshape(space.height + 2, space.wp)[1:-1, 1:-1]
    gx, gy = space.cell(space.goal)
    ys, xs = np.mgrid[0 : space.height, 0 : space.width]
    dx = np.abs(xs - gx).astype(np.float64)
    dy = np.abs(ys - gy).astype(np.float64)
    if space.hkind == 1:
        base = np.maximum(dx, dy) + (SQRT2 - 1.0) * np.minimum(dx, dy)
    elif space.hkind == 2:
        base = np.hypot(dx, dy)
    else:
        base = np.zeros_like(dx)
    return np.where(padded == 0.0, base, padded)


@njit(cache=True, nogil=True)
def _unmark(h: F64, seen: I32, n_seen: int, mark: U8, queue: I32, flood: I64) -> None:
    # The reset of a reused set: the cells given an h are in seen, the flood marks in
    # the queue's two ends (state needs none: each iteration clears what it touched).
    if n_seen > seen.shape[0]:  # more than the log holds (never, h is set once a cell)
        h[:] = 0.0
    else:
        for i in range(n_seen):
            h[seen[i]] = 0.0
    n = queue.shape[0]
    for i in range(flood[F_TAIL_S]):
        mark[queue[i]] = 0
    for i in range(flood[F_TAIL_G]):
        mark[queue[n - 1 - i]] = 0


@dataclass(frozen=True, slots=True, eq=False)
class Arrays:
    """One search's per-cell arrays (:mod:`~gridpilot.plugins.kernels.workspace`).

    ``h``, ``state`` and ``mark`` start zeroed; ``g``, ``parent``, ``pos`` and
    ``queue`` are written before they are read, so they are never initialised.
    """

    h: F64
    state: U8
    mark: U8
    g: F64
    parent: I32
    pos: I32
    queue: I32
    seen: I32  #: the cells given an h, in order (empty: not recorded)

    @classmethod
    def make(cls, capacity: int, kept: bool) -> Arrays:
        return cls(
            h=np.zeros(capacity, dtype=np.float64),
            state=np.zeros(capacity, dtype=np.uint8),
            mark=np.zeros(capacity, dtype=np.uint8),
            g=np.empty(capacity, dtype=np.float64),
            parent=np.empty(capacity, dtype=np.int32),
            pos=np.empty(capacity, dtype=np.int32),
            queue=np.empty(capacity, dtype=np.int32),
            seen=np.empty(capacity if kept else 0, dtype=np.int32),
        )

    def view(self, n: int) -> Arrays:
        """The first ``n`` cells of each array (the floods' queue ends at ``n - 1``)."""
        return Arrays(self.h[:n], self.state[:n], self.mark[:n], self.g[:n],
                      self.parent[:n], self.pos[:n], self.queue[:n], self.seen[:n])  # fmt: skip


#: The workspace kind of these arrays (:mod:`~gridpilot.plugins.kernels.workspace`).
KIND = "realtime"


def realtime_search(
    space: SearchSpace,
    *,
    rule: int,
    lookahead: int,
    budget: Budget,
    on_iteration: Callable[[IterationView], None] | None = None,
    deadline_ns: int | None = None,
) -> PlanResult:
    """Run lookahead iterations from ``space.start`` until the agent is at the goal.

    Parameters
    ----------
    rule
        :data:`LEARN_DIJKSTRA` (LSS-LRTA*) or :data:`LEARN_RTAA` (RTAA*).
    lookahead
        Most expansions of one A* lookahead.
    budget
        Time limit, total expansion limit and cancellation, checked between
        iterations; when one ends the result is ``budget_exhausted`` with the
        trajectory executed so far.
    on_iteration
        Debug hook, called after every iteration with an :class:`IterationView`
        (tests use it to watch the learned h); ``None`` in normal use.
    deadline_ns
        Absolute ``perf_counter_ns`` deadline replacing the budget's time limit
        counted from here (a planner passes the one it took at ``plan()`` entry).

    Returns
    -------
    PlanResult
        ``path`` is the executed trajectory, revisits included. ``extras`` holds
        ``max_iteration_expansions``, ``max_iteration_ms`` (wall time of the
        slowest iteration, call overhead included), ``trajectory_moves`` and
        ``flood_visits`` (states popped by the unreachability floods).

    The search owns its arrays; :func:`plan_realtime` instead borrows its thread's
    reused set (:mod:`~gridpilot.plugins.kernels.workspace`).
    """
    arrays = Arrays.make(space.size, False)
    return _search(space, arrays, new_counters(3), np.zeros(6, dtype=np.int64), rule=rule,
                   lookahead=lookahead, budget=budget, on_iteration=on_iteration,
                   deadline_ns=deadline_ns)  # fmt: skip


def _search(
    space: SearchSpace,
    arrays: Arrays,
    counters: I64,
    flood: I64,
    *,
    rule: int,
    lookahead: int,
    budget: Budget,
    on_iteration: Callable[[IterationView], None] | None,
    deadline_ns: int | None,
) -> PlanResult:
    # ``arrays`` holds exactly ``space.size`` cells; ``counters`` and ``flood`` are
    # zeroed, and say afterwards what a reused set's reset must undo.
    if lookahead < 1:
        raise ValueError("lookahead must be at least 1")
    if deadline_ns is None:
        deadline_ns = budget.deadline_ns()
    n = space.size
    h, state, mark, g, parent, pos, queue, seen = (
        arrays.h, arrays.state, arrays.mark, arrays.g, arrays.parent, arrays.pos,
        arrays.queue, arrays.seen,
    )  # fmt: skip
    # The per-lookahead arrays are small for usual lookaheads (48 KB at 250) and
    # filled from the front, so they are allocated per call.
    cap = min(n, 8 * lookahead + 1)
    k1 = np.empty(cap, dtype=np.float64)
    k2 = np.empty(cap, dtype=np.float64)
    items = np.empty(cap, dtype=np.int32)
    touched = np.empty(cap, dtype=np.int32)
    closed = np.empty(min(n, lookahead), dtype=np.int32)
    saved = np.empty(min(n, lookahead), dtype=np.float64)
    # One iteration adds at most min(lookahead, n) moves; grow before a call if needed.
    grow = min(lookahead, n) + 1
    trajectory = [np.empty(max(1024, 2 * grow), dtype=np.int64)]
    trajectory[0][0] = space.start
    counters[AGENT] = space.start
    counters[TRAJ_LEN] = 1
    if space.start != space.goal:
        mark[space.start] = _FROM_START
        mark[space.goal] = _FROM_GOAL
        queue[0] = space.start
        queue[n - 1] = space.goal
        flood[F_TAIL_S] = flood[F_TAIL_G] = 1
    flood_limit = max(1, lookahead // 4)
    mode = movement_mode(space)
    # iterations, most expansions of one, longest one (ns)
    stats = [0, 0, 0]

    def step(limit: int) -> int:
        # One lookahead iteration per call: the driver reads the clock after each.
        traj = trajectory[0]
        if int(counters[TRAJ_LEN]) + grow > traj.shape[0]:
            traj = trajectory[0] = np.concatenate([traj, np.empty_like(traj)])
        t0 = time.perf_counter_ns()
        code = _iterate(
            space.free, space.offsets, space.costs, space.side_a, space.side_b,
            space.wp, space.goal, space.hkind, rule, min(limit, lookahead),
            h, g, parent, state, k1, k2, items, pos, touched, closed, saved,
            traj, counters, mark, queue, flood, flood_limit, mode, STRAIGHT_SIDES,
            STEP_DX, STEP_DY, seen,
        )  # fmt: skip
        stats[0] += 1
        stats[1] = max(stats[1], int(counters[ITER_EXPANSIONS]))
        stats[2] = max(stats[2], time.perf_counter_ns() - t0)
        if on_iteration is not None:
            agent = space.cell(int(counters[AGENT]))
            view = IterationView(stats[0], agent, int(counters[ITER_EXPANSIONS]), h)
            on_iteration(view)
        return {_REACHED: FOUND, _MOVED: PAUSED, _NO_PATH: EXHAUSTED}[int(code)]

    code = FOUND
    if space.start != space.goal:
        code = run_in_slices(step, counters, budget, deadline_ns, slice_expansions=lookahead)

    def path() -> NDArray[np.int64]:
        return space.cells(trajectory[0][: int(counters[TRAJ_LEN])])

    return search_result(
        code,
        counters,
        path,
        path_on_budget=True,
        lookahead_iterations=stats[0],
        extras={
            "max_iteration_expansions": float(stats[1]),
            "max_iteration_ms": stats[2] / 1e6,
            "trajectory_moves": float(counters[TRAJ_LEN] - 1),
            "flood_visits": float(flood[F_VISITS]),
        },
    )


class LookaheadParams(PlannerParams):
    """The parameters LRTA* and RTAA* share: the lookahead, 250 as in the paper."""

    lookahead: int = pydantic.Field(
        250,
        ge=1,
        le=1_000_000,
        description="most A* expansions per lookahead iteration",
        json_schema_extra=role(ParamRole.LOOKAHEAD),
    )


def plan_realtime(
    planner: Planner, problem: Problem, budget: Budget, *, rule: int, lookahead: int
) -> PlanResult:
    """The whole ``plan()`` of a real-time planner; the deadline is taken first.

    The padded grid is the shared one (the search only reads it) and the per-cell
    arrays are the thread's reused set (:mod:`~gridpilot.plugins.kernels.workspace`).
    """
    deadline = budget.deadline_ns()
    planner.check_problem(problem)
    space = SearchSpace.for_plan(problem)
    n = space.size
    arrays, kept = workspace.acquire(KIND, n, Arrays.make)
    used = arrays.view(n)
    counters = new_counters(3)  # TOUCHED: how many of used.seen to reset, at any point
    flood = np.zeros(6, dtype=np.int64)  # the queue's two ends: the marks to reset

    def reset() -> None:
        _unmark(used.h, used.seen, int(counters[TOUCHED]), used.mark, used.queue, flood)

    try:
        return _search(space, used, counters, flood, rule=rule, lookahead=lookahead,
                       budget=budget, on_iteration=None, deadline_ns=deadline)  # fmt: skip
    finally:
        if kept:
            workspace.release(KIND, arrays, reset)

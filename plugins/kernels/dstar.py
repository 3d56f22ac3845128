"""Focussed D* (Stentz 1995): compiled PROCESS-STATE loop, MODIFY-COST and a session.

The search runs backward from the goal. Every state ``X`` has ``h(X)`` (path cost
from ``X`` to the goal along back-pointers ``b``), ``k(X)`` (the smallest ``h(X)``
since ``X`` was last put on OPEN) and a tag (NEW, OPEN, CLOSED). A state with
``k(X) < h(X)`` is a RAISE state (its cost went up and the rise must spread to its
children); ``k(X) == h(X)`` is a LOWER state (its cost is settled or went down).

Focussing: OPEN is ordered by the biased value ``fB(X) = k(X) + g(X, R) + d_curr``,
ties by ``k``; ``g`` is the problem's heuristic between ``X`` and the robot ``R``,
shrunk by the factor ``FOCUS_SHRINK = 1 / (1 + 1e-6)`` (still consistent). The
shrink matters: D* needs a state's pending-RAISE ancestor ``Z`` to be processed
before the state ``Y`` itself, and with the exact heuristic the two can tie on ``f``
(open ground), leaving only the ``k`` tie-break, which float noise in ``fB`` can
invert; a LOWER ``Y`` processed first spreads its stale cost, a back-pointer cycle
forms and costs "count to infinity" on a walled-off goal. With the shrunk heuristic
``f(Z) <= f(Y) - 1e-6 * c(Y, Z)``, a margin far above float noise.

When the robot moves from ``R_prev`` to ``R``, ``d_curr`` grows by
``g(R_prev, R) + BIAS_EPSILON`` and the focus id grows by one; a queued state keeps
the focus id it was queued under, and its old ``fB`` is a strict lower bound of its
value under the new focus (triangle inequality of the heuristic), so MIN-STATE
re-keys stale states lazily when they reach the top, without expanding them.

Termination (the subtle part): the paper goes on while ``val < COST(R)``, with
``val = (f, k)`` of the top state under the current focus and ``COST(R) = (h(R),
h(R))``. Since ``k <= f``, that is "some queued state has ``f <= h(R)`` and ``k <
h(R)``", and the tie ``f == h(R)`` matters: a RAISE state on the robot's own chain has
``f == k + g == h(R)`` whenever the heuristic is exact along the chain (open ground),
and stopping there returns a chain through a state whose cost just went up. Float
sums of the same costs in another order differ by an ulp, so the heap may even put
the robot ahead of a state it truly ties with. So processing goes on while ``R`` is
NEW or the top has ``f <= h(R) + COST_EPS``; the only state past the paper's stopping
point that this expands is the robot itself (any other state with ``k >= h(R)`` has
``f >= h(R) + 1``). The paper's first loop (until the start is CLOSED) is the same
test, which also covers a robot moved onto a state the search never reached.

Infinite costs: an edge into or out of a blocked cell (or one whose diagonal a
blocked side cell forbids) costs ``inf``. A NEW state offered an infinite value
stays NEW (it knows nothing useful yet) and a state whose key would be ``inf`` is not
queued: it would only ever be popped after every finite state, and processing it
cannot lower anything. Comparisons of path costs use the tolerance ``COST_EPS`` of
:mod:`gridpilot.plugins.kernels.space`, far below any real difference of two grid path costs
(sums of 1 and sqrt(2)) yet far above float rounding, so equal costs reached along
different sums do not start spurious RAISE waves.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.errors import PlannerFault
from gridpilot.plugins.kernels.changes import affected_vertices, max_affected_vertices
from gridpilot.plugins.kernels.heap import heap_arrays, heap_pop, heap_push
from gridpilot.plugins.kernels.session import SearchSession
from gridpilot.plugins.kernels.slicing import EXHAUSTED, FOUND, PAUSED
from gridpilot.plugins.kernels.space import COST_EPS, costs_differ, heuristic

__all__ = [
    "BIAS_EPSILON",
    "CLOSED",
    "NEW",
    "OPEN",
    "DStarSession",
]

# Annotations for the kernels (numba ignores them; mypy reads them).
U8 = NDArray[np.uint8]
I32 = NDArray[np.int32]
I64 = NDArray[np.int64]
F64 = NDArray[np.float64]

NEW, OPEN, CLOSED = 0, 1, 2
#: The paper's epsilon added to ``d_curr`` per robot move: makes stale keys strict
#: lower bounds, so a stale state never wins a tie against a current one.
BIAS_EPSILON = 1e-6
#: The focusing heuristic is the problem's heuristic times this factor (itself a
#: consistent heuristic). It makes a state's pending-RAISE ancestor sort strictly
#: ahead of it, by a margin far above float noise (see the module docstring).
FOCUS_SHRINK = 1.0 / (1.0 + 1e-6)
INF = np.inf


# -- compiled core ---------------------------------------------------------------------


@njit(cache=True, nogil=True, inline="always")
def _cost(free: U8, costs: F64, side_a: I64, side_b: I64, p: int, k: int, q: int) -> float:
    if free[p] == 0 or free[q] == 0 or free[p + side_a[k]] == 0 or free[p + side_b[k]] == 0:
        return INF
    c: float = costs[k]
    return c


@njit(cache=True, nogil=True, inline="always")
def _g(p: int, robot: int, wp: int, hkind: int) -> float:
    return heuristic(p, robot, wp, hkind) * FOCUS_SHRINK


@njit(cache=True, nogil=True, inline="always")
def _clearly_less(f1: float, k1: float, f2: float, k2: float) -> bool:
    # (f1, k1) < (f2, k2) lexicographically, with f values within COST_EPS counted as a tie:
    # sums of the same costs in another order differ by rounding, never by COST_EPS.
    return f1 < f2 - COST_EPS or (f1 <= f2 + COST_EPS and k1 < k2 - COST_EPS)


@njit(cache=True, nogil=True, inline="always")
def _insert(
    x: int, h_new: float, wp: int, hkind: int, robot: int, focus_id: int, d_curr: float,
    h: F64, kk: F64, tag: U8, r: I32, k1: F64, k2: F64, items: I32, pos: I32, size: int,
    counters: I64,
) -> int:  # fmt: skip
    """The paper's INSERT(X, h_new); returns the new heap size."""
    t = tag[x]
    if t == NEW:
        kx = h_new
    elif t == OPEN:
        kx = min(kk[x], h_new)
    else:
        kx = min(h[x], h_new)
    h[x] = h_new
    if kx == INF:
        # Only NEW or CLOSED states can get here (an OPEN key is finite): leave them be.
        return size
    if t == NEW:
        counters[3] += 1
    kk[x] = kx
    tag[x] = OPEN
    r[x] = focus_id
    size = heap_push(
        k1, k2, items, pos, size, x, kx + _g(x, robot, wp, hkind) + d_curr, kx, pos[x]
    )
    counters[1] += 1
    if size > counters[2]:
        counters[2] = size
    return size


@njit(cache=True, nogil=True)
def _process(
    free: U8, offsets: I64, costs: F64, side_a: I64, side_b: I64, wp: int, hkind: int,
    robot: int, focus_id: int, d_curr: float, h: F64, kk: F64, tag: U8, b: I32, r: I32,
    k1: F64, k2: F64, items: I32, pos: I32, heap_size: I64, counters: I64, limit: int,
) -> int:  # fmt: skip
    """Run PROCESS-STATE until the robot's path is settled, OPEN runs dry, or ``limit``."""
    size = heap_size[0]
    done = 0
    n_moves = offsets.shape[0]
    while True:
        # MIN-STATE: re-key states queued under an older focus (no expansion).
        while size > 0:
            top = items[0]
            if r[top] == focus_id:
                break
            r[top] = focus_id
            key = kk[top] + _g(top, robot, wp, hkind) + d_curr
            size = heap_push(k1, k2, items, pos, size, top, key, kk[top], pos[top])
        fval = INF
        kval = INF
        if size > 0:
            kval = kk[items[0]]
            fval = kval + _g(items[0], robot, wp, hkind)
        if tag[robot] != NEW:
            hr = h[robot]
            # Stop once no queued state ties with or beats the robot: ties on f must be
            # processed (a RAISE state on the robot's chain can tie with it), and the
            # heap's float order may put the robot ahead of a state it truly ties with.
            if size == 0 or fval > hr + COST_EPS:
                heap_size[0] = size
                return FOUND if hr < INF else EXHAUSTED
        elif size == 0:
            heap_size[0] = size
            return EXHAUSTED
        if done >= limit:
            heap_size[0] = size
            return PAUSED

        # PROCESS-STATE on the top state x, with val = (fval, kval).
        x, size = heap_pop(k1, k2, items, pos, size)
        tag[x] = CLOSED
        done += 1
        counters[0] += 1
        hx = h[x]
        # Move tests are written out in each loop (an inlined helper returning an
        # `or` chain compiles to much slower code); a blocked x has no edges at all.
        xfree = free[x] != 0
        if hx > kval + COST_EPS:
            # RAISE: try to lower h(x) through neighbours already settled below val.
            for k in range(n_moves):
                y = x + offsets[k]
                if tag[y] == NEW:
                    continue
                c = INF
                if xfree and free[y] and free[x + side_a[k]] and free[x + side_b[k]]:
                    c = costs[k]
                hy = h[y]
                fy = hy + _g(y, robot, wp, hkind)
                if _clearly_less(fy, hy, fval, kval) and hx > hy + c + COST_EPS:
                    b[x] = y
                    hx = hy + c
                    h[x] = hx
        if hx <= kval + COST_EPS:
            # LOWER: pass the (settled or lowered) cost on to every neighbour it improves.
            for k in range(n_moves):
                y = x + offsets[k]
                c = INF
                if xfree and free[y] and free[x + side_a[k]] and free[x + side_b[k]]:
                    c = costs[k]
                nv = hx + c
                t = tag[y]
                if t == NEW:
                    if nv < INF:
                        b[y] = x
                        size = _insert(
                            y, nv, wp, hkind, robot, focus_id, d_curr,
                            h, kk, tag, r, k1, k2, items, pos, size, counters,
                        )  # fmt: skip
                    continue
                hy = h[y]
                if (b[y] == x and costs_differ(hy, nv)) or (b[y] != x and hy > nv + COST_EPS):
                    b[y] = x
                    size = _insert(
                        y, nv, wp, hkind, robot, focus_id, d_curr,
                        h, kk, tag, r, k1, k2, items, pos, size, counters,
                    )  # fmt: skip
        else:
            # Still RAISE: push the rise to x's children, and queue what could lower x.
            for k in range(n_moves):
                y = x + offsets[k]
                c = INF
                if xfree and free[y] and free[x + side_a[k]] and free[x + side_b[k]]:
                    c = costs[k]
                nv = hx + c
                t = tag[y]
                if t == NEW:
                    if nv < INF:
                        b[y] = x
                        size = _insert(
                            y, nv, wp, hkind, robot, focus_id, d_curr,
                            h, kk, tag, r, k1, k2, items, pos, size, counters,
                        )  # fmt: skip
                    continue
                hy = h[y]
                if b[y] == x and costs_differ(hy, nv):
                    b[y] = x
                    size = _insert(
                        y, nv, wp, hkind, robot, focus_id, d_curr,
                        h, kk, tag, r, k1, k2, items, pos, size, counters,
                    )  # fmt: skip
                elif b[y] != x and hy > nv + COST_EPS:
                    # x can lower y: queue x again as a LOWER state (k = h(x)).
                    size = _insert(
                        x, hx, wp, hkind, robot, focus_id, d_curr,
                        h, kk, tag, r, k1, k2, items, pos, size, counters,
                    )  # fmt: skip
                elif b[y] != x and hx > hy + c + COST_EPS and t == CLOSED:
                    fy = hy + _g(y, robot, wp, hkind)
                    if not _clearly_less(fy, hy, fval, kval):
                        # y could lower x but is not settled below val: reopen it (when in
                        # doubt: reopening only costs an expansion, trusting y could loop).
                        size = _insert(
                            y, hy, wp, hkind, robot, focus_id, d_curr,
                            h, kk, tag, r, k1, k2, items, pos, size, counters,
                        )  # fmt: skip


@njit(cache=True, nogil=True)
def _modify_cell(
    free: U8, offsets: I64, side_a: I64, side_b: I64, wp: int, hkind: int, robot: int,
    focus_id: int, d_curr: float, h: F64, kk: F64, tag: U8, r: I32, k1: F64, k2: F64,
    items: I32, pos: I32, heap_size: I64, counters: I64, p: int, now_free: int,
    affected: I64,
) -> None:  # fmt: skip
    """Toggle cell ``p`` and MODIFY-COST every edge that changes with it."""
    free[p] = now_free
    n = affected_vertices(offsets, side_a, side_b, p, affected)
    size = heap_size[0]
    for i in range(n):
        # An arc changed that leads to x (the graph is symmetric, so the arcs' heads
        # are the affected vertices): the paper queues the state the arc leads to
        # (its cost is what the tail's h is built on), if it is CLOSED.
        x = affected[i]
        if tag[x] == CLOSED:
            size = _insert(
                x, h[x], wp, hkind, robot, focus_id, d_curr,
                h, kk, tag, r, k1, k2, items, pos, size, counters,
            )  # fmt: skip
    heap_size[0] = size


@njit(cache=True, nogil=True)
def _modify_cells(
    free: U8, offsets: I64, side_a: I64, side_b: I64, wp: int, hkind: int, robot: int,
    focus_id: int, d_curr: float, h: F64, kk: F64, tag: U8, r: I32, k1: F64, k2: F64,
    items: I32, pos: I32, heap_size: I64, counters: I64, cells: I64, blocked: U8,
    affected: I64,
) -> int:  # fmt: skip
    """:func:`_modify_cell` for each of ``cells`` that changes, in order; how many did."""
    changed = 0
    for i in range(cells.shape[0]):
        now_free = 0 if blocked[i] != 0 else 1
        if free[cells[i]] == now_free:
            continue
        _modify_cell(free, offsets, side_a, side_b, wp, hkind, robot, focus_id, d_curr,
                     h, kk, tag, r, k1, k2, items, pos, heap_size, counters, cells[i],
                     now_free, affected)  # fmt: skip
        changed += 1
    return changed


@njit(cache=True, nogil=True)
def _trace(
    free: U8, offsets: I64, costs: F64, side_a: I64, side_b: I64, h: F64, b: I32,
    robot: int, goal: int, out: I64,
) -> int:  # fmt: skip
    """Follow back-pointers from ``robot``; returns the length, or a negative code.

    -1: a pointer is missing, not a neighbour, or the chain loops; -2: an illegal
    move; -3: ``h`` is not the cost of the move plus ``h`` of the next state.
    """
    p = robot
    n = 0
    while True:
        out[n] = p
        n += 1
        if p == goal:
            return n
        q = b[p]
        if q < 0 or n >= out.shape[0]:
            return -1
        move = -1
        for k in range(offsets.shape[0]):
            if p + offsets[k] == q:
                move = k
                break
        if move < 0:
            return -1
        c = _cost(free, costs, side_a, side_b, p, move, q)
        if c == INF:
            return -2
        if abs(h[p] - (h[q] + c)) > 1e-6:
            return -3
        p = q


# -- the session -----------------------------------------------------------------------


class DStarSession(SearchSession):
    """Focussed D* search state kept between replans (a ``PlannerSession``).

    Parameters
    ----------
    problem, planner
        As for :class:`~gridpilot.plugins.kernels.session.SearchSession`.
    focussed
        ``True`` for Focussed D* (keys biased toward the robot); ``False`` for the
        unfocussed D* of 1994 (keys are ``k`` alone, a Dijkstra wave from the goal).

    Notes
    -----
    Opening a session only queues the goal (``h = 0``). Each :meth:`replan` after
    the first moves the robot (new focus, ``d_curr`` bias), applies MODIFY-COST to
    every edge the cell changes affect and continues PROCESS-STATE (see
    :class:`~gridpilot.plugins.kernels.session.SearchSession`).
    """

    #: ``touched`` counts states ever made non-NEW, over the whole session.
    PER_SEARCH_COUNTERS: ClassVar[int] = 3

    def __init__(self, problem: Problem, *, planner: str, focussed: bool = True) -> None:
        super().__init__(problem, planner=planner, fixed_start=None)
        space = self._space
        self._hkind = space.hkind if focussed else 0
        n = space.size
        self._h = np.full(n, np.inf, dtype=np.float64)
        self._k = np.full(n, np.inf, dtype=np.float64)
        self._tag = np.zeros(n, dtype=np.uint8)
        self._b = np.full(n, -1, dtype=np.int32)
        self._r = np.zeros(n, dtype=np.int32)
        # pos comes zeroed (the heap's ABSENT): every state starts off the queue.
        self._k1, self._k2, self._items, self._pos = heap_arrays(n, n)
        self._heap_size = np.zeros(1, dtype=np.int64)
        self._affected = np.empty(max_affected_vertices(space.offsets), dtype=np.int64)
        self._trace_buf = np.empty(n, dtype=np.int64)
        self._focus_id = 0
        self._d_curr = 0.0
        self._heap_size[0] = _insert(
            space.goal, 0.0, space.wp, self._hkind, space.start, 0, 0.0,
            self._h, self._k, self._tag, self._r, self._k1, self._k2, self._items,
            self._pos, 0, self._counters,
        )  # fmt: skip

    @property
    def d_curr(self) -> float:
        """The accumulated focus bias: heuristic distance the robot moved, plus epsilons."""
        return self._d_curr

    def _move_start(self, old: int, new: int) -> None:
        if self._hkind != 0:
            # The robot moved: new focus, and the bias grows by how far it went.
            self._d_curr += float(_g(old, new, self._space.wp, self._hkind)) + BIAS_EPSILON
            self._focus_id += 1

    def _apply_changes(self, flat: I64, blocked: U8) -> bool:
        space = self._space
        return bool(
            _modify_cells(
                space.free, space.offsets, space.side_a, space.side_b, space.wp,
                self._hkind, space.index(self._start), self._focus_id, self._d_curr,
                self._h, self._k, self._tag, self._r, self._k1, self._k2, self._items,
                self._pos, self._heap_size, self._counters, flat, blocked,
                self._affected,
            )
        )  # fmt: skip

    def _step(self, limit: int) -> int:
        space = self._space
        return int(
            _process(
                space.free, space.offsets, space.costs, space.side_a, space.side_b,
                space.wp, self._hkind, space.index(self._start), self._focus_id,
                self._d_curr, self._h, self._k, self._tag, self._b, self._r,
                self._k1, self._k2, self._items, self._pos, self._heap_size,
                self._counters, limit,
            )
        )  # fmt: skip

    def _path(self) -> NDArray[np.int64]:
        space = self._space
        n = int(
            _trace(
                space.free, space.offsets, space.costs, space.side_a, space.side_b,
                self._h, self._b, space.index(self._start), space.goal, self._trace_buf,
            )
        )  # fmt: skip
        if n < 0:
            reason = {-1: "a broken or looping back-pointer", -2: "an illegal move"}.get(
                n, "h inconsistent with the move costs"
            )
            raise PlannerFault(self._planner, f"back-pointer chain from the start has {reason}")
        return space.cells(self._trace_buf[:n])

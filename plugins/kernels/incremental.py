"""Incremental search over ``g`` and ``rhs`` arrays: the engine of LPA* and D* Lite.

Every cell ``s`` keeps its distance estimate ``g(s)`` and the one-step lookahead
``rhs(s) = min over neighbours s' of c(s, s') + g(s')`` (0 at the search's
*source*); the queue holds exactly the locally inconsistent cells, keyed
``[min(g, rhs) + h(s, target) + km; min(g, rhs)]``. LPA* searches forward (source =
start, target = goal, ``km = 0``); D* Lite backward (source = goal, target = the
current start, ``km`` grows by ``h(s_last, s_start)`` when the start moves). Moves
and their reverses pass the same side cells, so ``c(s, s') = c(s', s)``.

:func:`compute_shortest_path` is ComputeShortestPath in the optimized form of Koenig
and Likhachev (2002): ``rhs`` is lowered in place after an over-consistent expansion
and recomputed only for neighbours whose ``rhs`` came through the cell just raised.
It runs while ``TopKey < Key(target)`` or the target is inconsistent (with
``strict``, D* Lite's ``rhs(s_start) > g(s_start)``); a popped cell with a stale key
(older ``km``) is re-queued, not expanded. Costs are compared within
:data:`~gridpilot.plugins.kernels.space.COST_EPS`: equal costs summed along
different routes differ by an ulp, and compared exactly each ulp would start a wave
of needless re-expansions. The hot loop is written like best_first's (each cell read
once, straight neighbours kept as bits for the diagonals, counters in locals).

:func:`apply_cell_change` restores the ``rhs`` invariant after one cell toggled: for
every vertex with an edge whose legality reads that cell
(:func:`~gridpilot.plugins.kernels.changes.affected_vertices`), ``rhs`` is recomputed
from scratch under the new costs (at most 9 x 8 neighbour reads per toggle, and no
edge's old cost is needed) and the vertex re-queued if that made it inconsistent.

No array is initialised in O(cells): a cell reads as ``g = rhs = inf``, off the
queue, until ``stamp`` (``np.zeros``) says it was initialised, and every read of a
cell that may never have been written goes through that test, so a replanning
session sees exactly the state a fully initialised one would.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.errors import PlannerFault
from gridpilot.plugins.kernels.changes import affected_vertices, max_affected_vertices
from gridpilot.plugins.kernels.heap import ABSENT, heap_arrays, heap_pop, heap_push, heap_remove
from gridpilot.plugins.kernels.session import SearchSession
from gridpilot.plugins.kernels.slicing import EXHAUSTED, FOUND, PAUSED
from gridpilot.plugins.kernels.space import (
    COST_EPS,
    MODE_FOUR,
    MODE_OCTILE,
    STEP_DX,
    STEP_DY,
    STRAIGHT_SIDES,
    costs_differ,
    heuristic,
    heuristic_xy,
    movement_mode,
)

__all__ = [
    "KEY_TOLERANCE",
    "TRACE_BROKEN",
    "TRACE_NO_PATH",
    "IncrementalSession",
    "apply_cell_change",
    "apply_cell_changes",
    "compute_shortest_path",
    "trace_path",
]

U8 = NDArray[np.uint8]
I32 = NDArray[np.int32]
I64 = NDArray[np.int64]
F64 = NDArray[np.float64]

TRACE_NO_PATH, TRACE_BROKEN = -1, -2
#: Relative slack on the termination test's key comparison (see compute_shortest_path).
KEY_TOLERANCE = 1e-9
INF = np.inf
#: ``stamp`` of a cell initialised (g = rhs = inf, off the queue) but not touched by
#: any search yet; 0 means never initialised, a positive value the search (``mark``)
#: that last touched it.
FRESH = -1


@njit(cache=True, nogil=True, inline="always")
def _moves_from(free: U8, p: int, n_moves: int) -> int:
    # A blocked cell keeps its g/rhs slots but has no edges at all, in or out. (The
    # move tests are written out in each loop: numba compiles an inlined helper for
    # them to slower code.)
    return n_moves if free[p] != 0 else 0


@njit(cache=True, nogil=True, inline="always")
def _init(stamp: I32, g: F64, rhs: F64, pos: I32, s: int) -> None:
    # The state arrays are not initialised in O(cells) (np.empty: on a large map the
    # pages are only mapped when first written); a cell is set to g = rhs = inf, off
    # the queue, the first time anything writes it or queues it. Reads of a cell that
    # may never have been written test stamp first (_g_of, or inline).
    if stamp[s] == 0:
        g[s] = INF
        rhs[s] = INF
        pos[s] = ABSENT
        stamp[s] = FRESH


@njit(cache=True, nogil=True, inline="always")
def _g_of(stamp: I32, g: F64, s: int) -> float:
    return g[s] if stamp[s] != 0 else INF


@njit(cache=True, nogil=True, inline="always")
def _best_neighbour(
    free: U8, offsets: I64, costs: F64, mode: int, sides: I64, g: F64, stamp: I32, s: int
) -> tuple[float, int]:
    # min over legal neighbours q of c(s, q) + g(q), and the first q attaining it (-1
    # if none is finite): rhs(s) when recomputed, and the path trace's next step.
    best = INF
    arg = -1
    straight = 0
    for k in range(_moves_from(free, s, offsets.shape[0])):
        q = s + offsets[k]
        if free[q] == 0:
            continue
        if k < 4:
            straight |= 1 << k
        elif mode == MODE_OCTILE and (straight & sides[k]) != sides[k]:
            continue
        c = costs[k] + _g_of(stamp, g, q)
        if c < best:
            best = c
            arg = q
    return best, arg


@njit(cache=True, nogil=True, inline="always")
def _touch(stamp: I32, mark: int, s: int) -> int:
    # Only for a cell already initialised (stamp != 0); 1 if search `mark` had not
    # touched it yet (the caller counts it, in a local: see compute_shortest_path).
    if stamp[s] != mark:
        stamp[s] = mark
        return 1
    return 0


@njit(cache=True, nogil=True, inline="always")
def _update_vertex(
    g: F64, rhs: F64, k1: F64, k2: F64, items: I32, pos: I32, size: int, s: int,
    h: float, km: float, generated: int, peak: int,
) -> tuple[int, int, int]:  # fmt: skip
    """UpdateVertex: queue ``s`` (``h`` = its heuristic) if inconsistent, else dequeue.

    Returns the new queue size and the counters ``generated`` (cells that entered
    the queue) and ``peak`` (largest size after a push) brought up to date.
    """
    gs = g[s]
    rs = rhs[s]
    if costs_differ(gs, rs):
        m = min(gs, rs)
        if pos[s] == ABSENT:
            generated += 1
        size = heap_push(k1, k2, items, pos, size, s, m + h + km, m, pos[s])
        if size > peak:
            peak = size
    elif pos[s] != ABSENT:
        size = heap_remove(k1, k2, items, pos, size, s)
    return size, generated, peak


@njit(cache=True, nogil=True)
def compute_shortest_path(
    free: U8, offsets: I64, costs: F64, mode: int, sides: I64, dxs: I64, dys: I64,
    wp: int, hkind: int, source: int, target: int, km: float, strict: int,
    g: F64, rhs: F64, k1: F64, k2: F64, items: I32, pos: I32, heap_size: I64,
    counters: I64, stamp: I32, mark: int, limit: int,
) -> int:  # fmt: skip
    """ComputeShortestPath; returns FOUND when done (path or not), PAUSED after ``limit``.

    ``mode`` is the table's :func:`gridpilot.plugins.kernels.space.movement_mode`, ``sides``,
    ``dxs`` and ``dys`` are ``STRAIGHT_SIDES``, ``STEP_DX`` and ``STEP_DY``.
    ``counters[0]`` counts expansions (pops that changed ``g``); a pop that only
    refreshes a stale key is not one.
    """
    # The counters live in locals during the loop: stores into an array the compiler
    # cannot prove apart from the state arrays are kept in memory and force reloads.
    expansions = counters[0]
    generated = counters[1]
    peak = counters[2]
    touched = counters[3]
    _init(stamp, g, rhs, pos, target)
    ty = target // wp
    tx = target - ty * wp
    size = heap_size[0]
    done = 0
    n_moves = 4 if mode == MODE_FOUR else 8
    # A queued key is recomputed whenever its cell's g or rhs changes, so it can only
    # be stale (differ from the key computed now) if km or the target changed since
    # it was pushed. km only grows, by h(s_last, s_start) >= 1 whenever the start
    # moves, so km == 0 means neither ever changed: every queued key is bit for bit
    # the one the refresh test would compute (the same expression on the same
    # values), the test could never fire, and it is skipped.
    check_keys = km != 0.0
    code = FOUND
    while True:
        if size > 0:
            t1 = k1[0]
            t2 = k2[0]
        else:
            t1 = INF
            t2 = INF
        m = min(g[target], rhs[target])
        s1 = m + km  # h(target, target) = 0
        if s1 < INF:
            # Keys that tie in exact arithmetic differ by a few ulps in floats (g + h is
            # rounded once, g(target) summed along another route), and a tied key with a
            # smaller k2 can then hide one ulp below a top whose k2 is larger: stopping
            # there left stale g values on the traced path. So a first component within
            # the tolerance counts as a tie won by the queue, whatever k2 says; at the
            # stop every queued key is then truly above Key(target). In exact arithmetic
            # this only adds the expansions of the target-tied keys with larger k2.
            top_less = t1 <= s1 + KEY_TOLERANCE * (1.0 + s1)
        else:
            top_less = t1 < s1 or (t1 == s1 and t2 < m)
        if strict:
            go = top_less or rhs[target] > g[target] + COST_EPS
        else:
            go = top_less or costs_differ(rhs[target], g[target])
        if not go or size == 0:
            break
        if done >= limit:
            code = PAUSED
            break
        u = items[0]
        uy = u // wp
        ux = u - uy * wp
        if check_keys:
            mu = min(g[u], rhs[u])
            new1 = mu + heuristic_xy(ux - tx, uy - ty, hkind) + km
            if t1 < new1 or (t1 == new1 and t2 < mu):
                # The key was computed under an older km (or start): refresh it, no
                # expansion.
                size = heap_push(k1, k2, items, pos, size, u, new1, mu, pos[u])
                continue
        _, size = heap_pop(k1, k2, items, pos, size)  # u, peeked above
        done += 1
        expansions += 1
        touched += _touch(stamp, mark, u)
        gu = rhs[u]
        g_old = g[u]
        over = g_old > gu
        g[u] = gu if over else INF
        # Legality in the movement model's own terms, each cell read once: a move needs
        # its target free and, without corner cutting, a diagonal also the two straight
        # neighbours it passes between, whose freeness the straight moves (k < 4, taken
        # first) leave as bits. (With corner cutting the table's side cells are u
        # itself, free here; 4-connected grids have no diagonals.)
        straight = 0
        for k in range(_moves_from(free, u, n_moves)):
            s = u + offsets[k]
            if free[s] == 0:
                continue
            if k < 4:
                straight |= 1 << k
            elif mode == MODE_OCTILE and (straight & sides[k]) != sides[k]:
                continue
            if over:
                # rhs(s) can only drop, to costs[k] + g(u). The source is never lowered
                # (its rhs is 0 and every move costs at least 1), so it needs no test.
                c = costs[k] + gu
                st = stamp[s]
                if st == 0:
                    # Never initialised (g = rhs = inf, off the queue): c < inf, so it
                    # is lowered and touched, with no read of its state.
                    g[s] = INF
                    gs = INF
                    at = ABSENT  # its pos is garbage: heap_push writes it
                    queued = False
                    stamp[s] = mark
                    touched += 1
                elif c < rhs[s] - COST_EPS:
                    gs = g[s]
                    at = pos[s]
                    queued = at != ABSENT
                    if st != mark:
                        stamp[s] = mark
                        touched += 1
                else:
                    continue
                rhs[s] = c
                # UpdateVertex(s) written out: g(s) and pos(s) are known here.
                if not costs_differ(gs, c):
                    if queued:
                        size = heap_remove(k1, k2, items, pos, size, s)
                    continue
                m = min(gs, c)
                key1 = m + heuristic_xy(ux + dxs[k] - tx, uy + dys[k] - ty, hkind) + km
                if not queued:
                    generated += 1
                size = heap_push(k1, k2, items, pos, size, s, key1, m, at)
                if size > peak:
                    peak = size
                continue
            # Only a neighbour whose rhs came through u can have lost it.
            # (A never-initialised neighbour has rhs = inf, and g_old is finite.)
            if s != source and stamp[s] != 0 and not costs_differ(rhs[s], costs[k] + g_old):
                rhs[s] = _best_neighbour(free, offsets, costs, mode, sides, g, stamp, s)[0]
                touched += _touch(stamp, mark, s)
                hs = heuristic_xy(ux + dxs[k] - tx, uy + dys[k] - ty, hkind)
                size, generated, peak = _update_vertex(
                    g, rhs, k1, k2, items, pos, size, s, hs, km, generated, peak
                )
        if not over:
            hu = heuristic_xy(ux - tx, uy - ty, hkind)
            size, generated, peak = _update_vertex(
                g, rhs, k1, k2, items, pos, size, u, hu, km, generated, peak
            )
    heap_size[0] = size
    counters[0] = expansions
    counters[1] = generated
    counters[2] = peak
    counters[3] = touched
    if code == PAUSED:
        return PAUSED
    return FOUND if rhs[target] < INF else EXHAUSTED


@njit(cache=True, nogil=True, inline="always")
def _refresh(
    free: U8, offsets: I64, costs: F64, mode: int, sides: I64, wp: int, hkind: int,
    source: int, target: int, km: float, g: F64, rhs: F64, k1: F64, k2: F64,
    items: I32, pos: I32, size: int, counters: I64, stamp: I32, mark: int, u: int,
) -> int:  # fmt: skip
    if u == source:
        return size
    _init(stamp, g, rhs, pos, u)
    best = _best_neighbour(free, offsets, costs, mode, sides, g, stamp, u)[0]
    if costs_differ(best, rhs[u]):
        rhs[u] = best
        counters[3] += _touch(stamp, mark, u)
    h = heuristic(u, target, wp, hkind)
    size, counters[1], counters[2] = _update_vertex(
        g, rhs, k1, k2, items, pos, size, u, h, km, counters[1], counters[2]
    )
    return size


@njit(cache=True, nogil=True)
def apply_cell_change(
    free: U8, offsets: I64, costs: F64, side_a: I64, side_b: I64, mode: int, sides: I64,
    wp: int, hkind: int, source: int, target: int, km: float, g: F64, rhs: F64, k1: F64,
    k2: F64,
    items: I32, pos: I32, heap_size: I64, counters: I64, stamp: I32, mark: int,
    x: int, blocked: bool, scratch: I64,
) -> int:  # fmt: skip
    """Set flat cell ``x`` blocked or free and repair ``rhs`` of every vertex it affects.

    Returns the number of vertices whose out-edges were re-read (0 for a no-op).
    ``scratch`` holds :func:`affected_vertices`' list.
    """
    value = 0 if blocked else 1
    if free[x] == value:
        return 0
    free[x] = value
    size = heap_size[0]
    n = affected_vertices(offsets, side_a, side_b, x, scratch)
    for i in range(n):
        size = _refresh(free, offsets, costs, mode, sides, wp, hkind, source, target, km,
                        g, rhs, k1, k2, items, pos, size, counters, stamp, mark,
                        scratch[i])  # fmt: skip
    heap_size[0] = size
    return n


@njit(cache=True, nogil=True)
def apply_cell_changes(
    free: U8, offsets: I64, costs: F64, side_a: I64, side_b: I64, mode: int, sides: I64,
    wp: int, hkind: int, source: int, target: int, km: float, g: F64, rhs: F64, k1: F64,
    k2: F64,
    items: I32, pos: I32, heap_size: I64, counters: I64, stamp: I32, mark: int,
    cells: I64, blocked: U8, scratch: I64,
) -> int:  # fmt: skip
    """:func:`apply_cell_change` for each of ``cells`` in order; how many changed a cell."""
    changed = 0
    for i in range(cells.shape[0]):
        if apply_cell_change(free, offsets, costs, side_a, side_b, mode, sides, wp, hkind,
                             source, target, km, g, rhs, k1, k2, items, pos, heap_size,
                             counters, stamp, mark, cells[i], blocked[i] != 0,
                             scratch) > 0:  # fmt: skip
            changed += 1
    return changed


@njit(cache=True, nogil=True)
def trace_path(
    free: U8, offsets: I64, costs: F64, mode: int, sides: I64, g: F64, stamp: I32,
    source: int, target: int, out: I64,
) -> int:  # fmt: skip
    """Follow ``argmin over neighbours s' of c(s, s') + g(s')`` from ``target`` to ``source``.

    Writes flat indices into ``out`` (target first) and returns how many; TRACE_NO_PATH
    when a step finds no finite neighbour, TRACE_BROKEN if the walk does not end
    within ``out``'s length (g not decreasing: never expected, reported not looped on).
    """
    p = target
    n = 0
    limit = out.shape[0]
    while True:
        if n >= limit:
            return TRACE_BROKEN
        out[n] = p
        n += 1
        if p == source:
            return n
        _, nxt = _best_neighbour(free, offsets, costs, mode, sides, g, stamp, p)
        if nxt < 0:
            return TRACE_NO_PATH
        p = nxt


_LPA_FIXED_START = (
    "the start cannot move in an LPA* session (its search is rooted at the start); "
    "use D* Lite, or open a new session from the new start"
)


class IncrementalSession(SearchSession):
    """One LPA* session (``backward=False``: rooted at the start, which is fixed) or
    D* Lite session (``backward=True``: rooted at the goal, the start may move).

    Opening a session only queues the source (``rhs(source) = 0``).
    """

    def __init__(self, problem: Problem, *, planner: str, backward: bool) -> None:
        fixed = None if backward else _LPA_FIXED_START
        super().__init__(problem, planner=planner, fixed_start=fixed)
        self._backward = backward
        space = self._space
        n = space.size
        # No O(cells) initialisation: a cell's g, rhs and pos are only meaningful
        # where stamp != 0 (the kernels initialise a cell on first write, see _init).
        self._g = np.empty(n, dtype=np.float64)
        self._rhs = np.empty(n, dtype=np.float64)
        self._k1, self._k2, self._items, self._pos = heap_arrays(n, n)
        self._heap_size = np.zeros(1, dtype=np.int64)
        self._stamp = np.zeros(n, dtype=np.int32)
        self._trace = np.empty(n, dtype=np.int64)
        self._scratch = np.empty(max_affected_vertices(space.offsets), dtype=np.int64)
        self._mode = movement_mode(space)
        self._km = 0.0
        source = space.goal if backward else space.start
        self._g[source] = np.inf
        self._rhs[source] = 0.0
        self._stamp[source] = FRESH
        h0 = float(heuristic(source, self._target(), space.wp, space.hkind))
        self._heap_size[0] = heap_push(
            self._k1, self._k2, self._items, self._pos, 0, source, h0, 0.0, ABSENT
        )

    @property
    def km(self) -> float:
        """D* Lite's key modifier: the heuristic distance the start has moved so far."""
        return self._km

    def _source(self) -> int:
        return self._space.goal if self._backward else self._space.start

    def _target(self) -> int:
        return self._space.index(self._start) if self._backward else self._space.goal

    def _move_start(self, old: int, new: int) -> None:
        # km grows by h(s_last, s_start), s_last being the start of the previous
        # replan: the paper's rule with every replan() as one scan. It is applied on
        # a move without changes too, since this replan() searches toward the new
        # start and the queued keys must stay lower bounds for it.
        space = self._space
        self._km += float(heuristic(old, new, space.wp, space.hkind))

    def _apply_changes(self, flat: I64, blocked: U8) -> bool:
        space = self._space
        return bool(
            apply_cell_changes(
                space.free, space.offsets, space.costs, space.side_a, space.side_b,
                self._mode, STRAIGHT_SIDES, space.wp, space.hkind, self._source(),
                self._target(), self._km, self._g, self._rhs, self._k1, self._k2,
                self._items, self._pos, self._heap_size, self._counters, self._stamp,
                self._searches + 1, flat, blocked, self._scratch,
            )
        )  # fmt: skip

    def _step(self, limit: int) -> int:
        space = self._space
        strict = 1 if self._backward else 0
        return int(
            compute_shortest_path(
                space.free, space.offsets, space.costs, self._mode, STRAIGHT_SIDES,
                STEP_DX, STEP_DY, space.wp, space.hkind, self._source(), self._target(),
                self._km, strict,
                self._g, self._rhs, self._k1, self._k2, self._items, self._pos,
                self._heap_size, self._counters, self._stamp, self._searches + 1, limit,
            )
        )  # fmt: skip

    def _path(self) -> NDArray[np.int64]:
        space = self._space
        n = int(
            trace_path(
                space.free, space.offsets, space.costs, self._mode, STRAIGHT_SIDES,
                self._g, self._stamp, self._source(), self._target(), self._trace,
            )
        )  # fmt: skip
        if n == TRACE_NO_PATH:
            raise PlannerFault(self._planner, "rhs(target) is finite but no neighbour leads on")
        if n == TRACE_BROKEN:
            raise PlannerFault(self._planner, "the argmin walk did not reach the source")
        flat = self._trace[:n]
        # LPA* traces from the goal back to the start
        return space.cells(flat if self._backward else flat[::-1])

"""AD*, Anytime Dynamic A* (Likhachev, Ferguson, Gordon, Stentz and Thrun 2005): kernels.

A backward search from the goal toward the agent, as D* Lite's, with ARA*'s
inflation: every cell has ``g``, ``rhs = min over neighbours s' of c(s, s') + g(s')``
(0 at the goal) and the back-pointer ``bp`` that gave its ``rhs``. The queue OPEN holds
the inconsistent cells not yet expanded in the current pass, keyed

* ``[rhs + epsilon * h(start, s); rhs]`` when ``g > rhs`` (over-consistent), and
* ``[g + h(start, s); g]`` when ``g < rhs`` (under-consistent, never inflated),

so a cost increase is never hidden by the inflation. A pass
(:func:`improve_path`, the paper's ComputeOrImprovePath) expands while the smallest
key is below ``key(start)`` or ``start`` is inconsistent; an over-consistent
expansion sets ``g = rhs`` and closes the cell for the pass, and a closed cell that
becomes over-consistent again waits in INCONS (an under-consistent one is queued at
once: see :func:`update_state`). Between passes :func:`rekey` moves
INCONS into OPEN, opens CLOSED and recomputes every key for the new epsilon and the
agent's current cell (the paper re-keys OPEN every iteration; this is what lets the
start move without D* Lite's ``km``). Following ``bp`` from the start gives a path
of cost at most ``epsilon`` times the optimum (the paper's Theorem 2).

Costs are compared within :data:`gridpilot.plugins.kernels.space.COST_EPS`, as the
incremental kernels do. Working arrays come from the caller (numpy), so the kernels
resume where they paused (:mod:`gridpilot.plugins.kernels.slicing`).

No array is initialised in O(cells): ``g``, ``rhs`` and ``bp`` may be ``np.empty``.
A cell reads as ``g = rhs = inf`` until ``seen`` (``np.zeros``, whose pages the OS
maps only when first written) says it was written (:func:`init_state`); every read
of a cell that may never have been written goes through that test. A first pass that
expands a few hundred cells of a 512x512 map then costs what it touches: filling
``g``, ``rhs`` and ``bp`` with ``np.full`` took about 1 ms there, more than the pass.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.kernels.heap import ABSENT, heap_pop, heap_push, heap_remove
from gridpilot.plugins.kernels.slicing import EXHAUSTED, FOUND, PAUSED
from gridpilot.plugins.kernels.space import (
    COST_EPS,
    MODE_OCTILE,
    costs_differ,
    heuristic,
    heuristic_xy,
)

__all__ = ["improve_path", "init_state", "key_of", "rekey", "trace", "update_state"]

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]
I32 = NDArray[np.int32]
U8 = NDArray[np.uint8]

# Slots of the int64 ``counters`` array: expansions, generated, peak OPEN, heap size.
EXPANSIONS, GENERATED, PEAK_OPEN, SIZE, N_INCONS = range(5)
N_COUNTERS = 5


@njit(cache=True, nogil=True, inline="always")
def init_state(seen: U8, g: F64, rhs: F64, s: int) -> None:
    """Give ``s`` its initial ``g = rhs = inf`` the first time anything touches it."""
    if seen[s] == 0:
        g[s] = np.inf
        rhs[s] = np.inf
        seen[s] = 1


@njit(cache=True, inline="always")
def key_of(
    g: F64, rhs: F64, s: int, start: int, eps: float, wp: int, hkind: int
) -> tuple[float, float]:
    h = heuristic(start, s, wp, hkind)
    if g[s] > rhs[s]:
        return rhs[s] + eps * h, rhs[s]
    return g[s] + h, g[s]


@njit(cache=True, nogil=True, inline="always")
def place_state(
    wp: int, hkind: int, start: int, eps: float, pass_id: int, s: int,
    g: F64, rhs: F64, closed: I32, incons_flag: U8, incons: I32,
    k1: F64, k2: F64, items: I32, pos: I32, counters: I64,
) -> None:  # fmt: skip
    """The second half of UpdateState(s): queue ``s`` where its ``g`` and ``rhs`` put it."""
    size = counters[SIZE]
    if costs_differ(g[s], rhs[s]):
        # Only an over-consistent closed cell waits in INCONS (ARA*'s deferral, which
        # keeps the bound); an under-consistent one holds a raised cost that must
        # spread now, or g(start) and the back-pointers can rest on a stale g.
        if closed[s] != pass_id or g[s] < rhs[s]:
            key1, key2 = key_of(g, rhs, s, start, eps, wp, hkind)
            size = heap_push(k1, k2, items, pos, size, s, key1, key2, pos[s])
            counters[GENERATED] += 1
            if size > counters[PEAK_OPEN]:
                counters[PEAK_OPEN] = size
        elif incons_flag[s] == 0:
            incons_flag[s] = 1
            incons[counters[N_INCONS]] = s
            counters[N_INCONS] += 1
    elif pos[s] > 0:
        size = heap_remove(k1, k2, items, pos, size, s)
    counters[SIZE] = size


@njit(cache=True, nogil=True, inline="always")
def update_state(
    free: U8, offsets: I64, costs: F64, side_a: I64, side_b: I64, wp: int, hkind: int,
    goal: int, start: int, eps: float, pass_id: int, s: int,
    g: F64, rhs: F64, bp: I32, closed: I32, incons_flag: U8, incons: I32,
    k1: F64, k2: F64, items: I32, pos: I32, counters: I64, seen: U8,
) -> None:  # fmt: skip
    """UpdateState(s): recompute ``rhs(s)`` and ``bp(s)``, then queue it where it belongs."""
    init_state(seen, g, rhs, s)
    if s != goal:
        best = np.inf
        arg = -1
        if free[s] != 0:
            for k in range(offsets.shape[0]):
                q = s + offsets[k]
                if free[q] == 0 or free[s + side_a[k]] == 0 or free[s + side_b[k]] == 0:
                    continue
                if seen[q] == 0:
                    continue  # g(q) = inf
                v = costs[k] + g[q]
                if v < best:
                    best = v
                    arg = q
        rhs[s] = best
        bp[s] = arg
    place_state(wp, hkind, start, eps, pass_id, s, g, rhs, closed, incons_flag, incons,
                k1, k2, items, pos, counters)  # fmt: skip


@njit(cache=True, nogil=True)
def improve_path(
    free: U8, offsets: I64, costs: F64, side_a: I64, side_b: I64, wp: int, hkind: int,
    goal: int, start: int, eps: float, pass_id: int,
    g: F64, rhs: F64, bp: I32, closed: I32, incons_flag: U8, incons: I32,
    k1: F64, k2: F64, items: I32, pos: I32, counters: I64, seen: U8, mode: int,
    sides: I64, dxs: I64, dys: I64, limit: int,
) -> int:  # fmt: skip
    """ComputeOrImprovePath for at most ``limit`` expansions: FOUND, EXHAUSTED or PAUSED.

    FOUND means the pass ended (``g(start)`` may still be ``inf``: no path); EXHAUSTED
    is not returned, the caller reads ``g(start)``. ``mode`` is the table's
    :func:`~gridpilot.plugins.kernels.space.movement_mode`; ``sides``, ``dxs`` and
    ``dys`` are ``STRAIGHT_SIDES``, ``STEP_DX`` and ``STEP_DY``.
    """
    init_state(seen, g, rhs, start)
    ty = start // wp
    tx = start - ty * wp
    done = 0
    n_moves = offsets.shape[0]
    while counters[SIZE] > 0:
        s1, s2 = key_of(g, rhs, start, start, eps, wp, hkind)
        t1, t2 = k1[0], k2[0]
        # Keys are float sums along different routes: compare them within COST_EPS,
        # or an ulp above key(start) ends the pass with a cheaper cell still queued.
        top_below = t1 < s1 - COST_EPS or (not costs_differ(t1, s1) and t2 < s2 - COST_EPS)
        if not top_below and not costs_differ(g[start], rhs[start]):
            return FOUND
        if done >= limit:
            return PAUSED
        s, size = heap_pop(k1, k2, items, pos, counters[SIZE])
        counters[SIZE] = size
        done += 1
        counters[EXPANSIONS] += 1
        if g[s] > rhs[s]:
            gs = rhs[s]
            g[s] = gs
            closed[s] = pass_id
            # Only g(s) fell, so rhs(q) = min(rhs(q), c(q, s) + g(s)) for each neighbour
            # q (the optimized form of D* Lite): no neighbour's rhs is recomputed over
            # its own neighbours, and only a drop beyond COST_EPS counts (as in the
            # incremental kernels). Legality is read as there, each cell once: the
            # straight moves (k < 4) leave their freeness as bits for the diagonals;
            # s itself is free (its rhs is finite). The heap size and the counters
            # stay in locals while the neighbours are placed, and place_state is
            # written out below for them (as D* Lite's kernel writes UpdateVertex
            # out): calling it through a helper that takes and returns the locals
            # made the first pass about 1.5x slower.
            sy = s // wp
            sx = s - sy * wp
            size = counters[SIZE]
            generated = 0
            peak = counters[PEAK_OPEN]
            straight = 0
            for k in range(n_moves if free[s] != 0 else 0):
                q = s + offsets[k]
                if free[q] == 0:
                    continue
                if k < 4:
                    straight |= 1 << k
                elif mode == MODE_OCTILE and (straight & sides[k]) != sides[k]:
                    continue
                if q == goal:
                    continue
                init_state(seen, g, rhs, q)
                c = costs[k] + gs
                if not c < rhs[q] - COST_EPS:
                    continue
                rhs[q] = c
                bp[q] = s
                gq = g[q]
                if costs_differ(gq, c):
                    if closed[q] != pass_id or gq < c:
                        h = heuristic_xy(sx + dxs[k] - tx, sy + dys[k] - ty, hkind)
                        if gq > c:
                            key1, key2 = c + eps * h, c
                        else:
                            key1, key2 = gq + h, gq
                        size = heap_push(k1, k2, items, pos, size, q, key1, key2, pos[q])
                        generated += 1
                        if size > peak:
                            peak = size
                    elif incons_flag[q] == 0:
                        incons_flag[q] = 1
                        incons[counters[N_INCONS]] = q
                        counters[N_INCONS] += 1
                elif pos[q] > 0:
                    size = heap_remove(k1, k2, items, pos, size, q)
            counters[SIZE] = size
            counters[GENERATED] += generated
            counters[PEAK_OPEN] = peak
        else:
            g[s] = np.inf
            closed[s] = 0  # reopened: once over-consistent it may be expanded again
            update_state(free, offsets, costs, side_a, side_b, wp, hkind, goal, start,
                         eps, pass_id, s, g, rhs, bp, closed, incons_flag, incons,
                         k1, k2, items, pos, counters, seen)  # fmt: skip
            for k in range(n_moves):
                q = s + offsets[k]
                if free[q] == 0:
                    continue
                update_state(free, offsets, costs, side_a, side_b, wp, hkind, goal, start,
                             eps, pass_id, q, g, rhs, bp, closed, incons_flag, incons,
                             k1, k2, items, pos, counters, seen)  # fmt: skip
    return FOUND if not costs_differ(g[start], rhs[start]) else EXHAUSTED


@njit(cache=True, nogil=True)
def rekey(
    wp: int, hkind: int, start: int, eps: float, g: F64, rhs: F64, incons_flag: U8,
    incons: I32, k1: F64, k2: F64, items: I32, pos: I32, counters: I64,
) -> None:  # fmt: skip
    """OPEN := OPEN ∪ INCONS, keyed for ``eps`` and ``start``; the caller opens CLOSED."""
    size = counters[SIZE]
    members = np.empty(size + counters[N_INCONS], dtype=np.int32)
    m = 0
    for i in range(size):
        members[m] = items[i]
        pos[items[i]] = ABSENT
        m += 1
    for i in range(counters[N_INCONS]):
        s = incons[i]
        incons_flag[s] = 0
        if pos[s] == ABSENT and costs_differ(g[s], rhs[s]):
            members[m] = s
            pos[s] = -1  # listed (heap positions are rebuilt below)
            m += 1
    counters[N_INCONS] = 0
    size = 0
    for i in range(m):
        s = members[i]
        pos[s] = ABSENT
    for i in range(m):
        s = members[i]
        if pos[s] != ABSENT:
            continue
        key1, key2 = key_of(g, rhs, s, start, eps, wp, hkind)
        size = heap_push(k1, k2, items, pos, size, s, key1, key2, ABSENT)
    counters[SIZE] = size


@njit(cache=True, nogil=True)
def trace(bp: I32, start: int, goal: int, out: I64) -> int:
    """The ``bp`` chain from ``start`` to ``goal`` into ``out``; its length, or -1 if broken."""
    n = 0
    s = start
    while n < out.shape[0]:
        out[n] = s
        n += 1
        if s == goal:
            return n
        s = bp[s]
        if s < 0:
            return -1
    return -1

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
* ``counters`` (int64[3]): expansions, generated, peak OPEN size.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.kernels.heap import ABSENT, heap_pop, heap_push
from gridpilot.plugins.kernels.slicing import EXHAUSTED, FOUND, PAUSED
from gridpilot.plugins.kernels.space import heuristic

__all__ = ["improve_path", "lower_bound", "rekey"]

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

"""Jump Point Search for 8-connected grids without corner cutting.

The rules for this movement model (Harabor & Grastien 2012/2014; they differ from
the 2011 corner-cutting rules):

* A diagonal step needs both side cells free (the movement model itself).
* Canonical successors of a state reached diagonally by ``(dx, dy)`` are the
  diagonal ``(dx, dy)`` and the straights ``(dx, 0)`` and ``(0, dy)``. A diagonal
  move never has forced neighbours here: every cell beside it is free, so any other
  neighbour has an equally short path that does not pass through it.
* A state reached straight by ``(dx, 0)`` has the natural successor ``(dx, 0)``;
  for each side ``s`` where the cell beside it, ``(x, y + s)``, is free but the
  cell beside its predecessor, ``(x - dx, y + s)``, is blocked, the straight
  ``(0, s)`` and the diagonal ``(dx, s)`` are forced (the blocked cell removed the
  shorter diagonal route around this state). The same holds with x and y swapped.
* A straight jump stops on the goal or on a cell with a forced neighbour; a
  diagonal jump stops on the goal or on a cell from which one of its two straight
  jumps stops somewhere.

The search is A* over the jump points: the edge between a jump point and its
parent is a straight or diagonal segment, so its cost is their octile distance and
the path is interpolated cell by cell afterwards.

Search state is kept per *node* (a touched cell), not per cell: ``slot_of[c]`` is 0
for a cell never touched, else its node number + 1, and ``cell``, ``g``, ``parent``
(a node number, -1 at the root) and the heap's ``pos`` are indexed by node, filled
densely in order of first touch. A search touches a few hundred cells of a map of
a quarter of a million, spread over it: with per-cell arrays each touch wrote three
or four fresh pages (the page faults cost more than the jumps on 512 x 512 maps);
now only ``slot_of`` is written sparsely. A node is closed exactly when it is off
the heap (``pos == ABSENT``): every touched node is pushed at once, and with a
consistent heuristic a popped node is final. Arrays come from the caller
(``slot_of`` zeroed, the rest uninitialised), with ``heap_size`` and
``counters`` (:func:`~gridpilot.plugins.kernels.slicing.new_counters`, the
shared slots with ``touched`` = nodes, then the cells scanned by jumps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.contract import Budget, Planner, PlanResult, Problem
from gridpilot.plugins.kernels import workspace
from gridpilot.plugins.kernels.heap import ABSENT, heap_arrays, heap_pop, heap_push
from gridpilot.plugins.kernels.slicing import (
    EXHAUSTED,
    FOUND,
    PAUSED,
    new_counters,
    run_in_slices,
    search_result,
)
from gridpilot.plugins.kernels.space import SQRT2, SearchSpace, heuristic

__all__ = [
    "KIND",
    "Arrays",
    "count_jump_path",
    "fill_jump_path",
    "jps_search",
    "plan_jps",
    "unmark",
]

#: Counter slot after the shared ones: cells the jumps stepped over.
SCANNED = 4

F64 = NDArray[np.float64]
I32 = NDArray[np.int32]
I64 = NDArray[np.int64]
U8 = NDArray[np.uint8]


@njit(cache=True, nogil=True, inline="always")
def _jump_straight(free: U8, p: int, d: int, side: int, goal: int) -> tuple[int, int]:
    """Jump from ``p`` along offset ``d``; ``side`` is the perpendicular offset.

    Returns ``(jump point or -1, cells scanned)``. The side cells beside the
    predecessor are carried from the previous step, so each step reads three cells.
    """
    steps = 0
    a = free[p + side]
    b = free[p - side]
    while True:
        n = p + d
        steps += 1
        if free[n] == 0:
            return -1, steps
        if n == goal:
            return n, steps
        na = free[n + side]
        nb = free[n - side]
        if (na > a) or (nb > b):  # free here, blocked beside the predecessor (0/1 cells)
            return n, steps
        a = na
        b = nb
        p = n


@njit(cache=True, nogil=True, inline="always")
def _jump_diagonal(free: U8, p: int, dx: int, dyw: int, wp: int, goal: int) -> tuple[int, int]:
    """Jump from ``p`` along ``dx + dyw`` (``dx`` = +-1, ``dyw`` = +-wp)."""
    steps = 0
    while True:
        if free[p + dx] == 0 or free[p + dyw] == 0:
            return -1, steps
        n = p + dx + dyw
        steps += 1
        if free[n] == 0:
            return -1, steps
        if n == goal:
            return n, steps
        j, k = _jump_straight(free, n, dx, wp, goal)
        steps += k
        if j >= 0:
            return n, steps
        j, k = _jump_straight(free, n, dyw, 1, goal)
        steps += k
        if j >= 0:
            return n, steps
        p = n


@njit(cache=True, nogil=True, inline="always")
def _sign(v: int) -> int:
    if v > 0:
        return 1
    if v < 0:
        return -1
    return 0


@njit(cache=True, nogil=True, inline="always")
def _relax(
    ps: int, p: int, j: int, wp: int, goal: int, hkind: int,
    slot_of: I32, cell: I32, g: F64, parent: I32, k1: F64, k2: F64, items: I32, pos: I32,
    size: int, counters: I64,
) -> int:  # fmt: skip
    """Offer jump point ``j`` (or nothing, if -1) as a successor of node ``ps`` at ``p``."""
    if j < 0:
        return size
    sj = slot_of[j] - 1
    if sj < 0:  # first touch: a new node
        sj = counters[3]
        counters[3] += 1
        slot_of[j] = sj + 1
        cell[sj] = j
        g[sj] = np.inf
        pos[sj] = ABSENT
    elif pos[sj] == ABSENT:  # closed
        return size
    ax = abs(j % wp - p % wp)
    ay = abs(j // wp - p // wp)
    step = (ax - ay) + SQRT2 * ay if ax > ay else (ay - ax) + SQRT2 * ax
    gj = g[ps] + step
    if gj < g[sj]:
        g[sj] = gj
        parent[sj] = ps
        h = heuristic(j, goal, wp, hkind)
        size = heap_push(k1, k2, items, pos, size, sj, gj + h, h, pos[sj])
        counters[1] += 1
        if size > counters[2]:
            counters[2] = size
    return size


@njit(cache=True, nogil=True)
def jps_search(
    free: U8, wp: int, goal: int, hkind: int,
    slot_of: I32, cell: I32, g: F64, parent: I32, k1: F64, k2: F64, items: I32, pos: I32,
    heap_size: I64, counters: I64, limit: int,
) -> int:  # fmt: skip
    """Run A* over jump points for at most ``limit`` expansions (then PAUSED)."""
    # One compiled function: the jumps and _relax are inline="always", so no call
    # with array arguments (reference counted by numba on every call) sits in the
    # loop, and the scan counter lives in a register until the kernel returns.
    size = heap_size[0]
    scanned = 0
    done = 0
    code = EXHAUSTED
    while size > 0:
        if done >= limit:
            code = PAUSED
            break
        ps, size = heap_pop(k1, k2, items, pos, size)
        p = cell[ps]
        if p == goal:
            code = FOUND
            break
        done += 1
        counters[0] += 1
        qs = parent[ps]
        if qs < 0:  # the start: every direction
            for dx in (-1, 1):
                j, k = _jump_straight(free, p, dx, wp, goal)
                scanned += k
                size = _relax(
                    ps, p, j, wp, goal, hkind, slot_of, cell, g, parent,
                    k1, k2, items, pos, size, counters,
                )  # fmt: skip
                j, k = _jump_straight(free, p, dx * wp, 1, goal)
                scanned += k
                size = _relax(
                    ps, p, j, wp, goal, hkind, slot_of, cell, g, parent,
                    k1, k2, items, pos, size, counters,
                )  # fmt: skip
                for dy in (-1, 1):
                    j, k = _jump_diagonal(free, p, dx, dy * wp, wp, goal)
                    scanned += k
                    size = _relax(
                        ps, p, j, wp, goal, hkind, slot_of, cell, g, parent,
                        k1, k2, items, pos, size, counters,
                    )  # fmt: skip
            continue
        q = cell[qs]
        dx = _sign(p % wp - q % wp)
        dy = _sign(p // wp - q // wp)
        if dx != 0 and dy != 0:
            j, k = _jump_diagonal(free, p, dx, dy * wp, wp, goal)
            scanned += k
            size = _relax(
                ps, p, j, wp, goal, hkind, slot_of, cell, g, parent,
                k1, k2, items, pos, size, counters,
            )  # fmt: skip
            j, k = _jump_straight(free, p, dx, wp, goal)
            scanned += k
            size = _relax(
                ps, p, j, wp, goal, hkind, slot_of, cell, g, parent,
                k1, k2, items, pos, size, counters,
            )  # fmt: skip
            j, k = _jump_straight(free, p, dy * wp, 1, goal)
            scanned += k
            size = _relax(
                ps, p, j, wp, goal, hkind, slot_of, cell, g, parent,
                k1, k2, items, pos, size, counters,
            )  # fmt: skip
            continue
        # Straight arrival along d; the sides are perpendicular to it.
        if dx != 0:
            d, side = dx, wp
        else:
            d, side = dy * wp, 1
        j, k = _jump_straight(free, p, d, side, goal)
        scanned += k
        size = _relax(
            ps, p, j, wp, goal, hkind, slot_of, cell, g, parent,
            k1, k2, items, pos, size, counters,
        )  # fmt: skip
        for s in (side, -side):
            if free[p + s] != 0 and free[p - d + s] == 0:
                j, k = _jump_straight(free, p, s, 1 if side == wp else wp, goal)
                scanned += k
                size = _relax(
                    ps, p, j, wp, goal, hkind, slot_of, cell, g, parent,
                    k1, k2, items, pos, size, counters,
                )  # fmt: skip
                # The diagonal d + s, written as (x offset, y offset) for the jump.
                if side == wp:
                    j, k = _jump_diagonal(free, p, d, s, wp, goal)
                else:
                    j, k = _jump_diagonal(free, p, s, d, wp, goal)
                scanned += k
                size = _relax(
                    ps, p, j, wp, goal, hkind, slot_of, cell, g, parent,
                    k1, k2, items, pos, size, counters,
                )  # fmt: skip
    heap_size[0] = size
    counters[4] += scanned
    return code


@njit(cache=True, nogil=True)
def count_jump_path(parent: I32, cell: I32, node: int, wp: int) -> int:
    """Cells on the interpolated path from the root to ``node``."""
    n = 1
    while parent[node] >= 0:
        p = cell[node]
        node = parent[node]
        q = cell[node]
        n += max(abs(p % wp - q % wp), abs(p // wp - q // wp))
    return n


@njit(cache=True, nogil=True)
def fill_jump_path(parent: I32, cell: I32, node: int, wp: int, out: I64) -> None:
    """Write the interpolated path to ``node`` into ``out`` as ``(x, y)``, root first."""
    i = out.shape[0] - 1
    p = cell[node]
    out[i, 0] = p % wp - 1
    out[i, 1] = p // wp - 1
    while parent[node] >= 0:
        node = parent[node]
        q = cell[node]
        sx = _sign(q % wp - p % wp)
        sy = _sign(q // wp - p // wp)
        x = p % wp
        y = p // wp
        while x != q % wp or y != q // wp:
            x += sx
            y += sy
            i -= 1
            out[i, 0] = x - 1
            out[i, 1] = y - 1
        p = q


@njit(cache=True, nogil=True)
def unmark(slot_of: I32, cell: I32, nodes: int) -> None:
    # The reset of a reused set: the node table lists every cell given a slot.
    for i in range(nodes):
        slot_of[cell[i]] = 0


@dataclass(frozen=True, slots=True, eq=False)
class Arrays:
    """One search's arrays (module docstring): ``slot_of`` per cell, the rest per node."""

    slot_of: I32
    cell: I32
    g: F64
    parent: I32
    k1: F64
    k2: F64
    items: I32
    pos: I32

    @classmethod
    def make(cls, capacity: int, kept: bool) -> Arrays:
        # kept or not, the node table already lists the touched cells
        slot_of = np.zeros(capacity, dtype=np.int32)
        cell = np.empty(capacity, dtype=np.int32)
        g = np.empty(capacity, dtype=np.float64)
        parent = np.empty(capacity, dtype=np.int32)
        k1, k2, items, pos = heap_arrays(capacity, capacity, pos_zeroed=False)
        return cls(slot_of, cell, g, parent, k1, k2, items, pos)

    def nbytes(self, n: int) -> int:
        """Bytes of the arrays a search over ``n`` cells uses."""
        arrays = (self.slot_of, self.cell, self.g, self.parent,
                  self.k1, self.k2, self.items, self.pos)  # fmt: skip
        return n * sum(int(a.itemsize) for a in arrays)


#: The workspace kind of these arrays (:mod:`~gridpilot.plugins.kernels.workspace`).
KIND = "jps"


def plan_jps(planner: Planner, problem: Problem, budget: Budget) -> PlanResult:
    """The whole ``plan()`` of JPS: input checks, working arrays, the sliced search.

    ``extras['scanned']`` counts the cells the jumps stepped over (JPS's real work).
    The arrays are the thread's reused set (:mod:`~gridpilot.plugins.kernels.workspace`).
    """
    deadline = budget.deadline_ns()  # the limit counts from the call, setup included
    planner.check_problem(problem)
    space = SearchSpace.for_plan(problem)
    n = space.size
    arrays, kept = workspace.acquire(KIND, n, Arrays.make)
    counters = new_counters(1)  # counters[3]: the nodes, that is the cells to reset
    try:
        return _search(space, budget, deadline, arrays, counters)
    finally:
        if kept:
            workspace.release(
                KIND, arrays, lambda: unmark(arrays.slot_of, arrays.cell, int(counters[3]))
            )


def _search(
    space: SearchSpace, budget: Budget, deadline: int | None, arrays: Arrays, counters: I64
) -> PlanResult:
    # Per-node arrays (see the module docstring): only ``slot_of`` is per cell.
    slot_of, cell, g, parent = arrays.slot_of, arrays.cell, arrays.g, arrays.parent
    k1, k2, items, pos = arrays.k1, arrays.k2, arrays.items, arrays.pos
    heap_size = np.zeros(1, dtype=np.int64)
    wp, goal, hkind = space.wp, space.goal, space.hkind
    slot_of[space.start] = 1  # node 0: the start
    cell[0] = space.start
    counters[1:4] = 1  # generated, peak open, nodes: the start
    g[0] = 0.0
    parent[0] = -1
    h0 = heuristic(space.start, goal, wp, hkind)
    heap_size[0] = heap_push(k1, k2, items, pos, 0, 0, h0, h0, ABSENT)

    def step(limit: int) -> int:
        return int(
            jps_search(
                space.free, wp, goal, hkind,
                slot_of, cell, g, parent, k1, k2, items, pos, heap_size, counters, limit,
            )
        )  # fmt: skip

    def path() -> NDArray[np.int64]:
        node = int(slot_of[goal]) - 1
        out = np.empty((count_jump_path(parent, cell, node, wp), 2), dtype=np.int64)
        fill_jump_path(parent, cell, node, wp, out)
        return out

    code = run_in_slices(step, counters, budget, deadline)
    used = arrays.nbytes(space.size) + space.nbytes + counters.nbytes + heap_size.nbytes
    return search_result(
        code, counters, path, extras={"scanned": float(counters[SCANNED])}, memory_bytes=used
    )

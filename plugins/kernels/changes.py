"""Which vertices a toggled cell affects: the one rule D*, D* Lite and LPA* repair by.

A move ``u -> u + offsets[k]`` is legal when its target is free and, without corner
cutting, when both side cells ``u + side_a[k]`` and ``u + side_b[k]`` of a diagonal
are free too. So toggling cell ``x`` changes the cost of exactly the edges that read
``x``: the edges into and out of ``x`` and the diagonals between two of ``x``'s side
neighbours, which squeeze past it. The grid graph is symmetric (a move and its reverse
read the same cells), so the tails and the heads of those edges are the same vertex
set; every incremental planner repairs the vertices of that set.

:func:`check_replan` is the input check every session's ``replan()`` makes before
it applies anything, and :func:`current_grid` the grid a session's problem shows.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.contract import CellChange
from gridpilot.plugins.errors import (
    BlockedEndpointError,
    EndpointChangeError,
    OutOfBoundsError,
    UnsupportedChangeError,
)
from gridpilot.plugins.grid import Cell, Grid
from gridpilot.plugins.kernels.space import SearchSpace

__all__ = ["affected_vertices", "check_replan", "current_grid", "max_affected_vertices"]

I64 = NDArray[np.int64]


def max_affected_vertices(offsets: I64) -> int:
    """Capacity of the ``out`` array :func:`affected_vertices` needs for a neighbour table."""
    return 1 + 3 * int(offsets.shape[0])


@njit(cache=True, nogil=True)
def affected_vertices(offsets: I64, side_a: I64, side_b: I64, x: int, out: I64) -> int:
    """Every vertex with an edge whose legality reads cell ``x``; returns the count.

    ``u`` is listed when ``x`` is ``u`` itself, the target ``u + offsets[k]`` of one of
    its moves (by symmetry these also cover every edge out of ``x``), or a side cell
    ``u + side_a[k]`` / ``u + side_b[k]`` that a diagonal of ``u`` squeezes past. Each
    vertex once; ``out`` needs :func:`max_affected_vertices` slots.
    """
    n = 0
    out[n] = x
    n += 1
    for k in range(offsets.shape[0]):
        for j in range(3):
            if j == 0:
                u = x - offsets[k]
            elif j == 1:
                if side_a[k] == 0:
                    continue
                u = x - side_a[k]
            else:
                if side_b[k] == 0:
                    continue
                u = x - side_b[k]
            seen = False
            for i in range(n):
                if out[i] == u:
                    seen = True
                    break
            if not seen:
                out[n] = u
                n += 1
    return n


def check_replan(
    space: SearchSpace,
    changes: Sequence[CellChange],
    start: Cell | None,
    *,
    current_start: Cell,
    goal: Cell,
    fixed_start: tuple[str, str] | None = None,
) -> Cell:
    """Check a ``replan()``'s inputs against ``space``; returns the (new) start.

    ``fixed_start`` is ``(planner, reason)`` for a search rooted at the start, which
    then cannot move. Raises ``OutOfBoundsError`` (start or changed cell),
    ``UnsupportedChangeError``, ``EndpointChangeError`` (a change on the new start or
    the goal) or ``BlockedEndpointError`` (the new start is blocked), in that order.
    """
    new_start = current_start
    if start is not None:
        new_start = (int(start[0]), int(start[1]))
        if not (0 <= new_start[0] < space.width and 0 <= new_start[1] < space.height):
            raise OutOfBoundsError("start", new_start, space.width, space.height)
        if fixed_start is not None and new_start != current_start:
            raise UnsupportedChangeError(*fixed_start)
    for change in changes:
        cell = (int(change.cell[0]), int(change.cell[1]))
        if not (0 <= cell[0] < space.width and 0 <= cell[1] < space.height):
            raise OutOfBoundsError("changed cell", cell, space.width, space.height)
        if cell == new_start:
            raise EndpointChangeError("start", cell)
        if cell == goal:
            raise EndpointChangeError("goal", cell)
    if space.free[space.index(new_start)] == 0:
        raise BlockedEndpointError("start", new_start)
    return new_start


def current_grid(space: SearchSpace) -> Grid:
    """The grid as ``space.free`` now has it (padding stripped)."""
    free = space.free.reshape(space.height + 2, space.wp)[1:-1, 1:-1]
    return Grid(free == 0)

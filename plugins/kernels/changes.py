"""Which vertices a toggled cell affects: the one rule D*, D* Lite and LPA* repair by.

A move ``u -> u + offsets[k]`` is legal when its target is free and, without corner
cutting, when both side cells ``u + side_a[k]`` and ``u + side_b[k]`` of a diagonal
are free too. So toggling cell ``x`` changes the cost of exactly the edges that read
``x``: the edges into and out of ``x`` and the diagonals between two of ``x``'s side
neighbours, which squeeze past it. The grid graph is symmetric (a move and its reverse
read the same cells), so the tails and the heads of those edges are the same vertex
set; every incremental planner repairs the vertices of that set.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["affected_vertices", "max_affected_vertices"]

I64 = NDArray[np.int64]


def max_affected_vertices(offsets: I64) -> int:
    """Capacity of the ``out`` array :func:`affected_vertices` needs for a neighbour table."""
    return 1 + 3 * int(offsets.shape[0])


@njit(cache=True)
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

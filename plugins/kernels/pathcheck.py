"""The harness's move checks compiled: one pass over a path, no temporary arrays.

:func:`check_moves` finds the first illegal step the way the harness words it
(outside the grid, then on a blocked cell, then not a neighbour, then a cut corner:
each check over the whole path before the next), or counts the diagonal moves of a
legal path, whose cost is then ``straight + sqrt(2) * diagonal``.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["CUT_CORNER", "NOT_ADJACENT", "ON_BLOCKED", "OUTSIDE", "check_moves"]

OK, OUTSIDE, ON_BLOCKED, NOT_ADJACENT, CUT_CORNER = 0, 1, 2, 3, 4
_FOUR, _OCTILE = 0, 1  # the movement modes of kernels.space (corner cutting is 2)


@njit(cache=True, nogil=True)
def check_moves(
    blocked: NDArray[np.bool_], path: NDArray[np.int64], mode: int
) -> tuple[int, int, int]:
    """``(code, step, diagonals)``: the first failing check and its step, or ``OK``."""
    h, w = blocked.shape
    k = path.shape[0]
    for i in range(k):
        x = path[i, 0]
        y = path[i, 1]
        if x < 0 or x >= w or y < 0 or y >= h:
            return OUTSIDE, i, 0
    for i in range(k):
        if blocked[path[i, 1], path[i, 0]]:
            return ON_BLOCKED, i, 0
    diagonals = 0
    for i in range(k - 1):
        adx = abs(path[i + 1, 0] - path[i, 0])
        ady = abs(path[i + 1, 1] - path[i, 1])
        if max(adx, ady) != 1 or (mode == _FOUR and adx + ady != 1):
            return NOT_ADJACENT, i, 0
        if adx == 1 and ady == 1:
            diagonals += 1
    if mode == _OCTILE:
        for i in range(k - 1):
            x = path[i, 0]
            y = path[i, 1]
            dx = path[i + 1, 0] - x
            dy = path[i + 1, 1] - y
            if dx != 0 and dy != 0 and (blocked[y, x + dx] or blocked[y + dy, x]):
                return CUT_CORNER, i, 0
    return OK, 0, diagonals

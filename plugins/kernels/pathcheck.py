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

__all__ = ["CUT_CORNER", "NOT_ADJACENT", "ON_BLOCKED", "OUTSIDE", "check_many", "check_moves"]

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


@njit(cache=True, nogil=True)
def check_many(
    blocked: NDArray[np.bool_], paths: NDArray[np.int64], path_at: NDArray[np.int64], mode: int
) -> NDArray[np.int64]:
    """:func:`check_moves` of each path ``paths[path_at[i]:path_at[i + 1]]``: a
    ``(count, 3)`` array of ``(code, step, diagonals)`` rows."""
    count = path_at.shape[0] - 1
    out = np.zeros((count, 3), dtype=np.int64)
    for i in range(count):
        a = path_at[i]
        b = path_at[i + 1]
        if b > a:
            code, step, diagonals = check_moves(blocked, paths[a:b], mode)
            out[i, 0] = code
            out[i, 1] = step
            out[i, 2] = diagonals
    return out

"""Reachability by flood fill over the movement model's neighbour table."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from plugins.contract import Problem
from plugins.kernels.space import SearchSpace

__all__ = ["reachable"]


@njit(cache=True)
def _flood(
    free: NDArray[np.uint8], offsets: NDArray[np.int64], side_a: NDArray[np.int64],
    side_b: NDArray[np.int64], start: int, goal: int, seen: NDArray[np.uint8],
    queue: NDArray[np.int64],
) -> bool:  # fmt: skip
    head = 0
    tail = 1
    queue[0] = start
    seen[start] = 1
    while head < tail:
        p = queue[head]
        head += 1
        if p == goal:
            return True
        for k in range(offsets.shape[0]):
            q = p + offsets[k]
            if seen[q] or free[q] == 0 or free[p + side_a[k]] == 0 or free[p + side_b[k]] == 0:
                continue
            seen[q] = 1
            queue[tail] = q
            tail += 1
    return False


def reachable(problem: Problem) -> bool:
    """Whether the goal can be reached from the start at all (endpoints must be free)."""
    space = SearchSpace.from_problem(problem)
    seen = np.zeros(space.size, dtype=np.uint8)
    queue = np.empty(space.size, dtype=np.int64)
    return bool(
        _flood(
            space.free,
            space.offsets,
            space.side_a,
            space.side_b,
            space.start,
            space.goal,
            seen,
            queue,
        )
    )

"""Reachability by flood fill over the movement model's neighbour table."""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.kernels.space import SearchSpace

__all__ = ["component_size", "reachable"]


@njit(cache=True, nogil=True)
def _flood(
    free: NDArray[np.uint8], offsets: NDArray[np.int64], side_a: NDArray[np.int64],
    side_b: NDArray[np.int64], start: int, goal: int, seen: NDArray[np.uint8],
    queue: NDArray[np.int64],
) -> tuple[bool, int]:  # fmt: skip
    """Flood from ``start``; ``(goal reached, cells seen)``. ``goal = -1`` floods it all."""
    head = 0
    tail = 1
    queue[0] = start
    seen[start] = 1
    while head < tail:
        p = queue[head]
        head += 1
        if p == goal:
            return True, tail
        for k in range(offsets.shape[0]):
            q = p + offsets[k]
            if seen[q] or free[q] == 0 or free[p + side_a[k]] == 0 or free[p + side_b[k]] == 0:
                continue
            seen[q] = 1
            queue[tail] = q
            tail += 1
    return False, tail


def _run(space: SearchSpace, goal: int) -> tuple[bool, int]:
    seen = np.zeros(space.size, dtype=np.uint8)
    queue = np.empty(space.size, dtype=np.int64)
    found, count = _flood(
        space.free, space.offsets, space.side_a, space.side_b, space.start, goal, seen, queue
    )
    return bool(found), int(count)


def reachable(problem: Problem) -> bool:
    """Whether the goal can be reached from the start at all (endpoints must be free)."""
    space = SearchSpace.from_problem(problem)
    return _run(space, space.goal)[0]


def component_size(problem: Problem) -> int:
    """Free cells reachable from the start under the movement model (start included)."""
    return _run(SearchSpace.from_problem(problem), -1)[1]

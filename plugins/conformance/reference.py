"""The suite's reference optimum: a plain-Python Dijkstra, independent of gridpilot's kernels."""

from __future__ import annotations

import heapq
import math

from gridpilot.plugins.grid import SQRT2, Cell, Grid, Movement

__all__ = ["reference_cost"]


def _moves(movement: Movement) -> list[tuple[int, int, float]]:
    moves = [(1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0)]
    if movement is not Movement.FOUR:
        moves += [(1, 1, SQRT2), (1, -1, SQRT2), (-1, 1, SQRT2), (-1, -1, SQRT2)]
    return moves


def reference_cost(grid: Grid, start: Cell, goal: Cell, movement: Movement) -> float:
    """Optimal cost from ``start`` to ``goal`` (``inf`` if unreachable), by heapq Dijkstra.

    Diagonal moves without corner cutting need both side cells free; with corner
    cutting only the target cell.
    """
    blocked: list[list[bool]] = grid.blocked.tolist()
    w, h = grid.width, grid.height
    if blocked[start[1]][start[0]] or blocked[goal[1]][goal[0]]:
        return math.inf
    strict = movement is Movement.OCTILE
    moves = _moves(movement)
    dist: dict[Cell, float] = {start: 0.0}
    heap: list[tuple[float, Cell]] = [(0.0, start)]
    while heap:
        d, cell = heapq.heappop(heap)
        if cell == goal:
            return d
        if d > dist[cell]:
            continue
        x, y = cell
        for dx, dy, c in moves:
            nx, ny = x + dx, y + dy
            if not (0 <= nx < w and 0 <= ny < h) or blocked[ny][nx]:
                continue
            if strict and dx and dy and (blocked[y][nx] or blocked[ny][x]):
                continue
            nd = d + c
            if nd < dist.get((nx, ny), math.inf):
                dist[(nx, ny)] = nd
                heapq.heappush(heap, (nd, (nx, ny)))
    return math.inf

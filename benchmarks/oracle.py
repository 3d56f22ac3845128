"""An independent shortest-path oracle: scipy's csgraph Dijkstra over a move graph
built here from the blocked array and the movement rules alone (no gridpilot kernel
code). The tests check the planners against it and the replanning benchmark measures
its lower bound with it (:mod:`gridpilot.benchmarks.replan`). Cells are numbered
``y * width + x``."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from gridpilot.plugins.grid import Cell, Movement

__all__ = ["block_cells", "cost", "distances", "move_graph"]


def move_graph(blocked: NDArray[np.bool_], movement: Movement = Movement.OCTILE) -> csr_matrix:
    """Every legal move of ``movement`` on ``blocked``, weighted by its cost."""
    height, width = blocked.shape
    moves = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    if movement is not Movement.FOUR:
        moves += [(dx, dy) for dx in (1, -1) for dy in (1, -1)]
    rows, cols, weights = [], [], []
    ys, xs = np.nonzero(~blocked)
    for dx, dy in moves:
        tx, ty = xs + dx, ys + dy
        ok = (tx >= 0) & (tx < width) & (ty >= 0) & (ty < height)
        sx, sy, tx, ty = xs[ok], ys[ok], tx[ok], ty[ok]
        ok = ~blocked[ty, tx]
        if movement is Movement.OCTILE and dx and dy:  # no corner cutting
            ok &= ~blocked[sy, tx] & ~blocked[ty, sx]
        rows.append(sy[ok] * width + sx[ok])
        cols.append(ty[ok] * width + tx[ok])
        weights.append(np.full(int(ok.sum()), math.sqrt(2.0) if dx and dy else 1.0))
    n = width * height
    return csr_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    )


def block_cells(
    graph: csr_matrix, width: int, cells: Sequence[Cell], movement: Movement = Movement.OCTILE
) -> csr_matrix:
    """``graph`` (a :func:`move_graph` of a grid ``width`` wide) with ``cells`` blocked.

    Every move whose legality reads one of the cells gets weight ``inf`` (no path uses
    it): the moves into and out of it and, without corner cutting, the diagonals that
    pass it (their side cells). Such a move starts within one step of the cell, so only
    those rows are read. Distances equal those over ``move_graph`` of the grid with the
    cells blocked; a replanning benchmark that blocks a few cells of a 512x512 grid
    hundreds of times saves the ~0.15 s of a rebuild each time.
    """
    indptr, indices = graph.indptr, graph.indices
    data = graph.data.copy()
    hit = {y * width + x for x, y in cells}
    rows = {c + dy * width + dx for c in hit for dx in (-1, 0, 1) for dy in (-1, 0, 1)}
    for u in rows:
        if not 0 <= u < graph.shape[0]:
            continue
        ux, uy = u % width, u // width
        for e in range(int(indptr[u]), int(indptr[u + 1])):
            v = int(indices[e])
            vx, vy = v % width, v // width
            reads = {u, v}
            if movement is Movement.OCTILE and ux != vx and uy != vy:
                reads |= {uy * width + vx, vy * width + ux}
            if reads & hit:
                data[e] = np.inf
    return csr_matrix((data, indices, indptr), shape=graph.shape)


def distances(
    blocked: NDArray[np.bool_],
    cell: Cell,
    movement: Movement = Movement.OCTILE,
    *,
    to_cell: bool = False,
) -> NDArray[np.float64]:
    """Optimal cost from ``cell`` to every cell (or, ``to_cell``, from every cell to
    ``cell``), shape ``(height, width)``, ``inf`` where unreachable."""
    height, width = blocked.shape
    graph = move_graph(blocked, movement)
    if to_cell:  # the moves are symmetric, but do not rely on it
        graph = graph.T.tocsr()
    dist = dijkstra(graph, indices=cell[1] * width + cell[0])
    return np.asarray(dist, dtype=np.float64).reshape(height, width)


def cost(
    blocked: NDArray[np.bool_], start: Cell, goal: Cell, movement: Movement = Movement.OCTILE
) -> float:
    """Optimal cost from ``start`` to ``goal`` (``inf`` if unreachable)."""
    return float(distances(blocked, start, movement)[goal[1], goal[0]])

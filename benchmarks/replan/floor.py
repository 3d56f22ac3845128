"""The floor: the cells an incremental search must expand after a change, counted
from the oracle's distance maps (see :mod:`gridpilot.benchmarks.replan`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from gridpilot.benchmarks.oracle import block_cells, move_graph
from gridpilot.plugins.grid import SQRT2, Cell, Grid, Heuristic

__all__ = [
    "DistanceMaps",
    "band_cells",
    "heuristic_map",
    "reexpanded_cells",
    "relevant_cells",
    "settled_cells",
]


def heuristic_map(
    shape: tuple[int, int], target: Cell, heuristic: Heuristic
) -> NDArray[np.float64]:
    """``h(target, s)`` for every cell ``s`` of a grid of ``shape`` ``(height, width)``."""
    ys, xs = np.indices(shape)
    dx = np.abs(xs - target[0]).astype(np.float64)
    dy = np.abs(ys - target[1]).astype(np.float64)
    if heuristic is Heuristic.OCTILE:
        return np.maximum(dx, dy) + (SQRT2 - 1.0) * np.minimum(dx, dy)
    return np.hypot(dx, dy)


def _tolerance(c_new: float) -> float:
    # Sums of 1 and sqrt(2) along different routes differ by rounding, never by this.
    return 1e-9 * (1.0 + c_new)


def settled_cells(
    d_old: NDArray[np.float64], h_old: NDArray[np.float64], c_old: float, target: Cell
) -> NDArray[np.bool_]:
    """The cells any LPA*/D* Lite search certainly left with ``g = d_old`` before the change.

    Those whose old key ``[d_old + h_old; d_old]`` is below the old target's ``[c_old;
    c_old]`` (``h_old`` toward the old target): the search expands every such cell
    before it stops. The target itself is left out (D* Lite may stop with the start
    over-consistent, never expanded).
    """
    tol = _tolerance(c_old)
    result: NDArray[np.bool_] = (d_old + h_old <= c_old + tol) & (d_old < c_old - tol)
    result[target[1], target[0]] = False
    return result


def relevant_cells(
    d_old: NDArray[np.float64],
    d_new: NDArray[np.float64],
    h: NDArray[np.float64],
    c_new: float,
    target: Cell,
    settled: NDArray[np.bool_] | None = None,
) -> NDArray[np.bool_]:
    """The cells an incremental ``g``-maintaining search must expand after a change.

    ``d_old``/``d_new``: true distances from the search root before and after the
    change (``inf`` where unreachable), ``h``: the heuristic toward the search target,
    ``c_new``: the new optimal cost (``d_new`` at ``target``). A cell counts when its
    distance changed and its key ``min(d_old, d_new) + h`` is at most ``c_new``; the
    target itself does not (D* Lite need not expand it).

    With ``settled`` (:func:`settled_cells`) the count is a strict lower bound for
    LPA* and D* Lite: a cell whose distance rose but whose new key ``d_new + h`` is
    above ``c_new`` then only counts if the previous search settled it (its stale
    ``g = d_old`` must be raised); one it never reached has ``g = inf`` and nothing
    to undo.
    """
    tol = _tolerance(c_new)
    changed = ~np.isclose(d_old, d_new, rtol=1e-12, atol=1e-9)  # inf == inf: unchanged
    key = np.minimum(d_old, d_new) + h
    result: NDArray[np.bool_] = changed & (key <= c_new + tol)
    if settled is not None:
        result &= settled | (d_new + h <= c_new + tol)
    result[target[1], target[0]] = False
    return result


def reexpanded_cells(
    d_old: NDArray[np.float64],
    d_new: NDArray[np.float64],
    h: NDArray[np.float64],
    c_new: float,
    target: Cell,
    settled: NDArray[np.bool_],
) -> NDArray[np.bool_]:
    """The relevant cells LPA* and D* Lite must expand a second time.

    A settled cell whose distance went up is under-consistent: its first expansion
    sets ``g`` to ``inf``, and if its new key ``d_new + h`` is still at most ``c_new``
    it must be expanded again to take ``d_new``. (The target is never relevant.)
    """
    tol = _tolerance(c_new)
    raised = d_new > d_old + tol
    result: NDArray[np.bool_] = (
        relevant_cells(d_old, d_new, h, c_new, target) & settled & raised
    ) & (d_new + h <= c_new + tol)
    return result


def band_cells(
    d_old: NDArray[np.float64],
    d_new: NDArray[np.float64],
    h: NDArray[np.float64],
    c_new: float,
    h_old: NDArray[np.float64],
    c_old: float,
) -> NDArray[np.bool_]:
    """New territory: unchanged cells the previous search never reached but must now.

    When the optimum rises, cells whose new key ``[d_new + h; d_new]`` is below the
    target's ``[c_new; c_new]`` end every LPA*/D* Lite search with ``g = d_new``; one
    whose old key ``d_old + h_old`` lay above ``c_old`` was never expanded (``g =
    inf``) and needs an expansion now, although its distance did not change. (Twice
    the kernels' key tolerance keeps tied keys out.)
    """
    tol = _tolerance(c_new)
    unchanged = np.isclose(d_old, d_new, rtol=1e-12, atol=1e-9) & np.isfinite(d_new)
    never_expanded = d_old + h_old > c_old + 2 * _tolerance(c_old)
    below = (d_new + h <= c_new + tol) & (d_new < c_new - tol)
    result: NDArray[np.bool_] = unchanged & never_expanded & below
    return result


class DistanceMaps:
    """Root-distance maps of one grid from the oracle, before a change (cached per
    root) and after blocking some cells."""

    def __init__(self, grid: Grid) -> None:
        self.grid = grid
        self.graph: csr_matrix = move_graph(grid.blocked)
        self._old: dict[Cell, NDArray[np.float64]] = {}

    def _dist(self, graph: csr_matrix, root: Cell, limit: float) -> NDArray[np.float64]:
        d = dijkstra(graph, indices=root[1] * self.grid.width + root[0], limit=limit)
        return np.asarray(d, dtype=np.float64).reshape(self.grid.blocked.shape)

    def old(self, root: Cell) -> NDArray[np.float64]:
        if root not in self._old:
            self._old[root] = self._dist(self.graph, root, np.inf)
        return self._old[root]

    def new(self, root: Cell, blocked: Sequence[Cell], limit: float) -> NDArray[np.float64]:
        # Blocking only raises distances, so a cell past ``limit`` >= C_new after the
        # change has min(d_old, d_new) = d_old and is judged by d_old alone: the cut-off
        # (inf there) changes no count and spares most of the grid.
        return self._dist(block_cells(self.graph, self.grid.width, blocked), root, limit)

"""Problem features for the selector, cheap next to the planner they help choose.

Every feature is a number read off a :class:`gridpilot.plugins.contract.Problem`:

============================  ==========================================================
``width``, ``height``         grid size in cells
``cells``                     ``width * height``
``density``                   fraction of blocked cells
``sg_distance_euclidean``     Euclidean start-goal distance (the paper's feature)
``sg_distance_octile``        octile start-goal distance (exact on an empty grid)
``segment_cells``             cells the start-goal segment passes through (supercover)
``segment_blocked_fraction``  fraction of those cells that are blocked
``segment_wall_runs``         maximal runs of blocked cells the segment crosses
``start_component_fraction``  free cells reachable from the start / all free cells
                              (only with ``components=True``: a full flood, O(cells))
============================  ==========================================================

The segment is the straight line between the two cell centres; its *supercover* is
every cell it touches, and where it passes exactly through a grid corner the two side
cells count as one step that is blocked if either is (a diagonal move needs both under
the default movement model). :attr:`Features.compute_ms` is the wall time the
computation took, so the selector's own cost can be reported beside the planner's.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields

import numpy as np
from numba import njit
from numpy.typing import NDArray

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.grid import Heuristic
from gridpilot.plugins.kernels.flood import component_size

__all__ = [
    "BASE_FEATURES",
    "COMPONENT_FEATURES",
    "FEATURE_NAMES",
    "Features",
    "compute_features",
    "segment_profile",
]

#: Features computed for every problem (O(cells) for the density, O(distance) otherwise).
BASE_FEATURES = (
    "width",
    "height",
    "cells",
    "density",
    "sg_distance_euclidean",
    "sg_distance_octile",
    "segment_cells",
    "segment_blocked_fraction",
    "segment_wall_runs",
)
#: Features that need a flood over the free space (``components=True``).
COMPONENT_FEATURES = ("start_component_fraction",)
FEATURE_NAMES = BASE_FEATURES + COMPONENT_FEATURES


@njit(cache=True)
def _segment(blocked, x0, y0, x1, y1):  # type: ignore[no-untyped-def]
    # Walk the supercover of the segment between the cell centres with integer
    # arithmetic: the segment crosses the k-th vertical grid line at parameter
    # (2k - 1) / (2 |dx|) and the j-th horizontal one at (2j - 1) / (2 |dy|);
    # comparing (2k - 1) |dy| with (2j - 1) |dx| orders the crossings exactly.
    adx = abs(x1 - x0)
    ady = abs(y1 - y0)
    sx = 1 if x1 > x0 else -1
    sy = 1 if y1 > y0 else -1
    x = x0
    y = y0
    steps = 1
    n_blocked = 1 if blocked[y, x] else 0
    runs = n_blocked
    previous = blocked[y, x]
    k = 1
    j = 1
    while k <= adx or j <= ady:
        tx = (2 * k - 1) * ady if k <= adx else -1
        ty = (2 * j - 1) * adx if j <= ady else -1
        if ty < 0 or (0 <= tx < ty):
            x += sx
            k += 1
            here = blocked[y, x]
        elif tx < 0 or ty < tx:
            y += sy
            j += 1
            here = blocked[y, x]
        else:  # exactly through a corner: both side cells form one step
            here = blocked[y, x + sx] or blocked[y + sy, x]
            if here:
                n_blocked += 1
            if here and not previous:
                runs += 1
            steps += 1
            previous = here
            x += sx
            y += sy
            k += 1
            j += 1
            here = blocked[y, x]
        if here:
            n_blocked += 1
        if here and not previous:
            runs += 1
        steps += 1
        previous = here
    return steps, n_blocked, runs


def segment_profile(
    blocked: NDArray[np.bool_], start: tuple[int, int], goal: tuple[int, int]
) -> tuple[int, int, int]:
    """``(steps, blocked steps, blocked runs)`` along the supercover of start-goal."""
    steps, n_blocked, runs = _segment(blocked, start[0], start[1], goal[0], goal[1])
    return int(steps), int(n_blocked), int(runs)


@dataclass(frozen=True, slots=True)
class Features:
    """The features of one problem (see the module docstring) and their cost.

    Attributes
    ----------
    compute_ms
        Wall time spent computing them, in milliseconds (not a feature).
    start_component_fraction
        ``None`` unless computed with ``components=True``.
    """

    width: int
    height: int
    cells: int
    density: float
    sg_distance_euclidean: float
    sg_distance_octile: float
    segment_cells: int
    segment_blocked_fraction: float
    segment_wall_runs: int
    start_component_fraction: float | None
    compute_ms: float

    def as_dict(self) -> dict[str, float]:
        """Feature name -> value, for the features that were computed (no timing)."""
        out: dict[str, float] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name != "compute_ms" and value is not None:
                out[f.name] = float(value)
        return out


def compute_features(problem: Problem, *, components: bool = False) -> Features:
    """The features of ``problem``; ``components=True`` adds the flood-based ones."""
    t0 = time.perf_counter_ns()
    grid = problem.grid
    blocked = grid.blocked
    (sx, sy), (gx, gy) = problem.start, problem.goal
    steps, n_blocked, runs = segment_profile(blocked, problem.start, problem.goal)
    component: float | None = None
    if components:
        free_cells = grid.cells - int(np.count_nonzero(blocked))
        if free_cells == 0 or not grid.is_free(problem.start):
            component = 0.0
        else:
            component = component_size(problem) / free_cells
    features = Features(
        width=grid.width,
        height=grid.height,
        cells=grid.cells,
        density=float(np.count_nonzero(blocked)) / blocked.size if blocked.size else 0.0,
        sg_distance_euclidean=math.hypot(gx - sx, gy - sy),
        sg_distance_octile=Heuristic.OCTILE.distance(problem.start, problem.goal),
        segment_cells=steps,
        segment_blocked_fraction=n_blocked / steps,
        segment_wall_runs=runs,
        start_component_fraction=component,
        compute_ms=0.0,
    )
    elapsed = (time.perf_counter_ns() - t0) / 1e6
    object.__setattr__(features, "compute_ms", elapsed)
    return features

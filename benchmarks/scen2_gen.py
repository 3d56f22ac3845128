"""Version-2 scenarios generated with reference costs from the independent oracle.

:func:`generate` builds a scenario as the dynamic track poses them: the map starts
free; an optional base map (e.g. a MovingAI map) is pasted first as patch 0, then
small patches change it between queries: random obstacle blocks, and "doors" that
close a rectangle of the base map and open it again (the base map's own cells).
Queries come in runs sharing a goal (an agent heading somewhere while the map
changes), some with a repeated start, so that incremental sessions can reuse their
search; now and then an endpoint lands on a blocked cell (reference ``-1``). Every
reference is :func:`gridpilot.benchmarks.oracle.cost` on the map as it stands.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from gridpilot.benchmarks import oracle
from gridpilot.plugins.grid import Cell, Grid, Movement
from gridpilot.plugins.patches import Patch, apply_patches
from gridpilot.plugins.scen2 import DynamicScenario, Paste, Query

__all__ = ["COST_MODELS", "generate"]

#: The cost models generated scenarios carry: MovingAI's octile and 4-connected.
COST_MODELS = ("octile", "cardinal")
_MOVEMENTS = (Movement.OCTILE, Movement.FOUR)


def _reference(grid: Grid, start: Cell, goal: Cell) -> tuple[float | None, ...]:
    if not (grid.is_free(start) and grid.is_free(goal)):
        return (None,) * len(_MOVEMENTS)
    costs = [oracle.cost(grid.blocked, start, goal, m) for m in _MOVEMENTS]
    return tuple(None if math.isinf(c) else round(c, 6) for c in costs)


class _Builder:
    def __init__(self, rng: np.random.Generator, width: int, height: int) -> None:
        self.rng, self.width, self.height = rng, width, height
        self.grid = Grid.empty(width, height)
        self.patches: dict[int, NDArray[np.bool_]] = {}
        self.commands: list[Paste | Query] = []

    def paste(self, cells: NDArray[np.bool_], x: int, y: int) -> None:
        pid = len(self.patches)
        self.patches[pid] = cells
        self.grid = apply_patches(self.grid, [Patch(x, y, cells)]).grid
        self.commands.append(Paste(7 + len(self.commands), len(self.commands), pid, x, y))

    def cell(self) -> Cell:
        free = np.argwhere(~self.grid.blocked)
        if len(free) == 0 or self.rng.random() < 0.05:  # now and then a blocked endpoint
            return int(self.rng.integers(0, self.width)), int(self.rng.integers(0, self.height))
        y, x = free[int(self.rng.integers(0, len(free)))]
        return int(x), int(y)

    def query(self, start: Cell, goal: Cell) -> None:
        costs = _reference(self.grid, start, goal)
        tolerances = tuple(0.5e-6 + 1e-9 for _ in costs)
        line = 7 + len(self.commands)
        self.commands.append(Query(line, len(self.commands), start, goal, costs, tolerances))


def generate(
    seed: int,
    *,
    width: int = 24,
    height: int = 18,
    base: Grid | None = None,
    runs: int = 4,
    max_patch: int = 6,
    patch_file: str = "p.patch",
) -> DynamicScenario:
    """A scenario of ``runs`` query runs (2 to 4 queries each) with patches between.

    With ``base``, the scenario is on that map (its size wins over ``width`` and
    ``height``); patches are at most ``max_patch`` cells on a side.
    """
    rng = np.random.default_rng(seed)
    if base is not None:
        width, height = base.width, base.height
    b = _Builder(rng, width, height)
    if base is not None:
        b.paste(base.blocked.copy(), 0, 0)

    doors: list[tuple[int, int, int, int]] = []

    def change() -> None:
        if base is not None and doors and rng.random() < 0.4:  # a closed door opens again
            x, y, w, h = doors.pop(int(rng.integers(0, len(doors))))
            b.paste(base.blocked[y : y + h, x : x + w].copy(), x, y)
            return
        h = int(rng.integers(1, min(max_patch, height) + 1))
        w = int(rng.integers(1, min(max_patch, width) + 1))
        x, y = int(rng.integers(0, width - w + 1)), int(rng.integers(0, height - h + 1))
        if base is not None and rng.random() < 0.5:  # a door closes
            b.paste(np.ones((h, w), dtype=np.bool_), x, y)
            doors.append((x, y, w, h))
            return
        b.paste(rng.random((h, w)) < rng.uniform(0.2, 0.8), x, y)

    for _ in range(3):
        change()
    for _ in range(runs):
        goal, start = b.cell(), b.cell()
        for _ in range(int(rng.integers(2, 5))):
            for _ in range(int(rng.integers(0, 3))):
                change()
            if rng.random() < 0.6:
                start = b.cell()
            b.query(start, goal)
    return DynamicScenario(width, height, COST_MODELS, patch_file, b.patches, tuple(b.commands))

"""Random version-2 scenarios with reference costs from the independent oracle.

Queries come in runs that share a goal (an agent heading somewhere while the map
changes), some with a repeated start, so that incremental sessions get the chance
to reuse their search; some endpoints land on blocked cells (reference ``-1``).
"""

from __future__ import annotations

import math

import numpy as np

from gridpilot.benchmarks import oracle
from gridpilot.plugins.grid import Grid, Movement
from gridpilot.plugins.patches import Patch, apply_patches
from gridpilot.plugins.scen2 import DynamicScenario, Paste, Query

__all__ = ["random_scenario"]


def _reference(
    grid: Grid, start: tuple[int, int], goal: tuple[int, int]
) -> tuple[float | None, ...]:
    out: list[float | None] = []
    for movement in (Movement.OCTILE, Movement.FOUR):
        if not (grid.is_free(start) and grid.is_free(goal)):
            out.append(None)
            continue
        c = oracle.cost(grid.blocked, start, goal, movement)
        out.append(None if math.isinf(c) else round(c, 6))
    return tuple(out)


def random_scenario(
    seed: int, *, width: int = 24, height: int = 18, runs: int = 4, patch_file: str = "p.patch"
) -> DynamicScenario:
    """A scenario of ``runs`` query runs with pastes between the queries."""
    rng = np.random.default_rng(seed)
    patches: dict[int, np.ndarray] = {}
    for pid in range(6):
        h, w = int(rng.integers(1, 6)), int(rng.integers(1, 7))
        density = 0.0 if pid == 0 else float(rng.uniform(0.2, 0.8))
        patches[pid] = rng.random((h, w)) < density
    grid = Grid.empty(width, height)
    commands: list[Paste | Query] = []
    line = 7

    def paste() -> None:
        nonlocal grid, line
        pid = int(rng.integers(0, len(patches)))
        h, w = patches[pid].shape
        x, y = int(rng.integers(0, width - w + 1)), int(rng.integers(0, height - h + 1))
        grid = apply_patches(grid, [Patch(x, y, patches[pid])]).grid
        commands.append(Paste(line, len(commands), pid, x, y))
        line += 1

    def cell() -> tuple[int, int]:
        free = np.argwhere(~grid.blocked)
        if len(free) == 0 or rng.random() < 0.05:  # now and then a blocked endpoint
            return int(rng.integers(0, width)), int(rng.integers(0, height))
        y, x = free[int(rng.integers(0, len(free)))]
        return int(x), int(y)

    for _ in range(3):
        paste()
    for _ in range(runs):
        goal, start = cell(), cell()
        for _ in range(int(rng.integers(2, 5))):
            for _ in range(int(rng.integers(0, 3))):
                paste()
            if rng.random() < 0.6:
                start = cell()
            costs = _reference(grid, start, goal)
            tolerances = tuple(0.5e-6 + 1e-9 for _ in costs)
            commands.append(Query(line, len(commands), start, goal, costs, tolerances))
            line += 1
    return DynamicScenario(
        width, height, ("octile", "cardinal"), patch_file, patches, tuple(commands)
    )

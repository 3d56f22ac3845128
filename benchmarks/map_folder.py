"""Benchmarks on your own maps: every map file of a folder becomes a sweep setting.

A ``.map`` file with its ``.map.scen`` beside it gives scenario rows (spread over the
file's buckets, optimal lengths known); any other map, a MovingAI ``.map`` without
scenarios or a text-rows file (``.txt``, ``.grid``), gives seeded random start-goal
pairs inside its largest connected component, spread evenly over the range of
start-goal distances, with the optimum computed by A*. The settings are the maps,
so reports draw them as categories.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from gridpilot.benchmarks.generators import (
    GenerationFailure,
    Instance,
    components,
    map_features,
    movingai_instances,
    optimal_cost,
    sg_features,
)
from gridpilot.plugins.errors import GridpilotError
from gridpilot.plugins.formats import load_grid_file
from gridpilot.plugins.grid import Grid

__all__ = ["MAP_SUFFIXES", "folder_instances", "map_files"]

#: File names taken as maps; ``.scen`` files are scenarios, everything else is ignored.
MAP_SUFFIXES = (".map", ".txt", ".grid")
_CANDIDATES = 20  #: random pairs drawn per pair kept, to spread over distances


def map_files(root: Path) -> list[str]:
    """The map files below ``root``, relative to it, sorted."""
    return sorted(
        p.relative_to(root).as_posix()
        for p in root.rglob("*")
        if p.is_file() and p.suffix in MAP_SUFFIXES
    )


def _pairs(grid: Grid, n: int, seed: int) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    labels = components(grid.blocked)
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    if sizes.max(initial=0) < 2:
        return []
    ys, xs = np.nonzero(labels == int(np.argmax(sizes)))
    rng = np.random.default_rng(seed)
    a = rng.integers(0, xs.size, n * _CANDIDATES)
    b = rng.integers(0, xs.size, n * _CANDIDATES)
    keep = a != b
    a, b = a[keep], b[keep]
    dist = np.hypot(xs[a] - xs[b], ys[a] - ys[b])
    order = np.argsort(dist, kind="stable")
    # Evenly spaced ranks over the sorted distances: short, middling and long pairs.
    picks = order[np.linspace(0, order.size - 1, min(n, order.size)).astype(int)]
    return [((int(xs[a[i]]), int(ys[a[i]])), (int(xs[b[i]]), int(ys[b[i]]))) for i in picks]


def folder_instances(
    root: Path, rel: str, n: int, seed: int
) -> Iterator[Instance | GenerationFailure]:
    """``n`` instances of the map ``root / rel`` (see the module docstring)."""
    path = root / rel
    params: dict[str, Any] = {"map": rel}
    if path.suffix == ".map" and path.with_name(path.name + ".scen").exists():
        yield from movingai_instances(path, n, root=root)
        return
    try:
        grid = load_grid_file(path)
    except GridpilotError as exc:
        yield GenerationFailure("folder", params, seed, f"map {rel}: {exc}")
        return
    pairs = _pairs(grid, n, seed)
    if not pairs:
        yield GenerationFailure("folder", params, seed, f"map {rel} has no two connected cells")
        return
    base = map_features(grid)
    for k, (start, goal) in enumerate(pairs):
        yield Instance(
            generator="folder",
            params={**params, "pair": k},
            seed=seed,
            grid=grid,
            start=start,
            goal=goal,
            features={**base, **sg_features(start, goal)},
            optimal_cost=optimal_cost(grid, start, goal),
            group=f"folder:{Path(rel).stem}",
        )

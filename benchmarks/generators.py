"""Benchmark instances: random grids, the paper's personalised grids, MovingAI scenarios.

Every generator is deterministic by seed on any machine. Random draws come only
from the raw 64-bit stream of ``numpy.random.PCG64(seed)`` (``random_raw``), whose
output numpy guarantees across versions and platforms; the ``Generator`` methods
built on top of it (``permutation``, ``integers``) carry no such promise, so they
are not used for anything that decides a grid's content.

Random grids
    ``N x N``, exactly ``round(density * N * N)`` blocked cells (chosen as the cells
    with the smallest random keys), start and goal free and in one connected
    component under the movement model (no corner cutting, so 4-connectivity decides
    it), at a Euclidean distance within ``distance_tolerance`` cells of the request
    (default ±0.5 cell, absolute). When no pair exists after the stated number of
    attempts, :func:`random_instance` returns a :class:`GenerationFailure` saying why.

Personalised grids (as DESIGN.md section 6 reads the paper)
    31 wide x 71 high, a one-cell blocked border, start (1, 1), goal (29, 69);
    horizontal walls on rows y = 10, 20, ..., 60, the first anchored at the left
    border, the next at the right, alternately. A wall of length ``L`` covers the
    ``L`` interior cells next to its border (x = 1..L on the left, x = 29-L+1..29 on
    the right), so the longest useful wall, 28, leaves a one-cell gap.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.contract import Budget, Problem, Status
from gridpilot.plugins.formats import read_movingai_map, read_scenarios, spread_over_buckets
from gridpilot.plugins.grid import Cell, Grid, Heuristic, Movement

__all__ = [
    "PERSONALISED_GOAL",
    "PERSONALISED_HEIGHT",
    "PERSONALISED_START",
    "PERSONALISED_WIDTH",
    "GenerationFailure",
    "Instance",
    "components",
    "map_features",
    "movingai_instances",
    "optimal_cost",
    "personalised_grid",
    "personalised_instance",
    "random_instance",
    "sg_features",
]

PERSONALISED_WIDTH = 31
PERSONALISED_HEIGHT = 71
PERSONALISED_START: Cell = (1, 1)
PERSONALISED_GOAL: Cell = (29, 69)
#: Start-goal pairs tried per grid before the grid is redrawn from the same stream.
PAIR_ATTEMPTS = 64
#: Grids drawn per random instance before it is reported as impossible.
GRID_ATTEMPTS = 8


@dataclass(frozen=True, slots=True)
class Instance:
    """One benchmark problem with everything a sweep and the selector need to know.

    ``key`` is a content address over the generator, its parameters, the seed and
    the grid's hash; the same instance made twice has the same key.
    """

    generator: str  #: ``random``, ``personalised`` or ``movingai``
    params: dict[str, Any]  #: the generator's inputs (JSON-ready)
    seed: int | None
    grid: Grid
    start: Cell
    goal: Cell
    features: dict[str, Any]  #: size, density, distances, walls, ... (JSON-ready)
    optimal_cost: float | None
    group: str  #: cross-validation group: generator family or map name
    movement: Movement = Movement.OCTILE
    key: str = field(init=False)

    def __post_init__(self) -> None:
        blob = json.dumps(
            {
                "generator": self.generator,
                "params": self.params,
                "seed": self.seed,
                "grid": self.grid.content_hash,
                "start": list(self.start),
                "goal": list(self.goal),
                "movement": str(self.movement),
            },
            sort_keys=True,
        )
        object.__setattr__(self, "key", hashlib.sha256(blob.encode()).hexdigest()[:32])

    def problem(self, heuristic: Heuristic = Heuristic.EUCLIDEAN) -> Problem:
        """The planning problem of this instance."""
        return Problem(self.grid, self.start, self.goal, self.movement, heuristic)


@dataclass(frozen=True, slots=True)
class GenerationFailure:
    """An instance that could not be made, and why (reported, never dropped)."""

    generator: str
    params: dict[str, Any]
    seed: int | None
    reason: str


def _keys(bitgen: np.random.PCG64, n: int) -> NDArray[np.uint64]:
    return np.asarray(bitgen.random_raw(n), dtype=np.uint64)


def _index(bitgen: np.random.PCG64, n: int) -> int:
    # 64-bit raw draw modulo n: the bias is below n / 2**64, negligible here.
    return int(int(bitgen.random_raw()) % n)


def components(blocked: NDArray[np.bool_]) -> NDArray[np.int32]:
    """Label the 4-connected free components (0 = blocked), i.e. connectivity without
    corner cutting: a diagonal move needs both side cells free, so it never joins
    cells that straight moves do not."""
    from scipy import ndimage

    labels, _ = ndimage.label(~blocked, structure=np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]]))
    return np.asarray(labels, dtype=np.int32)


def map_features(grid: Grid) -> dict[str, Any]:
    """The features of a map's instance that come from the grid alone (no walls)."""
    return {
        "width": grid.width,
        "height": grid.height,
        "cells": grid.cells,
        "density": grid.density,
        "walls": None,
        "wall_length": None,
    }


def sg_features(start: Cell, goal: Cell) -> dict[str, float]:
    """Euclidean and octile start-goal distance."""
    return {
        "sg_euclidean": Heuristic.EUCLIDEAN.distance(start, goal),
        "sg_octile": Heuristic.OCTILE.distance(start, goal),
    }


def optimal_cost(
    grid: Grid, start: Cell, goal: Cell, movement: Movement = Movement.OCTILE
) -> float | None:
    """Optimal path cost by A* with the octile heuristic (``None`` when unreachable)."""
    from gridpilot.plugins.builtin.astar import AStarPlanner
    from gridpilot.plugins.harness import validate_path

    problem = Problem(grid, start, goal, movement, Heuristic.OCTILE)
    result = AStarPlanner().plan(problem, AStarPlanner.Params(), Budget())
    if result.status is not Status.FOUND:
        return None
    return validate_path(problem, result, planner="astar")


def random_instance(
    size: int,
    density: float,
    distance: float,
    seed: int,
    *,
    distance_tolerance: float = 0.5,
    group: str | None = None,
    with_optimal: bool = True,
) -> Instance | GenerationFailure:
    """A random ``size x size`` grid with exact density and a start-goal pair at ``distance``.

    Parameters
    ----------
    density
        Fraction of blocked cells; exactly ``round(density * size**2)`` are blocked.
    distance
        Requested Euclidean start-goal distance; met within ``distance_tolerance`` cells.
    seed
        Seed of the ``PCG64`` stream; the same seed gives the same instance anywhere.
    """
    params: dict[str, Any] = {
        "size": size,
        "density": density,
        "distance": distance,
        "distance_tolerance": distance_tolerance,
    }
    fail = GenerationFailure("random", params, seed, "")
    if size < 2 or not 0.0 <= density < 1.0:
        return GenerationFailure("random", params, seed, "size must be >= 2 and 0 <= density < 1")
    if distance > math.hypot(size - 1, size - 1) + distance_tolerance:
        return GenerationFailure(
            "random",
            params,
            seed,
            f"distance {distance} exceeds the diagonal of a {size}x{size} grid",
        )
    cells = size * size
    n_blocked = round(density * cells)
    if cells - n_blocked < 2:
        return GenerationFailure("random", params, seed, "fewer than two free cells")
    bitgen = np.random.PCG64(seed)
    ys_all, xs_all = np.divmod(np.arange(cells), size)
    for _ in range(GRID_ATTEMPTS):
        order = np.argsort(_keys(bitgen, cells), kind="stable")
        flat = np.zeros(cells, dtype=np.bool_)
        flat[order[:n_blocked]] = True
        blocked = flat.reshape(size, size)
        labels = components(blocked).ravel()
        free_idx = np.flatnonzero(labels)
        for _ in range(PAIR_ATTEMPTS):
            s = int(free_idx[_index(bitgen, len(free_idx))])
            sx, sy = int(xs_all[s]), int(ys_all[s])
            d = np.hypot(xs_all - sx, ys_all - sy)
            ok = np.flatnonzero(
                (labels == labels[s]) & (np.abs(d - distance) <= distance_tolerance)
            )
            if len(ok) == 0:
                continue
            g = int(ok[_index(bitgen, len(ok))])
            start, goal = (sx, sy), (int(xs_all[g]), int(ys_all[g]))
            grid = Grid(blocked)
            features: dict[str, Any] = {
                "width": size,
                "height": size,
                "cells": cells,
                "density": n_blocked / cells,
                **sg_features(start, goal),
                "walls": None,
                "wall_length": None,
            }
            opt = optimal_cost(grid, start, goal) if with_optimal else None
            return Instance(
                generator="random",
                params=params,
                seed=seed,
                grid=grid,
                start=start,
                goal=goal,
                features=features,
                optimal_cost=opt,
                group=group or f"random-{size}-{density:g}-{distance:g}",
            )
    return GenerationFailure(
        fail.generator,
        params,
        seed,
        f"no start-goal pair at distance {distance}±{distance_tolerance} in one component after "
        f"{GRID_ATTEMPTS} grids x {PAIR_ATTEMPTS} starts",
    )


def personalised_grid(walls: int, wall_length: int) -> Grid:
    """The paper's walled 31 x 71 grid with ``walls`` walls of ``wall_length`` cells."""
    width, height = PERSONALISED_WIDTH, PERSONALISED_HEIGHT
    interior = width - 2
    if not 0 <= walls <= 6:
        raise ValueError("walls must be 0..6 (rows y = 10..60)")
    if not 0 <= wall_length < interior:
        raise ValueError(f"wall_length must be 0..{interior - 1} (a gap must stay open)")
    blocked = np.zeros((height, width), dtype=np.bool_)
    blocked[0, :] = blocked[-1, :] = True
    blocked[:, 0] = blocked[:, -1] = True
    for i in range(walls):
        y = 10 * (i + 1)
        if i % 2 == 0:
            blocked[y, 1 : 1 + wall_length] = True
        else:
            blocked[y, width - 1 - wall_length : width - 1] = True
    return Grid(blocked)


def personalised_instance(walls: int, wall_length: int, *, with_optimal: bool = True) -> Instance:
    """The personalised grid as an :class:`Instance` (start (1, 1), goal (29, 69))."""
    grid = personalised_grid(walls, wall_length)
    start, goal = PERSONALISED_START, PERSONALISED_GOAL
    features: dict[str, Any] = {
        "width": grid.width,
        "height": grid.height,
        "cells": grid.cells,
        "density": grid.density,
        **sg_features(start, goal),
        "walls": walls,
        "wall_length": wall_length,
    }
    return Instance(
        generator="personalised",
        params={"walls": walls, "wall_length": wall_length},
        seed=None,
        grid=grid,
        start=start,
        goal=goal,
        features=features,
        optimal_cost=optimal_cost(grid, start, goal) if with_optimal else None,
        group="personalised",
    )


def movingai_instances(
    map_path: Path, per_map: int | None, *, root: Path | None = None
) -> Iterator[Instance | GenerationFailure]:
    """Scenario rows of one MovingAI map as instances, ``per_map`` spread over buckets.

    The scenario's optimal length is the instance's optimal cost; the parameters name
    the map relative to ``root`` (so no machine path lands in the database).
    """
    grid = read_movingai_map(map_path)
    scen = read_scenarios(map_path.with_name(map_path.name + ".scen"), grid)
    rel = map_path.relative_to(root).as_posix() if root is not None else map_path.name
    base = map_features(grid)
    for sc in spread_over_buckets(scen, per_map):
        if not (grid.is_free(sc.start) and grid.is_free(sc.goal)):
            # Legacy rows for other unit types put an endpoint on water or trees.
            yield GenerationFailure(
                "movingai",
                {"map": rel, "scenario_line": sc.line},
                None,
                f"scenario line {sc.line}: start {sc.start} or goal {sc.goal} is not passable",
            )
            continue
        yield Instance(
            generator="movingai",
            params={"map": rel, "scenario_line": sc.line, "bucket": sc.bucket},
            seed=None,
            grid=grid,
            start=sc.start,
            goal=sc.goal,
            features={**base, **sg_features(sc.start, sc.goal), "bucket": sc.bucket},
            optimal_cost=sc.optimal_length,
            group=f"movingai:{map_path.stem}",
        )

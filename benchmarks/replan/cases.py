"""The benchmark's problems, change sites and the cells a change blocks."""

from __future__ import annotations

import itertools
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.capabilities import SessionKind
from gridpilot.plugins.contract import Planner, Problem
from gridpilot.plugins.formats import read_movingai_map, read_scenarios
from gridpilot.plugins.grid import Cell, Grid
from gridpilot.plugins.kernels.flood import reachable
from gridpilot.plugins.registry import load_registry

__all__ = [
    "ACROSS",
    "BESIDE",
    "DEFAULT_MAPS",
    "EXTRA_MAPS",
    "MID",
    "MOVE_SENSE",
    "NEAR_ROOT",
    "NEAR_TARGET",
    "SENSE_AHEAD",
    "WINDOWS",
    "GridCase",
    "SiteSpec",
    "cell_of",
    "change_cells",
    "grid_cases",
    "incremental_planners",
    "placement_label",
    "sample_sites",
]

# Placements (where the change is) and kinds (what it does to the path).
NEAR_TARGET, MID, NEAR_ROOT, MOVE_SENSE = "near target", "mid path", "near root", "move+sense"
ACROSS, BESIDE = "across", "beside"
#: Where a site may fall: the fraction of the path, counted from the search target,
#: is drawn uniformly from the window (for move+sense: how far the robot has moved).
WINDOWS = {
    NEAR_TARGET: (0.05, 0.2),
    MID: (0.4, 0.6),
    NEAR_ROOT: (0.8, 0.95),
    MOVE_SENSE: (0.1, 0.8),
}
#: move+sense changes the cells this many path steps ahead of the moved robot.
SENSE_AHEAD = 5

#: MovingAI maps of the two size classes run by default, and those ``--maps all`` adds.
DEFAULT_MAPS = (
    "cities/Berlin_0_256.map",
    "dao/den520d.map",
    "random/random512-10-0.map",
    "rooms/8room_000.map",
    "sc1/Aftershock.map",
)
EXTRA_MAPS = (
    "bg512/AR0011SR.map",
    "wc3maps512/dustwallowkeys.map",
    "mazes/maze512-1-0.map",
)


# -- problems ---------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class GridCase:
    """A grid of one size class with the problems the benchmark changes and replans."""

    label: str
    size_class: int  #: 256 or 512 (den520d, 256x257, counts as 256)
    problems: tuple[Problem, ...]


def incremental_planners() -> list[Planner]:
    """Installed planners that declare a session kind (they keep state between replans)."""
    return [
        info.planner
        for info in load_registry()
        if info.planner.capabilities.session is not SessionKind.NONE
    ]


def _rng(seed: int, *labels: object) -> np.random.Generator:
    # A stream per (seed, labels): the same labels draw the same numbers in any run,
    # whatever else the run includes.
    key = zlib.crc32(repr(labels).encode())
    return np.random.default_rng([seed, key])


def _random_case(size: int, density: float, n_problems: int, seed: int) -> GridCase:
    rng = _rng(seed, "random", size, density)
    blocked = rng.random((size, size)) < density
    margin = size // 16
    problems: list[Problem] = []
    while len(problems) < n_problems:
        # Start and goal near opposite corners (alternating diagonals), so the path
        # crosses the whole grid.
        a = (int(rng.integers(margin)), int(rng.integers(margin)))
        b = (size - 1 - int(rng.integers(margin)), size - 1 - int(rng.integers(margin)))
        if len(problems) % 2:
            a, b = (size - 1 - a[0], a[1]), (size - 1 - b[0], b[1])
        blocked[a[1], a[0]] = blocked[b[1], b[0]] = False
        grid = Grid(blocked)
        problems = [Problem(grid, p.start, p.goal) for p in problems]  # same grid for all
        problem = Problem(grid, a, b)
        if reachable(problem):
            problems.append(problem)
    return GridCase(f"random {size} d={density}", size, tuple(problems))


def _movingai_case(root: Path, name: str, n_problems: int, seed: int) -> GridCase | None:
    path = root / name
    scen_path = path.with_name(path.name + ".scen")
    if not (path.exists() and scen_path.exists()):
        return None
    grid = read_movingai_map(path)
    usable = [
        s
        for s in read_scenarios(scen_path, grid)
        if grid.is_free(s.start) and grid.is_free(s.goal)
    ]
    usable.sort(key=lambda s: (-s.optimal_length, s.line))
    longest = usable[: max(n_problems, len(usable) // 10)]  # the longest tenth
    rng = _rng(seed, "movingai", name)
    picked = sorted(rng.choice(len(longest), size=min(n_problems, len(longest)), replace=False))
    problems = tuple(Problem(grid, longest[i].start, longest[i].goal) for i in picked)
    size_class = 256 if max(grid.width, grid.height) <= 300 else 512
    return GridCase(f"MovingAI {path.stem}", size_class, problems)


def grid_cases(
    n_problems: int, seed: int, maps: Sequence[str], root: Path | None = None
) -> list[GridCase]:
    """Random 256 and 512 grids at density 0.25, then the MovingAI ``maps`` found in ``root``."""
    cases = [
        _random_case(256, 0.25, n_problems, seed),
        _random_case(512, 0.25, n_problems, seed),
    ]
    if root is not None:
        for name in maps:
            case = _movingai_case(root, name, n_problems, seed)
            if case is not None:
                cases.append(case)
    return sorted(cases, key=lambda c: c.size_class)


# -- sites and changes ------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class SiteSpec:
    """Where one change goes, independent of the planner (whose own path it lands on)."""

    problem: int  #: index into the grid case's problems
    placement: str
    fraction: float  #: drawn from ``WINDOWS[placement]``
    side: int  #: +1 or -1: which side of the path a ``beside`` change takes first


def sample_sites(
    seed: int, label: str, n_problems: int, per_placement: int, placements: Iterable[str]
) -> list[SiteSpec]:
    """``per_placement`` seeded sites per problem and placement, the same in every run.

    Each placement draws from its own stream, so adding a placement or a planner does
    not move the sites of the others; every planner and both change kinds use the
    same sites (paired comparisons).
    """
    sites = []
    for problem in range(n_problems):
        for placement in placements:
            lo, hi = WINDOWS[placement]
            rng = _rng(seed, "sites", label, problem, placement)
            for _ in range(per_placement):
                fraction = float(rng.uniform(lo, hi))
                side = 1 if rng.random() < 0.5 else -1
                sites.append(SiteSpec(problem, placement, fraction, side))
    return sites


def placement_label(placement: str, root_is_goal: bool) -> str:
    """The placement named by what it is for a planner rooted at the goal or the start."""
    if placement == NEAR_TARGET:
        return "near robot (target)" if root_is_goal else "near goal (target)"
    if placement == NEAR_ROOT:
        return "near goal (root)" if root_is_goal else "near start (root)"
    return placement


def cell_of(row: NDArray[np.int64]) -> Cell:
    return (int(row[0]), int(row[1]))


def _diagonal_side_cells(path: NDArray[np.int64]) -> set[Cell]:
    # The side cells of every diagonal move of the path: blocking one forbids the
    # move (no corner cutting), so a "beside" change must leave them free.
    out: set[Cell] = set()
    for a, b in itertools.pairwise(path):
        if a[0] != b[0] and a[1] != b[1]:
            out.add((int(b[0]), int(a[1])))
            out.add((int(a[0]), int(b[1])))
    return out


def change_cells(
    problem: Problem, path: NDArray[np.int64], index: int, kind: str, side: int = 1
) -> list[Cell]:
    """The cells a change of ``kind`` blocks at ``path[index]`` (free cells only).

    ``across``: ``path[index]`` and its two neighbours perpendicular to the direction
    of travel, a short wall that cuts the path. ``beside``: the cells one step to
    ``side`` of ``path[index - 1 .. index + 1]`` (the other side if that yields none)
    that the path neither visits nor needs free for a diagonal move, so the path stays
    legal. Start and goal are never used; the result may be empty.
    """
    grid = problem.grid
    index = min(max(index, 1), len(path) - 2)
    dx, dy = (int(v) for v in path[index + 1] - path[index - 1])
    across = (-int(np.sign(dy)), int(np.sign(dx)))  # perpendicular to travel
    endpoints = {problem.start, problem.goal}
    x, y = cell_of(path[index])
    if kind == ACROSS:
        wall = [(x, y), (x + across[0], y + across[1]), (x - across[0], y - across[1])]
        return [c for c in wall if grid.is_free(c) and c not in endpoints]
    if kind != BESIDE:
        raise ValueError(f"unknown change kind {kind!r}")
    used = {cell_of(p) for p in path} | _diagonal_side_cells(path)
    for s in (side, -side):
        cells = []
        for j in (index - 1, index, index + 1):
            c = (int(path[j][0]) + s * across[0], int(path[j][1]) + s * across[1])
            if grid.is_free(c) and c not in used and c not in endpoints and c not in cells:
                cells.append(c)
        if cells:
            return cells
    return []

"""The suite's problems: hand-made grids that each exercise one thing, seeded random
grids, sealed (unreachable) goals and one big grid for the budget checks."""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gridpilot.plugins.conformance.reference import reference_cost
from gridpilot.plugins.contract import Problem
from gridpilot.plugins.grid import Cell, Grid, Heuristic, Movement

__all__ = [
    "BIG",
    "HAND_MADE",
    "Case",
    "big_grid",
    "make_case",
    "solvable_cases",
    "text_grid",
    "unreachable_cases",
]


@dataclass(frozen=True)
class Case:
    """A named problem and its reference optimum (``inf`` when unreachable)."""

    name: str
    problem: Problem
    optimum: float


def text_grid(rows: Sequence[str]) -> Grid:
    return Grid(np.array([[ch == "#" for ch in row] for row in rows], dtype=np.bool_))


# (name, rows, start, goal): small grids that each exercise one thing.
HAND_MADE: tuple[tuple[str, tuple[str, ...], Cell, Cell], ...] = (
    ("open", ("........",) * 6, (0, 0), (7, 5)),
    ("row", ("..........",), (9, 0), (0, 0)),
    ("column", (".",) * 7, (0, 0), (0, 6)),
    ("two_cells", ("..",), (0, 0), (1, 0)),
    ("corner_squeeze", (".#", "#."), (0, 0), (1, 1)),
    (
        "wall_gap",
        ("....#.....", "....#.....", "....#.....", "....#.....", ".........."),
        (0, 0),
        (9, 0),
    ),
    (
        "diagonal_leak",
        ("...#....", "...#....", "...#....", "....#...", "....#...", "....#..."),
        (0, 0),
        (7, 5),
    ),
    (
        "u_trap",
        (
            "............",
            "..#######...",
            "........#...",
            "........#...",
            "..#######...",
            "............",
        ),
        (4, 2),
        (11, 3),
    ),
    (
        "maze",
        (
            ".#.......",
            ".#.#####.",
            ".#.#...#.",
            ".#.#.#.#.",
            "...#.#...",
            "####.####",
            ".....#...",
        ),
        (0, 0),
        (8, 6),
    ),
    (
        "rooms",
        (
            "...#......#...",
            "...#......#...",
            "..........#...",
            "...#......#...",
            "####.####.##.#",
            "...#......#...",
            "...#..........",
            "...#......#...",
        ),
        (0, 0),
        (13, 7),
    ),
)

_REFERENCE_CACHE: dict[tuple[str, Cell, Cell, Movement], float] = {}
_CACHE_LOCK = threading.Lock()


def make_case(
    name: str,
    grid: Grid,
    start: Cell,
    goal: Cell,
    movement: Movement,
    heuristic: Heuristic = Heuristic.OCTILE,
) -> Case:
    """A named case with its reference optimum (cached by grid content and endpoints)."""
    key = (grid.content_hash, start, goal, movement)
    with _CACHE_LOCK:
        optimum = _REFERENCE_CACHE.get(key)
    if optimum is None:
        optimum = reference_cost(grid, start, goal, movement)
        with _CACHE_LOCK:
            _REFERENCE_CACHE[key] = optimum
    problem = Problem(grid, start, goal, movement=movement, heuristic=heuristic)
    return Case(f"{name}/{movement.value}/{heuristic.value}", problem, optimum)


def _random_grid(rng: np.random.Generator, max_side: int) -> tuple[Grid, Cell, Cell] | None:
    w, h = int(rng.integers(1, max_side + 1)), int(rng.integers(1, max_side + 1))
    density = float(rng.choice([0.0, 0.1, 0.2, 0.3, 0.4]))
    blocked = rng.random((h, w)) < density
    free = np.argwhere(~blocked)
    if len(free) == 0:
        return None
    (sy, sx), (gy, gx) = free[rng.integers(len(free))], free[rng.integers(len(free))]
    return Grid(blocked), (int(sx), int(sy)), (int(gx), int(gy))


def solvable_cases(
    movements: Sequence[Movement],
    heuristics: Sequence[Heuristic],
    *,
    random_cases: int,
    seed: int,
) -> list[Case]:
    """The hand-made grids and ``random_cases`` seeded random ones per movement model.

    The heuristics take turns over the cases, so every declared one is exercised.
    """
    cases = []
    for movement in movements:
        for i, (name, rows, start, goal) in enumerate(HAND_MADE):
            h = heuristics[i % len(heuristics)]
            cases.append(make_case(name, text_grid(rows), start, goal, movement, h))
        rng = np.random.default_rng([seed, list(Movement).index(movement)])
        made = 0
        while made < random_cases:
            drawn = _random_grid(rng, 32 if made % 4 == 3 else 16)
            if drawn is not None:
                h = heuristics[made % len(heuristics)]
                cases.append(make_case(f"random{made}", *drawn, movement, h))
                made += 1
    return cases


def _room_grid(width: int, height: int, room: tuple[int, int, int, int], leak: bool) -> Grid:
    """Open grid with a sealed rectangular ring of walls (x0, y0, x1, y1 inclusive).

    With ``leak`` the ring's top-left corner cell is freed: the inside is then
    joined to the outside only by the diagonal from that corner to the first inside
    cell, a move the corner rule forbids (both its side cells are wall).
    """
    blocked = np.zeros((height, width), dtype=np.bool_)
    x0, y0, x1, y1 = room
    blocked[y0, x0 : x1 + 1] = blocked[y1, x0 : x1 + 1] = True
    blocked[y0 : y1 + 1, x0] = blocked[y0 : y1 + 1, x1] = True
    if leak:
        blocked[y0, x0] = False
    return Grid(blocked)


def unreachable_cases(kind: str, movements: Sequence[Movement]) -> list[Case]:
    """Sealed goals: ``walled_off`` (a wall across the grid) or ``closed_room``."""
    cases = []
    for movement in movements:
        if kind == "walled_off":
            for width, height, wall_x in ((7, 5, 3), (30, 20, 12), (64, 48, 50)):
                blocked = np.zeros((height, width), dtype=np.bool_)
                blocked[:, wall_x] = True
                grid = Grid(blocked)
                cases.append(
                    make_case(
                        f"wall{width}x{height}", grid, (0, 0), (width - 1, height - 1), movement
                    )
                )
                cases.append(
                    make_case(
                        f"wall{width}x{height}-back",
                        grid,
                        (width - 1, 0),
                        (0, height - 1),
                        movement,
                    )
                )
        else:
            for width, height, room in ((12, 10, (3, 3, 8, 7)), (64, 64, (40, 30, 50, 40))):
                grid = _room_grid(width, height, room, leak=False)
                inside = (room[0] + 2, room[1] + 2)
                cases.append(
                    make_case(f"room{width}x{height}-goal", grid, (0, 0), inside, movement)
                )
                cases.append(
                    make_case(f"room{width}x{height}-start", grid, inside, (0, 0), movement)
                )
                if movement is not Movement.OCTILE_CORNER_CUTTING:
                    leaky = _room_grid(width, height, room, leak=True)
                    cases.append(
                        make_case(f"leaky{width}x{height}", leaky, (0, 0), inside, movement)
                    )
    return cases


BIG = 1000


def big_grid() -> Grid:
    """1000 x 1000 with long walls to wind around: a full search expands most cells."""
    blocked = np.zeros((BIG, BIG), dtype=np.bool_)
    for i, y in enumerate(range(20, BIG, 40)):
        if i % 2:
            blocked[y, 30:] = True
        else:
            blocked[y, :-30] = True
    return Grid(blocked)

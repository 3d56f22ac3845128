"""Replanning benchmark for the incremental planners: ``python -m benchmarks.replan``.

The claim under test (issue 3, item 5): after a local change (a few cells near the
path) a replan costs at least 10x fewer expansions than planning from scratch, on
256x256 and 512x512 maps.

For every installed planner whose class implements ``open_session`` (found through
the registry), on seeded random 256x256 and 512x512 grids (density 0.25) and on
MovingAI maps of those sizes (long ``.scen`` scenarios as start and goal), for
several problems per grid and several seeded change *sites* per placement:

1. open a session and plan (the initial search);
2. block a few cells at the site: ``across`` the path (the path cell and the cells
   beside it, perpendicular to travel: the path is cut, a detour is forced) or
   ``beside`` it (up to three free cells next to the path, none the path uses or
   whose blocking forbids one of its diagonal moves: the old path stays legal, so
   the optimum is unchanged, but the planner must prove that);
3. replan in the session, then plan from scratch with the same planner (and A*, for
   reference) on the changed grid; both costs are checked against each other and
   against an independent oracle (:mod:`benchmarks.oracle`, scipy csgraph).

Placements are named by what they are for each planner. The search *root* is the
goal for D* and D* Lite (backward searches) and the start for LPA*; the search
*target* is the other end. "Near robot" (D*, D* Lite) and "near goal" (LPA*) are
near the target, "near goal" (D*, D* Lite) and "near start" (LPA*) near the root.
For planners whose start may move there is also ``move+sense``: the robot advances
along the path and the cells 5 steps ahead of it are changed, the use D* Lite was
made for.

The floor. A change alters the true root distance ``d`` of some cells. An
incremental search that maintains ``g`` toward the root (LPA*, D* Lite) must expand
every such cell whose key lies below the target's new key, that is every cell ``s``
other than the target with ``d_old(s) != d_new(s)`` and ``min(d_old(s), d_new(s)) +
h(target, s) <= C_new`` (``C_new`` the new optimal cost), except a cell whose
distance rose past that key and which the previous search never settled (it holds
no stale ``g`` to undo; this matters after a start move). When the optimum rose,
the cells with an unchanged distance whose new key is below ``C_new`` but whose old
key was above ``C_old`` (never reached before: the *band*) must be expanded too.
Those are the *relevant* cells, counted with distance maps from the oracle;
``scratch / relevant`` caps the expansion ratio any such planner can reach at that
site: where the cap is below 10x, the 10x target is out of reach for this family of
algorithms. LPA* and D* Lite expand a settled cell whose distance rose twice (``g :=
inf``, then ``d_new``) when its new key stays below ``C_new``: the *2-pass* floor
adds those. D* keeps the same distances as ``h`` but need not correct every one
(the table shows how often it stays above the floor).
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import statistics
import textwrap
import time
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from benchmarks.oracle import block_cells, move_graph
from plugins.contract import Budget, CellChange, Planner, PlanResult, Problem, Status
from plugins.errors import InputError
from plugins.formats import read_movingai_map, read_scenarios
from plugins.grid import SQRT2, Cell, Grid, Heuristic
from plugins.harness import validate_path
from plugins.kernels.flood import reachable
from plugins.registry import load_registry

__all__ = [
    "ACROSS",
    "BESIDE",
    "DEFAULT_MAPS",
    "EXTRA_MAPS",
    "MID",
    "MOVE_SENSE",
    "NEAR_ROOT",
    "NEAR_TARGET",
    "TARGET_RATIO",
    "DistanceMaps",
    "GridCase",
    "SiteResult",
    "SiteSpec",
    "Skip",
    "Summary",
    "TargetLine",
    "band_cells",
    "change_cells",
    "grid_cases",
    "heuristic_map",
    "incremental_planners",
    "main",
    "placement_label",
    "reexpanded_cells",
    "relevant_cells",
    "run_site",
    "sample_sites",
    "settled_cells",
    "summarise",
    "summary_rows",
    "target_lines",
    "verdict",
]

NO_LIMITS = Budget()
#: The issue's target: scratch expansions / replan expansions.
TARGET_RATIO = 10.0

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
    """Installed planners whose class overrides :meth:`Planner.open_session`."""
    return [
        info.planner
        for info in load_registry()
        if type(info.planner).open_session is not Planner.open_session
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


def _cell(row: NDArray[np.int64]) -> Cell:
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
    x, y = _cell(path[index])
    if kind == ACROSS:
        wall = [(x, y), (x + across[0], y + across[1]), (x - across[0], y - across[1])]
        return [c for c in wall if grid.is_free(c) and c not in endpoints]
    if kind != BESIDE:
        raise ValueError(f"unknown change kind {kind!r}")
    used = {_cell(p) for p in path} | _diagonal_side_cells(path)
    for s in (side, -side):
        cells = []
        for j in (index - 1, index, index + 1):
            c = (int(path[j][0]) + s * across[0], int(path[j][1]) + s * across[1])
            if grid.is_free(c) and c not in used and c not in endpoints and c not in cells:
                cells.append(c)
        if cells:
            return cells
    return []


# -- the floor --------------------------------------------------------------------------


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


# -- running one site -------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class SiteResult:
    """The measurements of one planner at one site with one change kind."""

    grid: str
    size_class: int
    planner: str
    placement: str
    kind: str
    cells: int  #: cells blocked
    scratch_expansions: int
    replan_expansions: int
    astar_expansions: int
    #: the floor: cells whose root distance changed with a key below C_new (settled-aware,
    #: see :func:`relevant_cells`) plus the band (:func:`band_cells`)
    relevant: int
    band: int  #: of those, unchanged cells first reached now (the optimum rose)
    two_pass: int  #: the LPA*/D* Lite floor: relevant cells plus their second expansions
    scratch_ms: float
    replan_ms: float

    @property
    def ratio(self) -> float:
        """Scratch expansions over replan expansions."""
        return self.scratch_expansions / max(self.replan_expansions, 1)

    @property
    def cap(self) -> float:
        """The best ratio the floor allows: scratch over relevant cells."""
        return self.scratch_expansions / max(self.relevant, 1)


@dataclass(frozen=True, slots=True)
class Skip:
    """A site that was not measured, and why."""

    grid: str
    size_class: int
    planner: str
    placement: str
    kind: str
    reason: str  #: NO_CELLS or CUT_OFF


#: Skip reasons: no free cell fits the change; the change cuts the goal off (both
#: searches agree there is no path; the floor needs a finite new cost).
NO_CELLS, CUT_OFF = "no cell fits", "cuts the goal off"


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


def _cpu_ms(t0: int) -> float:
    return (time.process_time_ns() - t0) / 1e6


def _check_same_cost(problem: Problem, replanned: PlanResult, scratch: PlanResult) -> float:
    a = validate_path(problem, replanned)
    b = validate_path(problem, scratch)
    if replanned.status is not scratch.status or not (
        (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=1e-9)
    ):
        raise AssertionError(
            f"replan gave {replanned.status} {a}, from scratch {scratch.status} {b}"
        )
    return a


def run_site(
    planner: Planner,
    case: GridCase,
    site: SiteSpec,
    kind: str,
    *,
    root_is_goal: bool,
    oracle: DistanceMaps,
    astar: Planner,
) -> SiteResult | Skip:
    """Plan, change at ``site``, replan and plan from scratch; a :class:`Skip` if no
    change fits there or it cuts the goal off (after checking that the replan, the
    scratch plan and A* all say so).

    Raises ``AssertionError`` when the replan, the scratch plan and the oracle disagree.
    """
    problem = case.problems[site.problem]
    params = planner.Params()
    session = planner.open_session(problem, params)
    first = session.replan()
    if first.status is not Status.FOUND:
        raise AssertionError(f"{planner.name}: no initial path on {case.label}")
    path = first.path
    last = len(path) - 1
    start: Cell | None = None
    if site.placement == MOVE_SENSE:
        at = int(site.fraction * last)
        start = _cell(path[at])
        index = at + SENSE_AHEAD
    else:
        from_target = site.fraction if root_is_goal else 1.0 - site.fraction
        index = int(from_target * last)
    cells = change_cells(problem, path, index, kind, site.side)
    if start is not None:
        cells = [c for c in cells if c != start]
    label = placement_label(site.placement, root_is_goal)

    def skip(reason: str) -> Skip:
        return Skip(case.label, case.size_class, planner.name, label, kind, reason)

    if not cells:
        return skip(NO_CELLS)
    t0 = time.process_time_ns()
    replanned = session.replan([CellChange(c, True) for c in cells], start=start)
    replan_ms = _cpu_ms(t0)
    changed = session.problem
    t0 = time.process_time_ns()
    scratch = planner.plan(changed, params, NO_LIMITS)
    scratch_ms = _cpu_ms(t0)
    cost = _check_same_cost(changed, replanned, scratch)
    reference = astar.plan(changed, astar.Params(), NO_LIMITS)
    if math.isnan(cost):
        if reference.status is not Status.NO_PATH:
            raise AssertionError(f"{planner.name} found no path, A* says {reference.status}")
        return skip(CUT_OFF)
    root, target = (changed.goal, changed.start) if root_is_goal else (changed.start, changed.goal)
    d_old = oracle.old(root)
    d_new = oracle.new(root, cells, limit=cost * (1 + 1e-9) + 2.0)
    oracle_cost = float(d_new[target[1], target[0]])
    if not math.isclose(oracle_cost, cost, rel_tol=1e-9):
        raise AssertionError(f"{planner.name}: replanned cost {cost}, oracle {oracle_cost}")
    if kind == BESIDE and start is None:
        old_cost = float(d_old[target[1], target[0]])
        if not math.isclose(old_cost, cost, rel_tol=1e-9):  # the path stayed legal
            raise AssertionError(f"a beside change moved the optimum {old_cost} -> {cost}")
    shape = changed.grid.blocked.shape
    h = heuristic_map(shape, target, changed.heuristic)
    # The previous search ran toward the old target (D* Lite's start before a move).
    old_target = problem.start if root_is_goal else problem.goal
    h_old = heuristic_map(shape, old_target, problem.heuristic)
    c_old = float(d_old[old_target[1], old_target[0]])
    settled = settled_cells(d_old, h_old, c_old, old_target)
    relevant = int(relevant_cells(d_old, d_new, h, cost, target, settled).sum())
    band = int(band_cells(d_old, d_new, h, cost, h_old, c_old).sum())
    twice = int(reexpanded_cells(d_old, d_new, h, cost, target, settled).sum())
    return SiteResult(
        grid=case.label,
        size_class=case.size_class,
        planner=planner.name,
        placement=label,
        kind=kind,
        cells=len(cells),
        scratch_expansions=scratch.expansions,
        replan_expansions=replanned.expansions,
        astar_expansions=reference.expansions,
        relevant=relevant + band,
        band=band,
        two_pass=relevant + band + twice,
        scratch_ms=scratch_ms,
        replan_ms=replan_ms,
    )


def _moves_start(planner: Planner, problem: Problem) -> bool:
    # Ask the session itself: a planner that cannot move its start raises a typed error.
    session = planner.open_session(problem, planner.Params())
    result = session.replan()
    if result.status is not Status.FOUND or len(result.path) < 2:
        return False
    try:
        session.replan(start=_cell(result.path[1]))
    except (InputError, NotImplementedError):
        return False
    return True


# -- summaries and targets --------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Summary:
    """Site results of one group (a grid or a size class; planner; placement; kind)."""

    sites: int
    skipped: int
    scratch: float  #: median scratch expansions
    astar: float  #: median A* expansions on the changed grid
    replan: float  #: median replan expansions
    ratio_median: float
    ratio_p10: float
    ratio_share: float  #: share of sites with ratio >= TARGET_RATIO
    relevant: float  #: median relevant cells
    band: float  #: median band cells among them
    cap_median: float
    cap_share: float  #: share of sites where the floor allows TARGET_RATIO
    reached: int  #: sites with ratio >= TARGET_RATIO among those where the floor allows it
    allowed: int  #: sites where the floor allows TARGET_RATIO
    at_floor: float  #: share of sites with replan expansions >= relevant cells
    two_pass: float  #: median LPA*/D* Lite floor (relevant + re-expanded)
    two_pass_cap: float  #: median of scratch / 2-pass floor
    at_two_pass: float  #: share of sites with replan expansions >= that floor
    time_ratio: float  #: median scratch / replan CPU time


def summarise(results: Sequence[SiteResult], skipped: int = 0) -> Summary:
    """Medians, the 10th percentile and shares over ``results`` (at least one)."""
    ratios = np.array([r.ratio for r in results])
    caps = np.array([r.cap for r in results])
    allowed = caps >= TARGET_RATIO
    return Summary(
        sites=len(results),
        skipped=skipped,
        scratch=statistics.median(r.scratch_expansions for r in results),
        astar=statistics.median(r.astar_expansions for r in results),
        replan=statistics.median(r.replan_expansions for r in results),
        ratio_median=float(np.median(ratios)),
        ratio_p10=float(np.percentile(ratios, 10)),
        ratio_share=float(np.mean(ratios >= TARGET_RATIO)),
        relevant=statistics.median(r.relevant for r in results),
        band=statistics.median(r.band for r in results),
        cap_median=float(np.median(caps)),
        cap_share=float(np.mean(allowed)),
        reached=int(np.sum(allowed & (ratios >= TARGET_RATIO))),
        allowed=int(np.sum(allowed)),
        at_floor=float(np.mean([r.replan_expansions >= r.relevant for r in results])),
        two_pass=statistics.median(r.two_pass for r in results),
        two_pass_cap=statistics.median(r.scratch_expansions / max(r.two_pass, 1) for r in results),
        at_two_pass=float(np.mean([r.replan_expansions >= r.two_pass for r in results])),
        time_ratio=statistics.median(r.scratch_ms / max(r.replan_ms, 1e-6) for r in results),
    )


GroupKey = tuple[str, str, str, str]


def _key(r: SiteResult | Skip, by_grid: bool) -> GroupKey:
    return (r.grid if by_grid else str(r.size_class), r.planner, r.placement, r.kind)


def _group(results: Iterable[SiteResult], by_grid: bool) -> dict[GroupKey, list[SiteResult]]:
    groups: dict[GroupKey, list[SiteResult]] = {}
    for r in results:
        groups.setdefault(_key(r, by_grid), []).append(r)
    return groups


def _skip_counts(skips: Iterable[Skip], by_grid: bool) -> dict[GroupKey, dict[str, int]]:
    counts: dict[GroupKey, dict[str, int]] = {}
    for k in skips:
        reasons = counts.setdefault(_key(k, by_grid), {})
        reasons[k.reason] = reasons.get(k.reason, 0) + 1
    return counts


@dataclass(frozen=True, slots=True)
class TargetLine:
    """One checked target: a (size class, planner, placement, kind) group."""

    passed: bool  #: median ratio >= TARGET_RATIO
    allows: bool  #: the median site's floor cap >= TARGET_RATIO
    every_site: bool  #: 10th percentile >= TARGET_RATIO (the claim at nine sites in ten)
    #: the planner stayed at or above the 2-pass floor at every site of the group, and
    #: that floor caps the median site below TARGET_RATIO
    two_pass_bound: bool
    text: str


def target_lines(results: Sequence[SiteResult], skips: Sequence[Skip] = ()) -> list[TargetLine]:
    """One line per (size class, planner, placement, kind), sorted as the results came.

    A group passes when its median ratio is at least :data:`TARGET_RATIO`; the floor
    allows the target when the median site's cap is at least that too.
    """
    out = []
    skipped = _skip_counts(skips, by_grid=False)
    for key, group in _group(results, by_grid=False).items():
        size, planner, placement, kind = key
        s = summarise(group, sum(skipped.get(key, {}).values()))
        passed = s.ratio_median >= TARGET_RATIO
        allows = s.cap_median >= TARGET_RATIO
        two_pass_bound = s.at_two_pass == 1.0 and s.two_pass_cap < TARGET_RATIO
        text = (
            f"[{'PASS' if passed else 'FAIL'}] {size}: {planner} {placement}, {kind}: "
            f"median {s.ratio_median:.1f}x, p10 {s.ratio_p10:.1f}x, "
            f">= {TARGET_RATIO:.0f}x at {s.ratio_share:.0%} of {s.sites} sites"
            + (f" (+{s.skipped} skipped)" if s.skipped else "")
            + "; floor cap "
            f"median {s.cap_median:.1f}x, {TARGET_RATIO:.0f}x attainable at "
            f"{s.cap_share:.0%} of sites, reached at {s.reached} of those {s.allowed}; "
            f"2-pass cap median {s.two_pass_cap:.1f}x"
        )
        if not passed and not allows:
            text += " (ruled out by the floor)"
        elif not passed and two_pass_bound:
            text += " (attainable, but not for a search that expands raised cells twice)"
        elif not passed:
            text += " (attainable, not reached)"
        line = TargetLine(passed, allows, s.ratio_p10 >= TARGET_RATIO, two_pass_bound, text)
        out.append(line)
    return out


def verdict(lines: Sequence[TargetLine]) -> str:
    """One line on issue 3 item 5, counted from the target lines."""
    passed = sum(t.passed for t in lines)
    floor_bound = sum(not t.passed and not t.allows for t in lines)
    open_ = len(lines) - passed - floor_bound
    robust = sum(t.every_site for t in lines)
    two_pass = sum(not t.passed and t.allows and t.two_pass_bound for t in lines)
    if passed == len(lines):
        head = "MET"
    elif open_ == 0:
        head = "NOT MET as stated, and not attainable for every local change"
    else:
        head = "NOT MET"
    return (
        f"Issue 3 item 5 (>= {TARGET_RATIO:.0f}x fewer expansions than from scratch after a "
        f"local change, 256 and 512): {head}: {passed} of {len(lines)} targets pass on the "
        f"median ({robust} also at the 10th percentile); {floor_bound} fail where the floor "
        f"caps the median site below {TARGET_RATIO:.0f}x; {open_} fail although the floor "
        f"allows {TARGET_RATIO:.0f}x, {two_pass} of them held below it by the planner's own "
        "2-pass floor."
    )


# -- printing ---------------------------------------------------------------------------


def _print_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(headers)]
    line = "  ".join(h.ljust(w) for h, w in zip(headers, widths, strict=True))
    print(line)
    print("-" * len(line))
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())


def summary_rows(results: Sequence[SiteResult], skips: Sequence[Skip]) -> list[list[str]]:
    """The replanning table's rows: one per (grid, planner, placement, kind)."""
    groups = _group(results, by_grid=True)
    skipped = _skip_counts(skips, by_grid=True)
    rows = []
    for key in dict.fromkeys([*groups, *skipped]):  # a group may hold skips only
        n_skipped = sum(skipped.get(key, {}).values())
        if key not in groups:
            why = ", ".join(f"{n} {reason}" for reason, n in sorted(skipped[key].items()))
            rows.append([*key, f"0+{n_skipped}", f"(no site measured: {why})"] + [""] * 14)
            continue
        s = summarise(groups[key], n_skipped)
        rows.append(
            [
                *key,
                f"{s.sites}" + (f"+{s.skipped}" if s.skipped else ""),
                f"{s.scratch:.0f}",
                f"{s.astar:.0f}",
                f"{s.replan:.0f}",
                f"{s.ratio_median:.1f}x",
                f"{s.ratio_p10:.1f}x",
                f"{s.ratio_share:.0%}",
                f"{s.relevant:.0f}",
                f"{s.band:.0f}",
                f"{s.cap_median:.1f}x",
                f"{s.cap_share:.0%}",
                f"{s.at_floor:.0%}",
                f"{s.two_pass:.0f}",
                f"{s.at_two_pass:.0%}",
                f"{s.time_ratio:.1f}x",
            ]
        )
    return rows


def _static_times(
    planners: Sequence[Planner], problem: Problem, repeats: int
) -> list[tuple[float, float, int]]:
    """Median wall and CPU ms and expansions of ``plan()`` for each planner.

    The planners take turns within every repeat, so a busy machine slows them alike.
    """
    for p in planners:
        p.plan(problem, p.Params(), NO_LIMITS)  # warm-up: compilation and caches stay out
    wall: list[list[float]] = [[] for _ in planners]
    cpu: list[list[float]] = [[] for _ in planners]
    expansions = [0] * len(planners)
    for _ in range(repeats):
        for i, p in enumerate(planners):
            c0 = time.process_time_ns()
            t0 = time.perf_counter_ns()
            result = p.plan(problem, p.Params(), NO_LIMITS)
            wall[i].append((time.perf_counter_ns() - t0) / 1e6)
            cpu[i].append(_cpu_ms(c0))
            expansions[i] = result.expansions
    return [
        (statistics.median(w), statistics.median(c), e)
        for w, c, e in zip(wall, cpu, expansions, strict=True)
    ]


def _print_static(cases: Sequence[GridCase], planners: Sequence[Planner], repeats: int) -> None:
    print()
    print(
        "Static solving time against A* on the same problems (each grid's first problem; medians)"
    )
    astar = load_registry().get("astar")
    rows = []
    for case in cases:
        problem = case.problems[0]
        (a_ms, a_cpu, a_exp), *timed = _static_times([astar, *planners], problem, repeats)
        for p, (ms, cpu, exp) in zip(planners, timed, strict=True):
            rows.append(
                [
                    case.label,
                    p.name,
                    f"{ms:.2f}",
                    f"{cpu:.2f}",
                    str(exp),
                    f"{a_ms:.2f}",
                    f"{a_cpu:.2f}",
                    str(a_exp),
                    f"{ms / a_ms:.2f}",
                    f"{cpu / a_cpu:.2f}",
                ]
            )
    _print_table(
        [
            "grid",
            "planner",
            "wall ms",
            "cpu ms",
            "expansions",
            "astar wall",
            "astar cpu",
            "astar exp",
            "wall / astar",
            "cpu / astar",
        ],
        rows,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark; print the replanning table, the targets and the static table."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.replan",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--problems", type=int, default=3, help="start/goal pairs per grid")
    parser.add_argument(
        "--sites", type=int, default=3, help="change sites per problem and placement"
    )
    parser.add_argument(
        "--maps",
        choices=("default", "all", "none"),
        default="default",
        help=f"MovingAI maps: {len(DEFAULT_MAPS)} by default, all adds {', '.join(EXTRA_MAPS)}",
    )
    parser.add_argument("--planners", nargs="*", help="only these incremental planners")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats (static table)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--no-static", action="store_true", help="skip the static table")
    args = parser.parse_args(argv)

    t_start = time.perf_counter()
    planners = [p for p in incremental_planners() if not args.planners or p.name in args.planners]
    if not planners:
        print("no installed planner implements open_session")
        return 1
    astar = load_registry().get("astar")
    root = Path(os.environ.get("GRIDPILOT_MOVINGAI_DIR", "../shared/data/movingai"))
    maps = {"default": DEFAULT_MAPS, "all": DEFAULT_MAPS + EXTRA_MAPS, "none": ()}[args.maps]
    if maps and not root.is_dir():
        print(f"MovingAI maps not found in {root}: set GRIDPILOT_MOVINGAI_DIR (random grids only)")
    cases = grid_cases(args.problems, args.seed, maps, root if root.is_dir() else None)

    # The planner's root: a session that can move its start searches from the goal.
    warm = Problem(Grid.empty(16, 16), (0, 0), (15, 15))
    root_is_goal = {p.name: _moves_start(p, warm) for p in planners}
    for p in planners:  # compile every kernel outside the measured runs
        for kind in (ACROSS, BESIDE):
            case = GridCase("warm-up", 16, (warm,))
            run_site(
                p, case, SiteSpec(0, MID, 0.5, 1), kind,
                root_is_goal=root_is_goal[p.name], oracle=DistanceMaps(warm.grid), astar=astar,
            )  # fmt: skip

    results: list[SiteResult] = []
    skips: list[Skip] = []
    for case in cases:
        oracle = DistanceMaps(case.problems[0].grid)
        for p in planners:
            placements = [NEAR_TARGET, MID, NEAR_ROOT]
            if root_is_goal[p.name]:
                placements.append(MOVE_SENSE)
            sites = sample_sites(args.seed, case.label, len(case.problems), args.sites, placements)
            for site in sites:
                for kind in (ACROSS, BESIDE):
                    r = run_site(
                        p, case, site, kind,
                        root_is_goal=root_is_goal[p.name], oracle=oracle, astar=astar,
                    )  # fmt: skip
                    if isinstance(r, Skip):
                        skips.append(r)
                    else:
                        results.append(r)
        print(f"  {case.label}: done ({time.perf_counter() - t_start:.0f} s)", flush=True)

    print()
    legend = (
        f"Replanning after a local change: {args.problems} problems per grid (long ones), "
        f"{args.sites} seeded sites per problem and placement, seed {args.seed}. across = "
        "the path cell and its 2 perpendicular neighbours blocked (detour forced); beside = "
        "up to 3 free cells next to the path blocked, the path stays legal (optimum "
        f"unchanged). move+sense: robot moved 10-80 % along, change {SENSE_AHEAD} steps "
        "ahead. Root = goal for D*/D* Lite, start for LPA*. Expansion counts are medians "
        "over the sites: scratch = the same planner on the changed grid, A* = A* there (for "
        "reference), replan = the session's replan; ratio = scratch / replan expansions "
        "(median, 10th percentile, "
        f"share >= {TARGET_RATIO:.0f}x); relevant = cells the floor says must be expanded "
        "(band = those of them first reached now, their distance unchanged); "
        "cap = scratch / relevant (median, share of sites where it allows "
        f"{TARGET_RATIO:.0f}x); >=floor = share of sites whose replan expanded at least "
        "the relevant count; 2-pass = relevant + the raised ones LPA*/D* Lite must expand "
        "again (median), >=2-pass = share of sites at or above it; time = scratch / "
        "replan CPU time. sites: measured+skipped (no free cell fits the change, or it "
        "cuts the goal off: no path, no floor)."
    )
    print(textwrap.fill(legend, width=99))
    _print_table(
        [
            "grid",
            "planner",
            "placement",
            "kind",
            "sites",
            "scratch",
            "A*",
            "replan",
            "ratio",
            "p10",
            f">={TARGET_RATIO:.0f}x",
            "relevant",
            "band",
            "cap",
            "cap>=10",
            ">=floor",
            "2-pass",
            ">=2-pass",
            "time",
        ],
        summary_rows(results, skips),
    )
    print()
    print(
        f"Targets (PASS: median ratio >= {TARGET_RATIO:.0f}x over the size class's sites; "
        "the floor's verdict after it):"
    )
    lines = target_lines(results, skips)
    for line in lines:
        print(f"  {line.text}")
    print(verdict(lines))
    if not args.no_static:
        _print_static(cases, planners, args.repeats)
    print(f"\ntotal {time.perf_counter() - t_start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Our A* against peer pathfinders on the same random grids, in one run.

Run ``python -m gridpilot.benchmarks.peers`` (``--help`` for sizes and instance counts). For
every size it builds seeded random grids (density 0.25), picks a start and a goal
far apart in the largest 4-connected component (with no corner cutting,
4-connectivity decides reachability), and solves every problem with each solver:

* ``gridpilot``: our A* planner (``plugins.builtin.astar``), the whole ``plan()``
  call, grid padding included.
* ``tcod``: ``tcod.path.CustomGraph`` + ``Pathfinder`` with an octile heuristic.
  tcod expresses the corner rule exactly: each diagonal edge gets a ``condition``
  array that is non-zero only where both side cells are free. tcod's costs are
  integers, so straight and diagonal moves cost 13860 and 19601 (19601 / 13860 is a
  convergent of sqrt(2), off by 1.3e-9 relative: over a path of n diagonals the
  error stays near n * 2e-9, far below the smallest gap between two different
  path costs, about 1 / (3 n)); the cost we compare is the exact cost of the path
  tcod returns. Timed from graph construction to the path (what a caller pays per
  query, as our ``plan()`` includes padding the grid); the search alone, on a
  prebuilt graph, is printed as ``tcod-search``.
* ``csgraph``: ``scipy.sparse.csgraph.dijkstra`` from the start on the explicit
  graph (build time excluded). scipy has no single-target stop, so it settles the
  whole component: it is the oracle here, not a like-for-like rival.
* ``python``: a plain-Python ``heapq`` A* with the same heuristic and tie rule.

Times are CPU time (``process_time_ns``), the median over the instances after one
uncounted warm-up per solver. Every solver's cost must equal ours to 1e-9, or the
script says which disagreed and exits 1.
"""

from __future__ import annotations

import argparse
import heapq
import math
import statistics
import sys
import time
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gridpilot.benchmarks.generators import Instance
from gridpilot.benchmarks.oracle import move_graph
from gridpilot.plugins.builtin.astar import AStarPlanner
from gridpilot.plugins.contract import Budget, Problem, Status
from gridpilot.plugins.grid import SQRT2, Cell, Grid, Heuristic
from gridpilot.plugins.harness import path_cost

__all__ = ["main", "make_instance", "solvers"]

STRAIGHT, DIAGONAL = 13860, 19601  # 19601 / 13860 ~ sqrt(2), a continued-fraction convergent
SIZES = (100, 250, 500, 1000)


def make_instance(size: int, density: float, seed: int) -> Instance:
    """A seeded random grid with start and goal near opposite corners of its largest
    4-connected component."""
    from scipy import ndimage

    rng = np.random.default_rng(seed)
    blocked = rng.random((size, size)) < density
    labels, _ = ndimage.label(~blocked)  # default structure: 4-connected
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    ys, xs = np.nonzero(labels == int(np.argmax(sizes)))
    start = int(np.argmin(xs + ys))
    goal = int(np.argmax(xs + ys))
    return Instance(
        generator="peers",
        params={"size": size, "density": density},
        seed=seed,
        grid=Grid(blocked),
        start=(int(xs[start]), int(ys[start])),
        goal=(int(xs[goal]), int(ys[goal])),
        features={},
        optimal_cost=None,
        group=f"peers:{size}",
    )


# --- the solvers: each returns (cost, expansions or -1) and is timed as a whole ---

Solver = Callable[[Problem], tuple[float, int]]


def _ours() -> Solver:
    planner = AStarPlanner()
    params = planner.Params()
    budget = Budget()

    def solve(problem: Problem) -> tuple[float, int]:
        result = planner.plan(problem, params, budget)
        if result.status is not Status.FOUND:
            return math.nan, result.expansions
        return path_cost(problem, result.path), result.expansions

    return solve


def _tcod_graph(free: NDArray[np.bool_]) -> Any:
    import tcod.path

    h, w = free.shape
    cost = free.astype(np.int8)
    graph = tcod.path.CustomGraph((h, w))  # order "C": indices are (y, x)
    for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        graph.add_edge((dy, dx), STRAIGHT, cost=cost)
    padded = np.zeros((h + 2, w + 2), dtype=np.bool_)
    padded[1:-1, 1:-1] = free
    for dy, dx in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        # The edge (y, x) -> (y + dy, x + dx) exists only where (y, x + dx) and
        # (y + dy, x) are free: exactly the no-corner-cutting rule.
        side_x = padded[1 : h + 1, 1 + dx : w + 1 + dx]
        side_y = padded[1 + dy : h + 1 + dy, 1 : w + 1]
        condition = (side_x & side_y).astype(np.int8)
        graph.add_edge((dy, dx), DIAGONAL, cost=cost, condition=condition)
    graph.set_heuristic(cardinal=STRAIGHT, diagonal=DIAGONAL)
    return graph


def _tcod_search(graph: Any, problem: Problem) -> NDArray[np.intc]:
    import tcod.path

    pf = tcod.path.Pathfinder(graph)
    pf.add_root((problem.start[1], problem.start[0]))
    path: NDArray[np.intc] = pf.path_to((problem.goal[1], problem.goal[0]))
    return path


def _tcod_cost(problem: Problem, path_yx: NDArray[np.intc]) -> float:
    if len(path_yx) == 0 or tuple(path_yx[-1][::-1]) != problem.goal:
        return math.nan
    return path_cost(problem, np.ascontiguousarray(path_yx[:, ::-1]).astype(np.int64))


def _tcod() -> Solver:
    def solve(problem: Problem) -> tuple[float, int]:
        graph = _tcod_graph(~problem.grid.blocked)
        return _tcod_cost(problem, _tcod_search(graph, problem)), -1

    return solve


def _python_astar(problem: Problem) -> tuple[float, int]:
    blocked = problem.grid.blocked.tolist()
    w, h = problem.grid.width, problem.grid.height
    (sx, sy), (gx, gy) = problem.start, problem.goal
    k = SQRT2 - 1.0

    def octile(x: int, y: int) -> float:
        dx, dy = abs(x - gx), abs(y - gy)
        return dx + k * dy if dx > dy else dy + k * dx

    g: dict[Cell, float] = {(sx, sy): 0.0}
    closed: set[Cell] = set()
    h0 = octile(sx, sy)
    open_list: list[tuple[float, float, int, int]] = [(h0, h0, sx, sy)]
    moves = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]
    expansions = 0
    while open_list:
        _, _, x, y = heapq.heappop(open_list)
        if (x, y) in closed:
            continue  # a stale entry: lazy deletion instead of decrease-key
        if (x, y) == (gx, gy):
            return g[(x, y)], expansions
        closed.add((x, y))
        expansions += 1
        gp = g[(x, y)]
        for dx, dy in moves:
            nx, ny = x + dx, y + dy
            if not (0 <= nx < w and 0 <= ny < h) or blocked[ny][nx]:
                continue
            if dx and dy and (blocked[y][nx] or blocked[ny][x]):
                continue
            gq = gp + (SQRT2 if dx and dy else 1.0)
            if gq < g.get((nx, ny), math.inf):
                g[(nx, ny)] = gq
                hq = octile(nx, ny)
                heapq.heappush(open_list, (gq + hq, hq, nx, ny))
    return math.nan, expansions


def solvers() -> dict[str, Solver]:
    """Name to solver; each solves a problem from scratch and returns (cost, expansions)."""
    return {"gridpilot": _ours(), "tcod": _tcod(), "python": _python_astar}


def _cpu_ms(fn: Callable[[], Any]) -> tuple[Any, float]:
    t0 = time.process_time_ns()
    out = fn()
    return out, (time.process_time_ns() - t0) / 1e6


def main(argv: list[str] | None = None) -> int:
    """Run the comparison and print the table; returns 1 if any solver disagrees."""
    parser = argparse.ArgumentParser(
        prog="python -m gridpilot.benchmarks.peers", description=__doc__
    )
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--instances", type=int, default=5, help="grids per size")
    parser.add_argument("--density", type=float, default=0.25)
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument(
        "--python-max-size", type=int, default=1000, help="skip plain Python above this size"
    )
    args = parser.parse_args(argv)

    from scipy.sparse.csgraph import dijkstra

    solve = solvers()
    names = ["gridpilot", "tcod", "tcod-search", "csgraph", "python"]
    # One uncounted warm-up per solver (JIT, imports, caches).
    warm = make_instance(32, args.density, args.seed)
    for name in ("gridpilot", "tcod", "python"):
        solve[name](warm.problem(Heuristic.OCTILE))
    dijkstra(move_graph(warm.grid.blocked), indices=0, min_only=True)

    header = f"{'size':>5} {'n':>2} {'solver':<12} {'median CPU ms':>14} {'x ours':>8}"
    header += f" {'expansions':>11} {'ns/exp':>8}"
    print(f"density {args.density}, seed {args.seed}; one run, median over instances")
    print(header)
    print("-" * len(header))
    failures = []
    for size in args.sizes:
        times: dict[str, list[float]] = {n: [] for n in names}
        expansions: list[int] = []
        for i in range(args.instances):
            inst = make_instance(size, args.density, args.seed + 1000 * size + i)
            p = inst.problem(Heuristic.OCTILE)
            (ours, exp), ms = _cpu_ms(partial(solve["gridpilot"], p))
            times["gridpilot"].append(ms)
            expansions.append(exp)
            costs = {"gridpilot": ours}
            (costs["tcod"], _), times["tcod"] = _record(times["tcod"], solve["tcod"], p)
            graph = _tcod_graph(~p.grid.blocked)
            path, ms = _cpu_ms(partial(_tcod_search, graph, p))
            times["tcod-search"].append(ms)
            costs["tcod-search"] = _tcod_cost(p, path)
            matrix = move_graph(p.grid.blocked)  # graph build time excluded
            w = p.grid.width
            src, dst = p.start[1] * w + p.start[0], p.goal[1] * w + p.goal[0]
            dist, ms = _cpu_ms(partial(dijkstra, matrix, indices=src, min_only=True))
            times["csgraph"].append(ms)
            costs["csgraph"] = float(np.asarray(dist)[dst])
            if size <= args.python_max_size:
                (costs["python"], _), times["python"] = _record(
                    times["python"], solve["python"], p
                )
            for name, cost in costs.items():
                if not (abs(cost - ours) <= 1e-9 * max(1.0, ours)):
                    failures.append(
                        f"size {size} seed {inst.seed}: {name} {cost!r} vs ours {ours!r}"
                    )
        ours_ms = statistics.median(times["gridpilot"])
        med_exp = statistics.median(expansions)
        for name in names:
            if not times[name]:
                continue
            med = statistics.median(times[name])
            row = f"{size:>5} {len(times[name]):>2} {name:<12} {med:>14.3f} {med / ours_ms:>8.2f}"
            if name == "gridpilot":
                row += f" {med_exp:>11.0f} {ours_ms * 1e6 / max(med_exp, 1):>8.0f}"
            print(row)
        sys.stdout.flush()
    if failures:
        print("\nDISAGREEMENTS:")
        for f in failures:
            print("  " + f)
        return 1
    print("\nall solvers agree on every cost (to 1e-9)")
    print("csgraph: scipy.sparse.csgraph.dijkstra(min_only=True) without a target cut-off "
          "(scipy has none), graph build excluded")  # fmt: skip
    return 0


def _record(
    times: list[float], fn: Solver, problem: Problem
) -> tuple[tuple[float, int], list[float]]:
    out, ms = _cpu_ms(partial(fn, problem))
    times.append(ms)
    return out, times


if __name__ == "__main__":
    sys.exit(main())

"""Quick measurement of the real-time planners (a script, not a test).

Random grids as in the paper's setting: ``size x size``, obstacle density 0.25,
start and goal in one component at Euclidean distance ``distance`` (within 2
cells), ten instances per setting, seeded. Prints, per planner and setting, the
median solving time (harness: median of repeats after a warm-up call), the median
of trajectory cost / optimum (optimum from the reference Dijkstra), the median
number of lookahead iterations and the worst single-iteration planning time.

With ``--movingai N`` it adds N scenarios per map (spread over the buckets, the
``.scen`` length as optimum) on a few MovingAI maps.

Run: ``python scripts/measure_realtime.py [--instances 10] [--repeats 5] [--movingai N]``.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from scipy import ndimage

from gridpilot.plugins.builtin.astar import AStarPlanner
from gridpilot.plugins.builtin.dijkstra import DijkstraPlanner
from gridpilot.plugins.builtin.lrtastar import LRTAStarPlanner
from gridpilot.plugins.builtin.rtaastar import RTAAStarPlanner
from gridpilot.plugins.contract import Budget, Planner, Problem, Status
from gridpilot.plugins.formats import read_movingai_map, read_scenarios, spread_over_buckets
from gridpilot.plugins.grid import Grid, Heuristic
from gridpilot.plugins.harness import measure, validate_path

SETTINGS = ((100, 70.0), (250, 140.0))
MOVINGAI_MAPS = ("arena", "den520d", "Berlin_0_256", "random512-10-0", "8room_000")


def random_problems(
    size: int, distance: float, count: int, *, density: float = 0.25, seed: int = 0
) -> Iterator[Problem]:
    """``count`` solvable problems with start-goal distance ``distance`` +- 2."""
    rng = np.random.default_rng(seed)
    made = 0
    while made < count:
        blocked = rng.random((size, size)) < density
        labels, _ = ndimage.label(~blocked, structure=np.ones((3, 3)))
        free = np.argwhere(~blocked)
        for _ in range(200):
            sy, sx = free[rng.integers(len(free))]
            ys, xs = free[:, 0], free[:, 1]
            d = np.hypot(xs - sx, ys - sy)
            ok = (np.abs(d - distance) <= 2.0) & (labels[ys, xs] == labels[sy, sx])
            if not ok.any():
                continue
            gy, gx = free[rng.choice(np.flatnonzero(ok))]
            problem = Problem(
                Grid(blocked),
                (int(sx), int(sy)),
                (int(gx), int(gy)),
                heuristic=Heuristic.EUCLIDEAN,
            )
            # 8-connected labels ignore the corner rule: confirm with a real search.
            if (
                DijkstraPlanner().plan(problem, DijkstraPlanner.Params(), Budget()).status
                is Status.FOUND
            ):
                made += 1
                yield problem
                break


def row(
    label: str,
    planner: Planner,
    params: object,
    cases: list[tuple[Problem, float]],
    repeats: int,
) -> str:
    """One table row: ``planner`` over ``cases`` (problem, optimal cost)."""
    times, ratios, iters, exps, iter_ms = [], [], [], [], []
    for problem, opt in cases:
        m = measure(
            planner, problem, params, repeats=repeats, memory=False, optimal_cost=opt
        ).metrics
        assert m.status is Status.FOUND, (planner.name, m.status)
        times.append(m.solving_time_ms)
        ratios.append(m.path_cost / opt)
        iters.append(m.lookahead_iterations)
        exps.append(m.expansions)
        iter_ms.append(float(m.extras.get("max_iteration_ms", math.nan)))
    return (
        f"{planner.name:<9} {label:<22} {statistics.median(times):>10.3f} "
        f"{statistics.median(ratios):>9.3f} {max(ratios):>9.3f} "
        f"{statistics.median(iters):>6.0f} {statistics.median(exps):>10.0f} "
        f"{statistics.median(iter_ms):>11.3f} {max(iter_ms):>11.3f}"
    )


def movingai_cases(root: Path, per_map: int) -> Iterator[tuple[str, list[tuple[Problem, float]]]]:
    """``per_map`` scenarios spread over the buckets of a few maps under ``root``."""
    for stem in MOVINGAI_MAPS:
        found = sorted(root.rglob(f"{stem}.map"))
        if not found:
            continue
        grid = read_movingai_map(found[0])
        scenarios = [
            s
            for s in read_scenarios(found[0].with_name(found[0].name + ".scen"), grid)
            if grid.is_free(s.start) and grid.is_free(s.goal)
        ]
        chosen = spread_over_buckets(scenarios, per_map)
        yield stem, [(Problem(grid, s.start, s.goal), s.optimal_length) for s in chosen]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instances", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--lookahead", type=int, default=250)
    parser.add_argument(
        "--movingai",
        type=int,
        default=0,
        metavar="N",
        help="also N scenarios per map on a few MovingAI maps (GRIDPILOT_MOVINGAI_DIR)",
    )
    args = parser.parse_args()
    planners: list[tuple[Planner, object]] = [
        (AStarPlanner(), AStarPlanner.Params()),
        (LRTAStarPlanner(), LRTAStarPlanner.Params(lookahead=args.lookahead)),
        (RTAAStarPlanner(), RTAAStarPlanner.Params(lookahead=args.lookahead)),
    ]
    header = (
        f"{'planner':<9} {'instances':<22} {'median ms':>10} {'cost/opt':>9} "
        f"{'worst c/o':>9} {'iters':>6} {'expansions':>10} {'iter ms med':>11} "
        f"{'iter ms max':>11}"
    )
    print(header)
    print("-" * len(header))
    for size, distance in SETTINGS:
        problems = list(random_problems(size, distance, args.instances, seed=size))
        cases = []
        for p in problems:
            ref = DijkstraPlanner().plan(p, DijkstraPlanner.Params(), Budget())
            cases.append((p, validate_path(p, ref)))
        label = f"{size}x{size} d={distance:.0f}"
        for planner, params in planners:
            print(row(label, planner, params, cases, args.repeats), flush=True)
    if args.movingai:
        root = Path(os.environ.get("GRIDPILOT_MOVINGAI_DIR", "../shared/data/movingai"))
        for stem, cases in movingai_cases(root, args.movingai):
            for planner, params in planners:
                print(row(stem, planner, params, cases, args.repeats), flush=True)
    print(
        "\nmedian ms: median over instances of the harness's median solving time; "
        "cost/opt: trajectory cost / optimum\n(median and worst); iters, expansions: "
        "medians; iter ms: the slowest lookahead iteration of a run\n(median and max "
        "over instances; A* has none). The machine is shared: iter ms max shows "
        "preemption."
    )


if __name__ == "__main__":
    main()

"""Quick measurement of the real-time planners (a script, not a test).

Random grids as in the paper's setting: ``size x size``, obstacle density 0.25,
start and goal in one component at Euclidean distance ``distance`` (within 2
cells), ten instances per setting, seeded. Prints, per planner and setting, the
median solving time (harness: median of repeats after a warm-up call), the median
of trajectory cost / optimum (optimum from the reference Dijkstra), the median
number of lookahead iterations and the worst single-iteration planning time.

Run: ``python scripts/measure_realtime.py [--instances 10] [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
from collections.abc import Iterator

import numpy as np
from scipy import ndimage

from plugins.builtin.astar import AStarPlanner
from plugins.builtin.dijkstra import DijkstraPlanner
from plugins.builtin.lrtastar import LRTAStarPlanner
from plugins.builtin.rtaastar import RTAAStarPlanner
from plugins.contract import Budget, Planner, Problem, Status
from plugins.grid import Grid, Heuristic
from plugins.harness import measure, validate_path

SETTINGS = ((100, 70.0), (250, 140.0))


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instances", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--lookahead", type=int, default=250)
    args = parser.parse_args()
    planners: list[tuple[Planner, object]] = [
        (AStarPlanner(), AStarPlanner.Params()),
        (LRTAStarPlanner(), LRTAStarPlanner.Params(lookahead=args.lookahead)),
        (RTAAStarPlanner(), RTAAStarPlanner.Params(lookahead=args.lookahead)),
    ]
    header = (
        f"{'planner':<9} {'grid':>8} {'dist':>5} {'median ms':>10} {'cost/opt':>9} "
        f"{'worst c/o':>9} {'iters':>6} {'expansions':>10} {'iter ms med':>11} "
        f"{'iter ms max':>11}"
    )
    print(header)
    print("-" * len(header))
    for size, distance in SETTINGS:
        problems = list(random_problems(size, distance, args.instances, seed=size))
        optimum = []
        for p in problems:
            ref = DijkstraPlanner().plan(p, DijkstraPlanner.Params(), Budget())
            optimum.append(validate_path(p, ref))
        for planner, params in planners:
            times, ratios, iters, exps, iter_ms = [], [], [], [], []
            for problem, opt in zip(problems, optimum, strict=True):
                m = measure(planner, problem, params, repeats=args.repeats, memory=False,
                            optimal_cost=opt).metrics  # fmt: skip
                assert m.status is Status.FOUND, (planner.name, m.status)
                times.append(m.solving_time_ms)
                ratios.append(m.path_cost / opt)
                iters.append(m.lookahead_iterations)
                exps.append(m.expansions)
                iter_ms.append(float(m.extras.get("max_iteration_ms", math.nan)))
            print(
                f"{planner.name:<9} {size:>4}x{size:<3} {distance:>5.0f} "
                f"{statistics.median(times):>10.3f} {statistics.median(ratios):>9.3f} "
                f"{max(ratios):>9.3f} {statistics.median(iters):>6.0f} "
                f"{statistics.median(exps):>10.0f} {statistics.median(iter_ms):>11.3f} "
                f"{max(iter_ms):>11.3f}"
            )
    print(
        "\nmedian ms: median over instances of the harness's median solving time; "
        "cost/opt: trajectory cost / Dijkstra optimum;\n"
        "iter ms: the slowest lookahead iteration of a run (median and max over instances; "
        "A* has none)."
    )


if __name__ == "__main__":
    main()

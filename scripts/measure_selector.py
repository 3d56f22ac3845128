"""What the selector costs next to the planner it picks (a script, not a test).

Random grids of ``N x N`` at density 0.25 (seeded), start and goal in opposite
corners (made free). For each size: the median ``compute_ms`` of the base features,
of the features with the start-component flood (``components=True``), of a full
calibrated-tree decision (features included), and the median A* solving time on the
same problem through the harness, with each selector cost as a fraction of A*.

Run: ``python scripts/measure_selector.py [--sizes 100,300,1000] [--repeats 15]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from gridpilot.plugins.builtin.astar import AStarPlanner
from gridpilot.plugins.contract import Budget, Problem
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.harness import measure
from gridpilot.selector import CalibratedSelector, CalibrationModel, Priority, compute_features
from gridpilot.selector.rules import Leaf, Split, TreeRule


def _problem(n: int, seed: int) -> Problem:
    blocked = np.random.default_rng(seed).random((n, n)) < 0.25
    blocked[0, 0] = blocked[n - 1, n - 1] = False
    return Problem(Grid.from_array(blocked), (0, 0), (n - 1, n - 1))


def _tree() -> CalibratedSelector:
    # A depth-2 tree over two base features, the size of a typical fitted one.
    root = Split(
        "segment_wall_runs",
        7.5,
        Split(
            "sg_distance_octile", 24.5, Leaf("jps", ("astar",), 9, 1.0), Leaf("jps", (), 9, 1.0)
        ),
        Leaf("rtaastar", ("astar",), 9, 1.0),
    )
    model = CalibrationModel(
        method="tree",
        rules={Priority.SOLVING_TIME: TreeRule(root)},
        planner_versions={},
        feature_names=("segment_wall_runs", "sg_distance_octile"),
    )
    return CalibratedSelector(model)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", default="100,300,1000")
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    selector = _tree()
    planner = AStarPlanner()
    compute_features(_problem(8, 0), components=True)  # JIT load outside the timings
    print(f"{'N':>6}  {'base ms':>9}  {'+flood ms':>9}  {'decide ms':>9}  {'A* ms':>9}  "
          f"{'base/A*':>8}  {'flood/A*':>8}")  # fmt: skip
    for n in sizes:
        problem = _problem(n, n)
        base = [compute_features(problem).compute_ms for _ in range(args.repeats)]
        flood = [
            compute_features(problem, components=True).compute_ms for _ in range(args.repeats)
        ]
        decide = []
        for _ in range(args.repeats):
            t0 = time.perf_counter_ns()
            selector.select(problem, Priority.SOLVING_TIME)
            decide.append((time.perf_counter_ns() - t0) / 1e6)
        astar = measure(
            planner, problem, planner.Params(), Budget(), repeats=5, memory=False
        ).metrics.solving_time_ms
        b, f, d = (statistics.median(x) for x in (base, flood, decide))
        print(f"{n:>6}  {b:>9.4f}  {f:>9.3f}  {d:>9.4f}  {astar:>9.3f}  "
              f"{b / astar:>8.4f}  {f / astar:>8.3f}")  # fmt: skip


if __name__ == "__main__":
    main()

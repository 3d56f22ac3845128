"""Why the default selector never picks a real-time planner for ``solving_time`` on a
sparse map (a script that prints a table, not a test).

On random512-10-0 (10 % scattered obstacles) RTAA* is about twice as fast as JPS and
its trajectory is within 1.06x of the optimum, and a selector fitted with the
real-time planners (their runs counted only within 1.1x of the best path) learns
"RTAA* when the density is at most 0.103". Density says nothing of dead ends: this
builds a 512 x 512 map of 3 % scattered obstacles plus one U-shaped wall between
start and goal (density about 0.03, under that threshold) and times JPS and the
real-time planners on it against Dijkstra's optimum.

Run: ``python scripts/measure_realtime_trap.py``.
"""

from __future__ import annotations

import numpy as np

from gridpilot.plugins.contract import Budget, Problem
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.harness import measure
from gridpilot.plugins.registry import load_registry

SIDE = 512


def trap() -> Problem:
    """The sparse map with a U-shaped wall open away from the goal, the start inside."""
    blocked = np.random.default_rng(0).random((SIDE, SIDE)) < 0.03
    blocked[100:401, 350] = True  # the U's bottom, across the way to the goal
    blocked[100, 150:351] = True  # its arms
    blocked[400, 150:351] = True
    start, goal = (300, 250), (480, 250)
    blocked[start[1], start[0]] = blocked[goal[1], goal[0]] = False
    return Problem(Grid(blocked), start, goal)


def main() -> None:
    planners = {info.name: info.planner for info in load_registry()}
    problem = trap()
    budget = Budget(time_limit_ms=10_000)
    optimum = measure(planners["dijkstra"], problem, None, budget, memory=False)
    print(f"density {problem.grid.density:.4f}, optimum {optimum.metrics.path_cost:.1f}")
    print(f"{'planner':10} {'ms':>9} {'cost / optimum':>15}")
    for name in ("jps", "astar", "rtaastar", "lrtastar"):
        if name not in planners:
            continue
        m = measure(planners[name], problem, None, budget, repeats=3, memory=False,
                    optimal_cost=optimum.metrics.path_cost).metrics  # fmt: skip
        ratio = float("nan") if m.suboptimality is None else m.suboptimality
        print(f"{name:10} {m.solving_time_ms:9.3f} {ratio:15.2f}")


if __name__ == "__main__":
    main()

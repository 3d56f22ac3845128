"""Does the default selector's ``solving_time`` pick stay near the fastest planner?
(a script that prints a table, not a test).

For each MovingAI sample map (``--movingai DIR``): ``--scenarios`` scenarios spread
over the buckets; every installed planner is timed on each through the harness
(warm-up, ``--repeats`` timed calls, each limited to ``--limit-ms``; a run that hits
the limit counts as the limit). Per map: the median time of what the selector
picked on each scenario, against the median of the planner fastest on that map,
and the worst cost of that planner's paths over the optimum (the ``.scen`` lengths;
a real-time planner's path is its trajectory). The issue's target is a ratio of at
most 1.5.

Run: ``python scripts/check_default_selector.py --movingai DIR [--selector paper]``.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from gridpilot.plugins.contract import Budget, Family, Problem, Status
from gridpilot.plugins.formats import read_movingai_map, read_scenarios, spread_over_buckets
from gridpilot.plugins.harness import measure
from gridpilot.plugins.registry import load_registry
from gridpilot.selector import Priority
from gridpilot.selector.planning import selector_named


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--movingai", type=Path, required=True)
    parser.add_argument("--scenarios", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--limit-ms", type=float, default=2000.0)
    parser.add_argument("--selector", default="default", choices=("default", "paper"))
    args = parser.parse_args()
    registry = load_registry()
    selector = selector_named(args.selector)
    budget = Budget(time_limit_ms=args.limit_ms)
    print(f"selector {selector.name}, priority solving_time, {args.scenarios} scenarios a map")
    head = (f"{'map':18} {'picked':22} {'pick ms':>8} {'fastest':10} {'its ms':>8} "
            f"{'ratio':>6} {'its worst cost/opt':>18}")  # fmt: skip
    print(head + "\n" + "-" * len(head))
    ratios = []
    real_time = [i.name for i in registry if i.planner.family is Family.REAL_TIME]
    worst: dict[str, list[str]] = {name: [] for name in real_time}
    for path in sorted(args.movingai.rglob("*.map")):
        scen = path.with_name(path.name + ".scen")
        if not scen.exists():
            continue
        grid = read_movingai_map(path)
        rows = [s for s in read_scenarios(scen, grid) if grid.is_free(s.start)]
        times: dict[str, list[float]] = {info.name: [] for info in registry}
        costs: dict[str, list[float]] = {info.name: [] for info in registry}
        picked: list[tuple[str, float]] = []
        for sc in spread_over_buckets(rows, args.scenarios):
            problem = Problem(grid, sc.start, sc.goal)
            run: dict[str, float] = {}
            for info in registry:
                m = measure(
                    info.planner,
                    problem,
                    None,
                    budget,
                    repeats=args.repeats,
                    memory=False,
                    optimal_cost=sc.optimal_length,
                )
                exhausted = m.metrics.status is Status.BUDGET_EXHAUSTED
                run[info.name] = args.limit_ms if exhausted else m.metrics.solving_time_ms
                times[info.name].append(run[info.name])
                sub = m.metrics.suboptimality
                costs[info.name].append(float("inf") if sub is None else sub)
            choice = selector.select(problem, Priority.SOLVING_TIME).planner
            picked.append((choice, run[choice]))
        medians = {name: statistics.median(ts) for name, ts in times.items()}
        fastest = min(medians, key=medians.__getitem__)
        pick_ms = statistics.median(t for _, t in picked)
        names = ",".join(sorted({n for n, _ in picked}))
        ratio = pick_ms / medians[fastest]
        ratios.append(ratio)
        print(f"{path.stem:18} {names:22} {pick_ms:8.3f} {fastest:10} {medians[fastest]:8.3f} "
              f"{ratio:6.2f} {max(costs[fastest]):18.2f}")  # fmt: skip
        for name in real_time:
            worst[name].append(f"{path.stem} {max(costs[name]):.2f}")
    print(f"worst ratio {max(ratios):.2f}, median {statistics.median(ratios):.2f} (target <= 1.5)")
    # Why the default leaves the real-time planners out of solving_time.
    for name, per_map in worst.items():
        print(f"{name}: worst trajectory cost / optimum by map: " + ", ".join(per_map))


if __name__ == "__main__":
    main()

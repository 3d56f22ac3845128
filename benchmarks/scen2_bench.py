"""Version-2 scenario replay, planners side by side: the competition's figures.

``python -m gridpilot.benchmarks.scen2_bench --map FILE.map [--map ...]`` generates
one scenario per map (:func:`~gridpilot.benchmarks.scen2_gen.generate`: the map
pasted first, then doors and obstacle blocks between queries, oracle references),
replays it with every planner named, each after one uncounted warm-up replay, and
prints one row per planner and map: agreement, how many queries reused a kept
session, and the median and worst query and absorb times (ms).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from gridpilot.benchmarks.scen2_gen import generate
from gridpilot.benchmarks.scen2_replay import replay
from gridpilot.plugins.contract import Budget
from gridpilot.plugins.formats import read_movingai_map
from gridpilot.plugins.registry import default_registry

__all__ = ["main"]

_DEFAULT = ("astar", "jps", "dijkstra", "dstar", "dstar_lite", "lpastar")
_COLUMNS = (
    "map", "planner", "run", "agree", "disagree", "reused_state", "told_session",
    "median_query_ms", "max_query_ms", "median_absorb_ms", "max_absorb_ms", "total_query_ms",
)  # fmt: skip


def _cell(value: object) -> str:
    return f"{value:.3f}" if isinstance(value, float) else str(value)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m gridpilot.benchmarks.scen2_bench")
    parser.add_argument("--map", action="append", required=True, metavar="FILE")
    parser.add_argument("--planner", action="append", metavar="NAME")
    parser.add_argument("--runs", type=int, default=8, help="query runs per scenario")
    parser.add_argument("--max-patch", type=int, default=16, help="largest patch side")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    registry = default_registry()
    names = args.planner or list(_DEFAULT)
    rows = []
    for path in args.map:
        base = read_movingai_map(path)
        scenario = generate(args.seed, base=base, runs=args.runs, max_patch=args.max_patch)
        for name in names:
            planner = registry.get(name)
            params = planner.Params()
            replay(scenario, planner, params, Budget())  # warm-up: JIT and caches
            summary = replay(scenario, planner, params, Budget()).summary()
            rows.append({"map": Path(path).stem, "planner": name, **summary})
    widths = {c: max(len(c), *(len(_cell(r[c])) for r in rows)) for c in _COLUMNS}
    print("  ".join(c.ljust(widths[c]) for c in _COLUMNS))
    for r in rows:
        print("  ".join(_cell(r[c]).ljust(widths[c]) for c in _COLUMNS))
    return 1 if any(r["disagree"] for r in rows) else 0


if __name__ == "__main__":
    raise SystemExit(main())

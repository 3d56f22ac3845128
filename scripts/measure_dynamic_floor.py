"""Where the dynamic targets' time goes (a script that prints tables, not a test).

The figures ``docs/dynamic/NOTES.md`` quotes beside the report's own:

1. per target map, from the episode rows of a ``dynamic-unknown`` sweep
   (``--database URL``): the median A*/D* Lite total-time ratio, A*'s time per
   replan, both planners' first move, their later maximum move, and the shares of
   D* Lite's total spent on its first move and on repairs beyond the call floor;
2. the first search on an empty belief (the unknown-terrain start) of
   random512-10-0's case: session opening, search and expansions, against A*;
3. one D* Lite replan with 0, 1, 5 and 20 changes far from its path;
4. a full real-time lookahead (at least 240 expansions) with and without the
   unreachability floods, over the reduced maps' r = 3 episodes.

Run: ``python scripts/measure_dynamic_floor.py --database URL --movingai DIR``.
Times are CPU time of this thread, medians.
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import time
from collections import defaultdict
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.benchmarks.db.episodes import list_episodes
from gridpilot.benchmarks.dynamic.presets import cases
from gridpilot.benchmarks.dynamic.summary import replan_call_floor
from gridpilot.plugins.contract import Budget, CellChange, Problem
from gridpilot.plugins.dynamic import run_episode
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.kernels import realtime as rt
from gridpilot.plugins.kernels import realtime_agent as ra
from gridpilot.plugins.registry import default_registry


def _cpu_us(fn: Callable[[], Any], n: int) -> float:
    fn()
    times = []
    for _ in range(n):
        t0 = time.thread_time_ns()
        fn()
        times.append(time.thread_time_ns() - t0)
    return statistics.median(times) / 1e3


def per_map(url: str, floor_ms: float) -> None:
    with make_session_factory(make_engine(url))() as session:
        rows = list_episodes(session, preset="dynamic-unknown")
    by_case: dict[str, dict[str, Any]] = defaultdict(dict)
    for r in rows:
        s = r["setting"]
        target = (s.get("map") is None and s["size"] == 256 and s["density"] == 0.25) or (
            s.get("map") is not None and s["size"] == 512
        )
        if target:
            by_case[r["case_key"]][r["planner"]] = r
    groups: dict[str, list[tuple[float, ...]]] = defaultdict(list)
    first_share, repair_share = [], []
    for case in by_case.values():
        a, d = case.get("astar"), case.get("dstar_lite")
        if a is None or d is None or d.get("first_move_ms") is None:
            continue
        repair = d["total_planning_ms"] - d["first_move_ms"] - (d["replans"] - 1) * floor_ms
        first_share.append(d["first_move_ms"] / d["total_planning_ms"])
        repair_share.append(repair / d["total_planning_ms"])
        groups[a["group"]].append((
            a["total_planning_ms"] / d["total_planning_ms"], a["total_planning_ms"] / a["replans"],
            d["first_move_ms"], a["first_move_ms"], a["max_later_move_ms"],
            d["max_later_move_ms"],
        ))  # fmt: skip
    print(f"1. target maps (call floor {floor_ms * 1000:.1f} us)")
    print(f"   {'map':16} {'A*/Lite':>8} {'A* ms/replan':>13} {'first Lite/A*':>14}"
          f" {'later max A*/Lite':>18}")  # fmt: skip
    for group, values in sorted(groups.items()):
        m = [statistics.median(col) for col in zip(*values, strict=True)]
        print(f"   {group:16} {m[0]:7.1f}x {m[1]:13.3f} {m[2]:6.2f}/{m[3]:<7.2f}"
              f" {m[4]:8.2f}/{m[5]:<8.2f}")  # fmt: skip
    if first_share:
        print(f"   D* Lite's total: first move {statistics.median(first_share):.0%}, repairs "
              f"beyond the floor {statistics.median(repair_share):.0%} (medians)")  # fmt: skip


def _open_and_search(planner: Any, problem: Problem, params: Any) -> None:
    planner.open_session(problem, params).replan()


def first_search(movingai: Path) -> None:
    registry = default_registry()
    case = next(c for c in cases("dynamic-unknown", movingai=movingai, reduced=True)
                if c.group == "random512-10-0")  # fmt: skip
    empty = Grid(np.zeros_like(case.problem.grid.blocked))
    problem = Problem(empty, case.problem.start, case.problem.goal)
    print("2. first search on the empty belief of random512-10-0")
    for name in ("dstar_lite", "astar"):
        planner = registry.get(name)
        params = planner.parse_params({})
        result = planner.plan(problem, params, Budget())
        if name == "astar":
            search = _cpu_us(partial(planner.plan, problem, params, Budget()), 10)
            print(f"   {name:10} search {search / 1e3:.3f} ms, {result.expansions} expansions")
            continue
        opened = _cpu_us(partial(planner.open_session, problem, params), 10)
        both = _cpu_us(partial(_open_and_search, planner, problem, params), 10)
        print(f"   {name:10} open {opened / 1e3:.3f} ms, search {(both - opened) / 1e3:.3f} ms, "
              f"{result.expansions} expansions")  # fmt: skip


def replan_with_changes() -> None:
    lite = default_registry().get("dstar_lite")
    problem = Problem(Grid(np.zeros((256, 256), dtype=bool)), (10, 10), (200, 100))
    session = lite.open_session(problem, lite.parse_params({}))
    session.replan()
    print("3. one D* Lite replan, 256x256, changes in a far column (us)")
    calls = itertools.count()
    for n in (0, 1, 5, 20):

        def call(n: int = n) -> None:
            i = next(calls)  # alternate blocking and freeing the same far cells
            session.replan([CellChange((250, (i * 20 + j) % 250), i % 2 == 0) for j in range(n)])

        print(f"   {n:2} changes: {_cpu_us(call, 200):.1f}")


def lookahead_cost(movingai: Path) -> None:
    registry = default_registry()
    chosen = [c for c in cases("dynamic-unknown", movingai=movingai, reduced=True)
              if c.setting["radius"] == 3 and c.group != "random128"]  # fmt: skip
    original = ra.RealtimeAgent.lookahead

    def no_flood(self: ra.RealtimeAgent, cell: tuple[int, int]) -> ra.LookaheadStep:
        self._flood[rt.F_VERDICT] = rt._CONNECTED  # the floods never run
        return original(self, cell)

    print("4. full lookaheads (>= 240 expansions), median over episodes (us)")
    for name in ("rtaastar", "lrtastar"):
        planner = registry.get(name)
        for label, method in (("floods", original), ("no floods", no_flood)):
            ra.RealtimeAgent.lookahead = method  # type: ignore[method-assign]
            medians = []
            for case in chosen:
                result = run_episode(planner, case.problem, case.spec, cpu_time=True,
                                     optimum=False)  # fmt: skip
                full = [m.planning_ms for m in result.moves[1:] if m.expansions >= 240]
                if full:
                    medians.append(statistics.median(full) * 1000)
            print(f"   {name:9} {label:9} {statistics.median(medians):.0f}")
        ra.RealtimeAgent.lookahead = original  # type: ignore[method-assign]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--database", required=True, help="a database holding a sweep")
    parser.add_argument("--movingai", type=Path, required=True)
    args = parser.parse_args()
    registry = default_registry()
    inst = cases("dynamic-unknown", movingai=None, reduced=True)[0].problem
    floor = replan_call_floor(registry, inst)["dstar_lite"]
    per_map(args.database, floor)
    first_search(args.movingai)
    replan_with_changes()
    lookahead_cost(args.movingai)


if __name__ == "__main__":
    main()

"""Planner benchmark: every installed planner, side by side, on the paper's settings
and on MovingAI game maps.

Run ``python -m gridpilot.benchmarks.planners`` (``--help`` for options). Planners come from
:func:`gridpilot.plugins.registry.load_registry`, so any planner installed as a plugin is
included. Every figure is measured by :func:`gridpilot.plugins.harness.measure` (one uncounted
warm-up call, ``--repeats`` timed calls, memory in a call of its own) and printed as
medians over the instances of a setting, with each planner's time as a ratio to A*'s
on the same instances. Speed figures on a shared machine are noisy: compare the
ratios, measured side by side in one run, rather than the absolute times.

Settings (the paper's, as this benchmark reads them):

* random N x N grids, density 0.25 (each cell blocked independently), start and goal
  free and connected, Euclidean start-goal distance within ``SG_TOLERANCE`` of the
  target: 100 x 100 at about 70 and 250 x 250 at about 140, ten seeded instances
  each, Euclidean heuristic (as in the paper);
* MovingAI game maps (``GRIDPILOT_MOVINGAI_DIR``): a handful of the longest
  scenarios of each, octile heuristic, the scenario file's optimal length as the
  optimum.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gridpilot.benchmarks.generators import Instance
from gridpilot.plugins.contract import Budget, Planner, Problem, Status
from gridpilot.plugins.formats import read_movingai_map, read_scenarios
from gridpilot.plugins.grid import Grid, Heuristic
from gridpilot.plugins.harness import measure, validate_path
from gridpilot.plugins.kernels.flood import reachable
from gridpilot.plugins.registry import load_registry

__all__ = ["Row", "main", "movingai_instances", "random_instances", "run_setting"]

#: The planners the paper evaluated (the 1 ms target at 100 x 100 applies to them).
PAPER_PLANNERS = ("dstar", "dstar_lite", "lpastar", "lrtastar", "rtaastar", "arastar")
#: Game maps of the MovingAI sample (the JPS target applies to them).
GAME_MAPS = ("dao/den520d.map", "bg512/AR0011SR.map", "sc1/Aftershock.map", "da2/ht_chantry.map")
SG_TOLERANCE = 1.0  #: cells: |distance - target| allowed for random instances
BUDGET_MS = 10_000.0  #: per call; a planner that hangs shows up as budget_exhausted


@dataclass(slots=True)
class Row:
    """One planner's figures over one setting's instances."""

    planner: str
    family: str
    times: list[float] = field(default_factory=list)
    memory: list[float] = field(default_factory=list)
    expansions: list[int] = field(default_factory=list)
    ratios: list[float] = field(default_factory=list)  #: path_cost / optimum
    vs_astar: list[float] = field(default_factory=list)  #: time / A*'s time
    statuses: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    @property
    def found(self) -> int:
        return sum(s == Status.FOUND for s in self.statuses)


def _median(values: Sequence[float]) -> float:
    return statistics.median(values) if values else math.nan


def _reference_cost(problem: Problem) -> float:
    """Optimum by the registry's Dijkstra, re-checked by the harness."""
    planner = load_registry().get("dijkstra")
    result = planner.plan(problem, planner.Params(), Budget())
    return validate_path(problem, result, planner="dijkstra")


def random_instances(
    size: int, density: float, sg_distance: float, count: int, seed: int
) -> list[Instance]:
    """``count`` seeded random grids with a connected start-goal pair at ``sg_distance``."""
    rng = np.random.default_rng(seed)
    out: list[Instance] = []
    while len(out) < count:
        blocked = rng.random((size, size)) < density
        grid = Grid(blocked)
        for _ in range(200):
            sx, sy = (int(v) for v in rng.integers(0, size, 2))
            angle = rng.uniform(0.0, 2.0 * math.pi)
            gx = round(sx + sg_distance * math.cos(angle))
            gy = round(sy + sg_distance * math.sin(angle))
            if not (grid.is_free((sx, sy)) and grid.is_free((gx, gy))):
                continue
            if abs(math.hypot(gx - sx, gy - sy) - sg_distance) > SG_TOLERANCE:
                continue
            problem = Problem(grid, (sx, sy), (gx, gy), heuristic=Heuristic.EUCLIDEAN)
            if not reachable(problem):
                continue
            out.append(
                Instance(
                    generator="planners-random",
                    params={"size": size, "density": density, "sg_distance": sg_distance},
                    seed=seed,
                    grid=grid,
                    start=(sx, sy),
                    goal=(gx, gy),
                    features={"index": len(out)},
                    optimal_cost=_reference_cost(problem),
                    group=f"{size}x{size}#{len(out)}",
                )
            )
            break
    return out


def movingai_instances(root: Path, maps: Sequence[str], per_map: int) -> list[Instance]:
    """The ``per_map`` longest usable scenarios of each map (octile heuristic)."""
    out: list[Instance] = []
    for name in maps:
        path = root / name
        if not path.exists():
            continue
        grid = read_movingai_map(path)
        rows = [
            s
            for s in read_scenarios(path.with_name(path.name + ".scen"), grid)
            if grid.is_free(s.start) and grid.is_free(s.goal)
        ]
        # Spread over the top tenth by length: long, but not all the same pair.
        rows.sort(key=lambda s: s.optimal_length)
        top = rows[-max(per_map, len(rows) // 10) :]
        step = len(top) / per_map
        for i in range(min(per_map, len(top))):
            s = top[int(i * step)]
            out.append(
                Instance(
                    generator="movingai",
                    params={"map": name, "scenario_line": s.line},
                    seed=None,
                    grid=grid,
                    start=s.start,
                    goal=s.goal,
                    features={},
                    optimal_cost=s.optimal_length,
                    group=f"{path.stem}:{s.line}",
                )
            )
    return out


def run_setting(
    instances: Sequence[Instance],
    planners: Sequence[Planner],
    repeats: int,
    heuristic: Heuristic = Heuristic.EUCLIDEAN,
) -> list[Row]:
    """Measure every planner on every instance, side by side per instance."""
    rows = {p.name: Row(p.name, str(p.family)) for p in planners}
    budget = Budget(time_limit_ms=BUDGET_MS)
    for inst in instances:
        astar_ms = None
        times: dict[str, float] = {}
        for planner in planners:
            row = rows[planner.name]
            try:
                m = measure(
                    planner,
                    inst.problem(heuristic),
                    budget=budget,
                    repeats=repeats,
                    optimal_cost=inst.optimal_cost,
                ).metrics
            except Exception as exc:  # a broken plugin must not stop the benchmark
                row.errors.append(f"{inst.group}: {type(exc).__name__}: {exc}")
                continue
            row.statuses.append(str(m.status))
            row.times.append(m.solving_time_ms)
            times[planner.name] = m.solving_time_ms
            if m.memory_kb is not None:
                row.memory.append(m.memory_kb)
            row.expansions.append(m.expansions)
            if m.suboptimality is not None:
                row.ratios.append(m.suboptimality)
            if planner.name == "astar":
                astar_ms = m.solving_time_ms
        if astar_ms:
            for name, ms in times.items():
                rows[name].vs_astar.append(ms / astar_ms)
    return list(rows.values())


def format_table(title: str, rows: Sequence[Row], n: int) -> str:
    """A plain-text table of medians (and the worst path-cost ratio)."""
    head = (
        f"{'planner':<12} {'family':<19} {'found':>6} {'time_ms':>9} {'memory_kb':>10} "
        f"{'expansions':>10} {'cost/opt':>9} {'max c/o':>8} {'time/A*':>8}"
    )
    lines = [title, head, "-" * len(head)]
    for r in sorted(rows, key=lambda r: _median(r.times) if r.times else math.inf):
        lines.append(
            f"{r.planner:<12} {r.family:<19} {f'{r.found}/{n}':>6} {_median(r.times):>9.3f} "
            f"{_median(r.memory):>10.1f} {_median(r.expansions):>10.0f} "
            f"{_median(r.ratios):>9.4f} {max(r.ratios, default=math.nan):>8.4f} "
            f"{_median(r.vs_astar):>8.2f}"
        )
        lines.extend(f"    error: {e}" for e in r.errors[:3])
    return "\n".join(lines)


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def check_targets(results: dict[str, list[Row]], game_setting: str | None) -> list[str]:
    """The issue's targets, one line each (planners not installed are named as such)."""
    lines = []
    small = {r.planner: r for r in results.get("random-100", [])}
    for name in PAPER_PLANNERS:
        r = small.get(name)
        if r is None or not r.times:
            lines.append(f"  [ -- ] {name}: <= 1 ms median at 100x100: not installed")
            continue
        ms = _median(r.times)
        lines.append(f"  [{_verdict(ms <= 1.0)}] {name}: <= 1 ms median at 100x100: {ms:.3f} ms")
    for name in ("dstar_lite", "lpastar"):
        for setting, rows in results.items():
            r = next((x for x in rows if x.planner == name), None)
            if r is None or not r.vs_astar:
                lines.append(f"  [ -- ] {name}: <= 2x A* ({setting}): not installed")
                continue
            ratio = _median(r.vs_astar)
            verdict = _verdict(ratio <= 2.0)
            lines.append(f"  [{verdict}] {name}: <= 2x A* ({setting}): {ratio:.2f}x A*'s time")
    if game_setting is not None:
        r = next((x for x in results[game_setting] if x.planner == "jps"), None)
        if r is None or not r.vs_astar:
            lines.append("  [ -- ] jps: >= 5x faster than A* on game maps: not installed")
        else:
            speedup = 1.0 / _median(r.vs_astar)
            lines.append(
                f"  [{_verdict(speedup >= 5.0)}] jps: >= 5x faster than A* on MovingAI game "
                f"maps: {speedup:.1f}x (median of per-scenario ratios)"
            )
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark and print its tables and target checks."""
    parser = argparse.ArgumentParser(
        prog="python -m gridpilot.benchmarks.planners", description=__doc__
    )
    parser.add_argument("--instances", type=int, default=10, help="random grids per setting")
    parser.add_argument("--repeats", type=int, default=5, help="timed calls per problem")
    parser.add_argument("--per-map", type=int, default=5, help="long scenarios per MovingAI map")
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--planners", nargs="*", help="only these planners (default: all)")
    parser.add_argument("--skip-movingai", action="store_true")
    args = parser.parse_args(argv)

    registry = load_registry()
    for broken in registry.broken:
        print(f"broken plugin {broken.name!r} skipped: {broken.error.splitlines()[0]}")
    names = args.planners or registry.names()
    planners = [registry.get(n) for n in names]
    print(f"planners: {', '.join(p.name for p in planners)}")

    settings: dict[str, tuple[str, list[Instance]]] = {
        "random-100": (
            "random 100x100, density 0.25, start-goal distance ~70, Euclidean heuristic (paper)",
            random_instances(100, 0.25, 70.0, args.instances, args.seed),
        ),
        "random-250": (
            "random 250x250, density 0.25, start-goal distance ~140, Euclidean heuristic (paper)",
            random_instances(250, 0.25, 140.0, args.instances, args.seed + 1),
        ),
    }
    game_setting = None
    root = Path(os.environ.get("GRIDPILOT_MOVINGAI_DIR", "../shared/data/movingai"))
    if not args.skip_movingai:
        games = movingai_instances(root, GAME_MAPS, args.per_map)
        if games:
            maps = sorted({i.group.split(":")[0] for i in games})
            game_setting = "movingai-games"
            settings[game_setting] = (
                f"MovingAI game maps ({', '.join(maps)}), {args.per_map} long scenarios each, "
                "octile heuristic, optimum from the .scen files",
                games,
            )
        else:
            print(f"MovingAI maps not found in {root}: set GRIDPILOT_MOVINGAI_DIR")

    results: dict[str, list[Row]] = {}
    for key, (title, instances) in settings.items():
        # The paper's random settings use its Euclidean heuristic; the game maps octile.
        heuristic = Heuristic.OCTILE if key == game_setting else Heuristic.EUCLIDEAN
        rows = run_setting(instances, planners, args.repeats, heuristic)
        results[key] = rows
        print()
        print(
            format_table(
                f"== {title}; {len(instances)} instances, medians over instances",
                rows,
                len(instances),
            ),
            flush=True,
        )
    print("\nTargets:")
    for line in check_targets(results, game_setting):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())

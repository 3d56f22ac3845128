"""Run a dynamic preset: every planner on every case, one episode each, into the
``episodes`` table (or any row sink). Resumable: rows already stored are skipped,
and each row is committed as it is made, so a killed sweep loses at most one.

Planning is timed in CPU time of the planning thread (``run_episode(cpu_time=True)``):
the machine is shared, and preemption would otherwise put scheduler pauses into the
per-move figures.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable
from typing import Any

from gridpilot.benchmarks.dynamic.presets import EpisodeCase
from gridpilot.plugins.dynamic import run_episode
from gridpilot.plugins.registry import Registry

__all__ = ["episode_row", "run_sweep"]


def episode_row(
    preset: str, case: EpisodeCase, planner: str, registry: Registry
) -> dict[str, Any]:
    """Run one episode and shape its row."""
    t0 = time.perf_counter()
    result = run_episode(registry.get(planner), case.problem, case.spec, cpu_time=True)
    m = result.metrics
    later = [mv.planning_ms for mv in result.moves[1:]]
    return {
        "preset": preset,
        "case_key": case.key,
        "group": case.group,
        "setting": case.setting,
        "planner": planner,
        "status": str(result.status),
        "moves": m.moves,
        "traversed_cost": m.traversed_cost,
        "optimal_cost": m.optimal_cost,
        "cost_ratio": m.cost_ratio,
        "total_planning_ms": m.total_planning_ms,
        "max_move_planning_ms": m.max_move_planning_ms,
        "max_later_move_ms": max(later, default=0.0),
        "first_move_ms": result.moves[0].planning_ms if result.moves else 0.0,
        "p95_move_planning_ms": m.p95_move_planning_ms,
        "replans": m.replans,
        "expansions": m.expansions,
        "wall_time_s": time.perf_counter() - t0,
    }


def run_sweep(
    preset: str,
    cases: Iterable[EpisodeCase],
    planners: Iterable[str],
    registry: Registry,
    *,
    sink: Callable[[dict[str, Any]], None],
    done: set[tuple[str, str]] = frozenset(),  # type: ignore[assignment]
    progress: bool = True,
) -> int:
    """Run what is not ``done`` yet, handing each row to ``sink``; returns rows made."""
    todo = [(c, p) for c in cases for p in planners if (c.key, p) not in done]
    for i, (case, planner) in enumerate(todo, 1):
        sink(episode_row(preset, case, planner, registry))
        if progress:
            print(f"\r{preset}: {i}/{len(todo)} episodes", end="", file=sys.stderr, flush=True)
    if progress and todo:
        print(file=sys.stderr)
    return len(todo)

"""Replanning benchmark for the incremental planners: ``python -m benchmarks.replan``.

For every installed planner whose class implements ``open_session`` (found through
the registry, so third-party and later built-in incremental planners are picked
up), on seeded random 256x256 and 512x512 grids and, when the data is there, a
512x512 MovingAI map:

1. open a session and plan (the initial search);
2. apply a local change, blocking a few cells on and beside the current path at a
   stated fraction of its length (for planners whose start may move, also a
   "move+sense" step: the start advances along the path and the cells just ahead
   of it are blocked, the use D* Lite was made for);
3. replan in the session, and plan from scratch on the changed grid.

It prints, per planner and change, the from-scratch and replan expansions and
CPU times (median over repeats, each repeat in a fresh session) and their ratios; then
static solving times of the incremental planners against A* on the same problems,
wall time and CPU time (the CPU figure is steadier on a shared machine).
Every replanned path is checked against the from-scratch cost, so the table never
shows a fast wrong answer.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plugins.contract import Budget, CellChange, Planner, PlanResult, Problem, Status
from plugins.formats import read_movingai_map, read_scenarios
from plugins.grid import Cell, Grid
from plugins.harness import validate_path
from plugins.kernels.flood import reachable
from plugins.registry import load_registry

__all__ = ["Instance", "incremental_planners", "instances", "local_change", "main"]

NO_LIMITS = Budget()


@dataclass(frozen=True, slots=True)
class Instance:
    """A named static problem to plan, change and replan."""

    label: str
    problem: Problem


def incremental_planners() -> list[Planner]:
    """Installed planners whose class overrides :meth:`Planner.open_session`."""
    registry = load_registry()
    return [
        info.planner
        for info in registry
        if type(info.planner).open_session is not Planner.open_session
    ]


def _random_instance(size: int, density: float, seed: int) -> Instance:
    rng = np.random.default_rng(seed)
    while True:
        blocked = rng.random((size, size)) < density
        # start and goal near opposite corners, so the path crosses the whole grid
        margin = size // 16
        start = (int(rng.integers(margin)), int(rng.integers(margin)))
        goal = (size - 1 - int(rng.integers(margin)), size - 1 - int(rng.integers(margin)))
        blocked[start[1], start[0]] = blocked[goal[1], goal[0]] = False
        problem = Problem(Grid(blocked), start, goal)
        if reachable(problem):
            return Instance(f"random {size}x{size} d={density}", problem)


def _movingai_instance() -> Instance | None:
    root = Path(os.environ.get("GRIDPILOT_MOVINGAI_DIR", "../shared/data/movingai"))
    for name in ("random/random512-10-0.map", "sc1/Aftershock.map", "rooms/8room_000.map"):
        path = root / name
        if path.exists() and path.with_name(path.name + ".scen").exists():
            grid = read_movingai_map(path)
            scen = read_scenarios(path.with_name(path.name + ".scen"), grid)
            usable = [s for s in scen if grid.is_free(s.start) and grid.is_free(s.goal)]
            longest = max(usable, key=lambda s: s.optimal_length)
            return Instance(f"MovingAI {path.stem}", Problem(grid, longest.start, longest.goal))
    return None


def instances(seed: int = 1) -> list[Instance]:
    """The benchmark's problems: random 256 and 512 grids, and a MovingAI map if present."""
    out = [_random_instance(256, 0.25, seed), _random_instance(512, 0.25, seed + 1)]
    mai = _movingai_instance()
    if mai is not None:
        out.append(mai)
    return out


def local_change(
    problem: Problem, path: np.ndarray, index: int, count: int = 3
) -> list[CellChange]:
    """Block ``path[index]`` and the free cells beside it, ``count`` cells at most.

    The cells beside it are taken across the direction of travel, so the change is a
    short wall on the path that forces a local detour. Start and goal are never used.
    """
    grid = problem.grid
    index = min(max(index, 1), len(path) - 2)
    x, y = (int(v) for v in path[index])
    dx, dy = (int(v) for v in path[index + 1] - path[index - 1])
    across = (-int(np.sign(dy)), int(np.sign(dx)))  # perpendicular to travel
    cells: list[Cell] = [(x, y)]
    for k in range(1, count):
        step = (k + 1) // 2 * (1 if k % 2 else -1)
        cells.append((x + step * across[0], y + step * across[1]))
    return [
        CellChange(c, True)
        for c in cells
        if grid.is_free(c) and c not in (problem.start, problem.goal)
    ]


@dataclass(frozen=True, slots=True)
class ReplanRow:
    planner: str
    label: str
    change: str
    scratch_expansions: int
    scratch_ms: float
    replan_expansions: int
    replan_ms: float


def _ms(t0: int) -> float:
    return (time.perf_counter_ns() - t0) / 1e6


def _cpu_ms(t0: int) -> float:
    return (time.process_time_ns() - t0) / 1e6


def _check_same_cost(problem: Problem, replanned: PlanResult, scratch: PlanResult) -> None:
    a = validate_path(problem, replanned)
    b = validate_path(problem, scratch)
    if replanned.status is not scratch.status or not (
        (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=1e-9)
    ):
        raise AssertionError(
            f"replan gave {replanned.status} {a}, from scratch {scratch.status} {b}"
        )


def _replan_case(planner: Planner, inst: Instance, change: str, repeats: int) -> ReplanRow:
    """One change scenario, ``repeats`` times in fresh sessions; medians."""
    fraction = {"near start": 0.1, "mid path": 0.5, "near goal": 0.9, "move+sense": 0.3}[change]
    replan_exp, replan_ms, scratch_exp, scratch_ms = [], [], [], []
    params = planner.Params()
    for _ in range(repeats):
        session = planner.open_session(inst.problem, params)
        first = session.replan()
        if first.status is not Status.FOUND:
            raise AssertionError(f"{planner.name}: no initial path on {inst.label}")
        path = first.path
        start: Cell | None = None
        at = int(fraction * (len(path) - 1))
        if change == "move+sense":
            start = (int(path[at][0]), int(path[at][1]))
            changes = local_change(inst.problem, path, at + 5)
        else:
            changes = local_change(inst.problem, path, at)
        t0 = time.process_time_ns()
        replanned = session.replan(changes, start=start)
        replan_ms.append(_cpu_ms(t0))
        replan_exp.append(replanned.expansions)
        changed = session.problem
        t0 = time.process_time_ns()
        scratch = planner.plan(changed, params, NO_LIMITS)
        scratch_ms.append(_cpu_ms(t0))
        scratch_exp.append(scratch.expansions)
        _check_same_cost(changed, replanned, scratch)
    return ReplanRow(
        planner.name,
        inst.label,
        change,
        int(statistics.median(scratch_exp)),
        statistics.median(scratch_ms),
        int(statistics.median(replan_exp)),
        statistics.median(replan_ms),
    )


def _moves_start(planner: Planner, inst: Instance) -> bool:
    # Ask the session itself: a planner that cannot move its start raises a typed error.
    from plugins.errors import InputError

    session = planner.open_session(inst.problem, planner.Params())
    result = session.replan()
    if result.status is not Status.FOUND or len(result.path) < 2:
        return False
    try:
        session.replan(start=(int(result.path[1][0]), int(result.path[1][1])))
    except (InputError, NotImplementedError):
        return False
    return True


def _static_times(
    planners: Sequence[Planner], problem: Problem, repeats: int
) -> list[tuple[float, float, int]]:
    """Median wall and CPU ms and expansions of ``plan()`` for each planner.

    The planners take turns within every repeat, so a busy machine slows them alike.
    """
    for p in planners:
        p.plan(problem, p.Params(), NO_LIMITS)  # warm-up: compilation and caches stay out
    wall: list[list[float]] = [[] for _ in planners]
    cpu: list[list[float]] = [[] for _ in planners]
    expansions = [0] * len(planners)
    for _ in range(repeats):
        for i, p in enumerate(planners):
            c0 = time.process_time_ns()
            t0 = time.perf_counter_ns()
            result = p.plan(problem, p.Params(), NO_LIMITS)
            wall[i].append(_ms(t0))
            cpu[i].append((time.process_time_ns() - c0) / 1e6)
            expansions[i] = result.expansions
    return [
        (statistics.median(w), statistics.median(c), e)
        for w, c, e in zip(wall, cpu, expansions, strict=True)
    ]


def _print_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(headers)]
    line = "  ".join(h.ljust(w) for h, w in zip(headers, widths, strict=True))
    print(line)
    print("-" * len(line))
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.replan", description=__doc__)
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats (median)")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)

    planners = incremental_planners()
    if not planners:
        print("no installed planner implements open_session")
        return 1
    insts = instances(args.seed)
    for p in planners:  # compile every kernel outside the timed runs
        warm = Instance("warm-up", Problem(Grid.empty(8, 8), (0, 0), (7, 7)))
        _replan_case(p, warm, "mid path", 1)

    rows = []
    for inst in insts:
        for p in planners:
            changes = ["near start", "mid path", "near goal"]
            if _moves_start(p, inst):
                changes.append("move+sense")
            for change in changes:
                r = _replan_case(p, inst, change, args.repeats)
                rows.append(
                    [
                        r.label,
                        r.planner,
                        r.change,
                        str(r.scratch_expansions),
                        f"{r.scratch_ms:.2f}",
                        str(r.replan_expansions),
                        f"{r.replan_ms:.3f}",
                        f"{r.scratch_expansions / max(r.replan_expansions, 1):.1f}x",
                        f"{r.scratch_ms / max(r.replan_ms, 1e-6):.1f}x",
                    ]
                )
    print(
        "Replanning after a local change (3 cells blocked across the path at 10/50/90 % "
        "of its length; move+sense: start moved 30 % along, cells 5 steps ahead blocked). "
        "Scratch = plan() on the changed grid. Medians, CPU time."
    )
    _print_table(
        [
            "grid",
            "planner",
            "change at",
            "scratch exp",
            "scratch cpu ms",
            "replan exp",
            "replan cpu ms",
            "exp ratio",
            "time ratio",
        ],
        rows,
    )

    print()
    print("Static solving time against A* on the same problems (medians)")
    astar = load_registry().get("astar")
    static_rows = []
    for inst in insts:
        (a_ms, a_cpu, a_exp), *timed = _static_times(
            [astar, *planners], inst.problem, args.repeats
        )
        for p, (ms, cpu, exp) in zip(planners, timed, strict=True):
            static_rows.append(
                [
                    inst.label,
                    p.name,
                    f"{ms:.2f}",
                    f"{cpu:.2f}",
                    str(exp),
                    f"{a_ms:.2f}",
                    f"{a_cpu:.2f}",
                    str(a_exp),
                    f"{ms / a_ms:.2f}",
                    f"{cpu / a_cpu:.2f}",
                ]
            )
    _print_table(
        [
            "grid",
            "planner",
            "wall ms",
            "cpu ms",
            "expansions",
            "astar wall",
            "astar cpu",
            "astar exp",
            "wall / astar",
            "cpu / astar",
        ],
        static_rows,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""``python -m gridpilot.benchmarks.replan``: run the sites, print the tables and the targets."""

from __future__ import annotations

import argparse
import os
import statistics
import textwrap
import time
from collections.abc import Sequence
from pathlib import Path

from gridpilot.benchmarks.replan.cases import (
    ACROSS,
    BESIDE,
    DEFAULT_MAPS,
    EXTRA_MAPS,
    MID,
    MOVE_SENSE,
    NEAR_ROOT,
    NEAR_TARGET,
    SENSE_AHEAD,
    GridCase,
    SiteSpec,
    grid_cases,
    incremental_planners,
    sample_sites,
)
from gridpilot.benchmarks.replan.floor import DistanceMaps
from gridpilot.benchmarks.replan.sites import (
    NO_LIMITS,
    SiteResult,
    Skip,
    cpu_ms,
    moves_start,
    run_site,
)
from gridpilot.benchmarks.replan.summary import TARGET_RATIO, summary_rows, target_lines, verdict
from gridpilot.plugins.contract import Planner, Problem
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.registry import load_registry

__all__ = [
    "main",
]


def _print_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(headers)]
    line = "  ".join(h.ljust(w) for h, w in zip(headers, widths, strict=True))
    print(line)
    print("-" * len(line))
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())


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
            wall[i].append((time.perf_counter_ns() - t0) / 1e6)
            cpu[i].append(cpu_ms(c0))
            expansions[i] = result.expansions
    return [
        (statistics.median(w), statistics.median(c), e)
        for w, c, e in zip(wall, cpu, expansions, strict=True)
    ]


def _print_static(cases: Sequence[GridCase], planners: Sequence[Planner], repeats: int) -> None:
    print()
    print(
        "Static solving time against A* on the same problems (each grid's first problem; medians)"
    )
    astar = load_registry().get("astar")
    rows = []
    for case in cases:
        problem = case.problems[0]
        (a_ms, a_cpu, a_exp), *timed = _static_times([astar, *planners], problem, repeats)
        for p, (ms, cpu, exp) in zip(planners, timed, strict=True):
            rows.append(
                [
                    case.label,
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
        rows,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark; print the replanning table, the targets and the static table."""
    parser = argparse.ArgumentParser(
        prog="python -m gridpilot.benchmarks.replan",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--problems", type=int, default=3, help="start/goal pairs per grid")
    parser.add_argument(
        "--sites", type=int, default=3, help="change sites per problem and placement"
    )
    parser.add_argument(
        "--maps",
        choices=("default", "all", "none"),
        default="default",
        help=f"MovingAI maps: {len(DEFAULT_MAPS)} by default, all adds {', '.join(EXTRA_MAPS)}",
    )
    parser.add_argument("--planners", nargs="*", help="only these incremental planners")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats (static table)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--no-static", action="store_true", help="skip the static table")
    args = parser.parse_args(argv)

    t_start = time.perf_counter()
    planners = [p for p in incremental_planners() if not args.planners or p.name in args.planners]
    if not planners:
        print("no installed planner implements open_session")
        return 1
    astar = load_registry().get("astar")
    root = Path(os.environ.get("GRIDPILOT_MOVINGAI_DIR", "../shared/data/movingai"))
    maps = {"default": DEFAULT_MAPS, "all": DEFAULT_MAPS + EXTRA_MAPS, "none": ()}[args.maps]
    if maps and not root.is_dir():
        print(f"MovingAI maps not found in {root}: set GRIDPILOT_MOVINGAI_DIR (random grids only)")
    cases = grid_cases(args.problems, args.seed, maps, root if root.is_dir() else None)

    # The planner's root: a session that can move its start searches from the goal.
    warm = Problem(Grid.empty(16, 16), (0, 0), (15, 15))
    root_is_goal = {p.name: moves_start(p) for p in planners}
    for p in planners:  # compile every kernel outside the measured runs
        for kind in (ACROSS, BESIDE):
            case = GridCase("warm-up", 16, (warm,))
            run_site(
                p, case, SiteSpec(0, MID, 0.5, 1), kind,
                root_is_goal=root_is_goal[p.name], oracle=DistanceMaps(warm.grid), astar=astar,
            )  # fmt: skip

    results: list[SiteResult] = []
    skips: list[Skip] = []
    for case in cases:
        oracle = DistanceMaps(case.problems[0].grid)
        for p in planners:
            placements = [NEAR_TARGET, MID, NEAR_ROOT]
            if root_is_goal[p.name]:
                placements.append(MOVE_SENSE)
            sites = sample_sites(args.seed, case.label, len(case.problems), args.sites, placements)
            for site in sites:
                for kind in (ACROSS, BESIDE):
                    r = run_site(
                        p, case, site, kind,
                        root_is_goal=root_is_goal[p.name], oracle=oracle, astar=astar,
                    )  # fmt: skip
                    if isinstance(r, Skip):
                        skips.append(r)
                    else:
                        results.append(r)
        print(f"  {case.label}: done ({time.perf_counter() - t_start:.0f} s)", flush=True)

    print()
    legend = (
        f"Replanning after a local change: {args.problems} problems per grid (long ones), "
        f"{args.sites} seeded sites per problem and placement, seed {args.seed}. across = "
        "the path cell and its 2 perpendicular neighbours blocked (detour forced); beside = "
        "up to 3 free cells next to the path blocked, the path stays legal (optimum "
        f"unchanged). move+sense: robot moved 10-80 % along, change {SENSE_AHEAD} steps "
        "ahead. Root = goal for D*/D* Lite, start for LPA*. Expansion counts are medians "
        "over the sites: scratch = the same planner on the changed grid, A* = A* there (for "
        "reference), replan = the session's replan; ratio = scratch / replan expansions "
        "(median, 10th percentile, "
        f"share >= {TARGET_RATIO:.0f}x); relevant = cells the floor says must be expanded "
        "(band = those of them first reached now, their distance unchanged); "
        "cap = scratch / relevant (median, share of sites where it allows "
        f"{TARGET_RATIO:.0f}x); >=floor = share of sites whose replan expanded at least "
        "the relevant count; 2-pass = relevant + the raised ones LPA*/D* Lite must expand "
        "again (median), >=2-pass = share of sites at or above it; time = scratch / "
        "replan CPU time. sites: measured+skipped (no free cell fits the change, or it "
        "cuts the goal off: no path, no floor)."
    )
    print(textwrap.fill(legend, width=99))
    _print_table(
        [
            "grid",
            "planner",
            "placement",
            "kind",
            "sites",
            "scratch",
            "A*",
            "replan",
            "ratio",
            "p10",
            f">={TARGET_RATIO:.0f}x",
            "relevant",
            "band",
            "cap",
            "cap>=10",
            ">=floor",
            "2-pass",
            ">=2-pass",
            "time",
        ],
        summary_rows(results, skips),
    )
    print()
    print(
        f"Targets (PASS: median ratio >= {TARGET_RATIO:.0f}x over the size class's sites; "
        "the floor's verdict after it):"
    )
    lines = target_lines(results, skips)
    for line in lines:
        print(f"  {line.text}")
    print(verdict(lines))
    if not args.no_static:
        _print_static(cases, planners, args.repeats)
    print(f"\ntotal {time.perf_counter() - t_start:.0f} s")
    return 0

"""The dynamic report: figures, a Table-1-style table, the targets and the checked
claims, written as ``README.md`` and PNG figures into ``docs/dynamic/``.

Figures: total planning time, maximum move time and traversed cost over the optimum
against sensor radius, obstacle density (unknown terrain) and change rate (changing
terrain), one line per planner, medians over the episodes of each point.
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from gridpilot.benchmarks.dynamic.summary import (
    adstar_first_solution,
    claims,
    clock_noise,
    replan_call_floor,
    setting_table,
    table_cells,
    targets,
)
from gridpilot.benchmarks.generators import GenerationFailure, random_instance
from gridpilot.plugins.contract import Problem
from gridpilot.plugins.formats import read_movingai_map, read_scenarios
from gridpilot.plugins.registry import default_registry

__all__ = ["measure_extras", "write_report"]

METRICS = (
    ("total_planning_ms", "total planning time (CPU ms)", True),
    ("max_move_planning_ms", "max move planning time (CPU ms)", True),
    ("cost_ratio", "traversed cost / optimum", False),
)


def measure_extras(movingai: Path | None) -> dict[str, Any]:
    """AD*'s first solution on the 512² maps, the replan-call floor, the clock's noise."""
    registry = default_registry()
    problems, names = [], []
    for path in sorted(movingai.rglob("*.map")) if movingai else []:
        scen = path.with_name(path.name + ".scen")
        grid = read_movingai_map(path)
        if not scen.exists() or grid.width != 512:
            continue
        row = max(read_scenarios(scen, grid), key=lambda s: s.optimal_length)
        problems.append(Problem(grid, row.start, row.goal))
        names.append(path.stem)
    inst = random_instance(256, 0.25, 180, 0)
    if isinstance(inst, GenerationFailure):
        raise RuntimeError(f"cannot make the floor's instance: {inst}")
    floor = replan_call_floor(registry, Problem(inst.grid, inst.start, inst.goal))
    noise = clock_noise()
    return {
        "noise": (
            f"a fixed {noise['median_ms']:.3f} ms piece of work timed 3000 times with the "
            f"moves' clock: p99 {noise['p99_ms']:.3f} ms, p99.9 {noise['p999_ms']:.3f} ms, "
            f"max {noise['max_ms']:.3f} ms ({noise['max_over_median']:.1f}x the median)"
        ),
        "adstar": adstar_first_solution(registry, problems, names=names),
        "floor": ", ".join(f"{k} {v * 1000:.1f} µs" for k, v in floor.items()),
        "floor_ms": floor,
    }


def _series(
    rows: Sequence[Mapping[str, Any]], x: str, metric: str
) -> dict[str, list[tuple[Any, float]]]:
    points: dict[tuple[str, Any], list[float]] = defaultdict(list)
    for r in rows:
        value = r[metric]
        if value is None or r["status"] != "reached":
            continue
        points[(r["planner"], r["setting"][x])].append(float(value))
    lines: dict[str, list[tuple[Any, float]]] = defaultdict(list)
    for (planner, xv), vals in sorted(points.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        lines[planner].append((xv, statistics.median(vals)))
    return lines


def _figure(rows: Sequence[Mapping[str, Any]], x: str, xlabel: str, out: Path, name: str) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for ax, (metric, label, log) in zip(axes, METRICS, strict=True):
        for planner, pts in sorted(_series(rows, x, metric).items()):
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=planner)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(label)
        if log:
            ax.set_yscale("log")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out / name, dpi=90)
    plt.close(fig)
    return name


def _md_table(table: list[dict[str, Any]], by: Sequence[str]) -> list[str]:
    head = [
        "planner",
        *by,
        "reached",
        "median total ms",
        "median max move ms",
        "worst max move ms",
        "median max later move ms",
        "median cost/opt",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines.extend("| " + " | ".join(table_cells(t, by)) + " |" for t in table)
    return lines


def _table1(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Each planner on each map (unknown terrain, r = 3): total ms / max move ms / cost."""
    chosen = [r for r in rows if r["setting"]["kind"] == "unknown" and r["setting"]["radius"] == 3]
    groups = sorted({r["group"] for r in chosen})
    planners = sorted({r["planner"] for r in chosen})
    cell: dict[tuple[str, str], list[Mapping[str, Any]]] = defaultdict(list)
    for r in chosen:
        cell[(r["group"], r["planner"])].append(r)
    lines = ["| map | " + " | ".join(planners) + " |", "|---|" + "---|" * len(planners)]
    for g in groups:
        values = {}
        for p in planners:
            members = cell[(g, p)]
            values[p] = (
                statistics.median(m["total_planning_ms"] for m in members) if members else None
            )
        best = min((v, p) for p, v in values.items() if v is not None)[1]
        out = []
        for p in planners:
            members = cell[(g, p)]
            if not members:
                out.append("-")
                continue
            mx = statistics.median(m["max_move_planning_ms"] for m in members)
            ratios = [m["cost_ratio"] for m in members if m["cost_ratio"] is not None]
            text = f"{values[p]:.1f} / {mx:.2f} / " + (
                f"{statistics.median(ratios):.2f}" if ratios else "-"
            )
            out.append(f"**{text}**" if p == best else text)
        lines.append(f"| {g} | " + " | ".join(out) + " |")
    return lines


def write_report(rows: Sequence[Mapping[str, Any]], out: Path, *, movingai: Path | None) -> None:
    """Write ``README.md`` and the figures into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    unknown = [r for r in rows if r["setting"]["kind"] == "unknown"]
    changes = [r for r in rows if r["setting"]["kind"] == "changes"]
    randoms = [r for r in unknown if r["setting"].get("map") is None]
    figs = []
    if unknown:
        figs.append(_figure(unknown, "radius", "sensor radius", out, "radius.png"))
    if randoms:
        figs.append(
            _figure(randoms, "density", "obstacle density (random grids)", out, "density.png")
        )
    if changes:
        figs.append(_figure(changes, "k", "cells toggled every 5 moves", out, "changes.png"))
    extras = measure_extras(movingai)
    found = [*targets(unknown, extras["floor_ms"]), extras["adstar"]]
    text = (out / "NOTES.md").read_text() if (out / "NOTES.md").exists() else ""
    lines = [
        "# Dynamic terrain: navigation episodes",
        "",
        "Generated by `python -m gridpilot.benchmarks.dynamic report` from the episode rows",
        "in the database (`run --preset dynamic-unknown` and `run --preset dynamic-changes`;",
        "what was run is under *What was run* below). Planning is timed in CPU time of the",
        "planning thread, so that other processes' turns on the cores stay out of it.",
        "",
    ]
    lines += ["## Targets", ""]
    for t in found:
        lines.append(f"- **{'met' if t['met'] else 'NOT met'}**: {t['target']}. {t['measured']}.")
    lines.append(f"- Floor: one replan call with nothing to repair costs {extras['floor']} (CPU).")
    lines.append(f"- Clock noise: {extras['noise']}.")
    lines += ["", "## Checked claims", ""]
    for c in claims(rows):
        verdict = "holds" if c["holds"] else "does NOT hold"
        lines.append(f"- **{verdict}**: {c['claim']}. {c['measured']}.")
    lines += ["", "## Figures", "", *[f"![{f}]({f})" for f in figs]]
    lines += [
        "",
        "## Table 1 style: unknown terrain, sensor radius 3",
        "",
        "Each cell: median total planning ms / median max move ms / median cost over optimum;",
        "bold: the smallest total planning time on that map.",
        "",
        *_table1(rows),
    ]
    if unknown:
        lines += ["", "## Unknown terrain by sensor radius", ""]
        lines += _md_table(setting_table(unknown, ["radius"]), ["radius"])
    if changes:
        lines += ["", "## Changing terrain by change rate", ""]
        lines += _md_table(setting_table(changes, ["k"]), ["k"])
    lines += ["", text]
    (out / "README.md").write_text("\n".join(lines) + "\n", encoding="utf-8")

"""Per-setting leaderboards: for each map or setting of a sweep, the planners ranked
by one metric (mean over solved runs, lower is better), the selector's pick marked.

Planners with no solved run at a setting rank last, with their failure count. The
pick is the selector's decision from the setting's mean features, as in Table 1.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any

from gridpilot.benchmarks.report.aggregate import METRICS, Aggregates
from gridpilot.selector.paper import FeatureSelector, PaperSelector, Priority
from gridpilot.selector.rows import METRIC_OF

__all__ = ["LEADERBOARD_METRICS", "leaderboard", "leaderboard_markdown"]

#: Metric -> the priority whose pick is marked.
LEADERBOARD_METRICS = {metric: priority for priority, metric in METRIC_OF.items()}


def leaderboard(
    agg: Aggregates, metric: str, selector: FeatureSelector | None = None
) -> list[dict[str, Any]]:
    """One row per setting and planner: ``setting, rank, planner, <metric>, runs, pick``.

    Raises
    ------
    ValueError
        ``metric`` is not one of :data:`LEADERBOARD_METRICS`.
    """
    if metric not in LEADERBOARD_METRICS:
        raise ValueError(
            f"unknown metric {metric!r}; choose from {', '.join(LEADERBOARD_METRICS)}"
        )
    selector = selector or PaperSelector()
    priority = Priority(LEADERBOARD_METRICS[metric])
    rows: list[dict[str, Any]] = []
    for x in agg.xs:
        pick = selector.decide(agg.selector_features(x), priority).planner
        series = {p: agg.data.get(metric, {}).get(p, {}).get(x) for p in agg.planners}
        solved = sorted((s.mean, p) for p, s in series.items() if s is not None)
        unsolved = [p for p, s in series.items() if s is None]
        ranked = [(p, v) for v, p in solved] + [(p, None) for p in unsolved]
        for rank, (p, v) in enumerate(ranked, start=1):
            stat = series[p]
            rows.append(
                {
                    "setting": x,
                    "rank": rank,
                    "planner": p,
                    metric: v,
                    "runs": 0 if stat is None else stat.n,
                    "pick": p == pick,
                }
            )
    return rows


def leaderboard_markdown(agg: Aggregates, metric: str) -> str:
    """The leaderboard of one sweep as a markdown table per setting."""
    label = dict(METRICS)[metric]
    by_setting: dict[Any, list[dict[str, Any]]] = defaultdict(list)
    for row in leaderboard(agg, metric):
        by_setting[row["setting"]].append(row)
    lines = [
        f"Sweep {agg.sweep_id} ({agg.preset}): planners ranked by {label}, lower is "
        "better; ★: the paper rule's pick.",
        "",
        f"| {agg.varied} | rank | planner | {label} | solved runs |",
        "|---|---|---|---|---|",
    ]
    for x, rows in by_setting.items():
        for r in rows:
            value = "unsolved" if r[metric] is None else f"{r[metric]:.3f}"
            star = " ★" if r["pick"] else ""
            lines.append(f"| {x} | {r['rank']} | {r['planner']}{star} | {value} | {r['runs']} |")
    return "\n".join(lines)

"""The paper's Table 1 for aggregated sweeps, drawn by the selector's one renderer.

Each setting of a sweep becomes one block of :func:`gridpilot.selector.report.table1_markdown`:
its planners' means over the setting's instances stand in as one observation each,
so the picks marked are those of the paper's own rule (:class:`PaperSelector`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from gridpilot.benchmarks.report.aggregate import NAMES, Aggregates
from gridpilot.selector.paper import FeatureSelector, PaperSelector
from gridpilot.selector.report import table1_markdown
from gridpilot.selector.rows import Observation

__all__ = ["table_markdown"]

_METRICS = ("path_cost", "memory_kb", "solving_time_ms")


def _observations(agg: Aggregates) -> tuple[list[Observation], dict[str, dict[str, Any]]]:
    observations: list[Observation] = []
    extra: dict[str, dict[str, Any]] = {}
    for x in agg.xs:
        setting = agg.per_setting.get(x, {})
        instance = f"sweep {agg.sweep_id}, {agg.varied} {x}"
        features = agg.selector_features(x)
        extra[instance] = {
            k: int(setting[k]) for k in ("walls", "wall_length") if setting.get(k) is not None
        }
        for p in agg.planners:
            values = {m: agg.mean(m, p, x) for m in _METRICS}
            observations.append(
                Observation(
                    instance_id=instance,
                    group=agg.preset,
                    features=features,
                    planner=p,
                    planner_version="",
                    status="found" if values["path_cost"] is not None else "failed",
                    **values,
                )
            )
    return observations, extra


def table_markdown(aggs: Sequence[Aggregates], selector: FeatureSelector | None = None) -> str:
    """Table 1 over every setting of ``aggs``; ``selector``'s picks marked (default: paper)."""
    observations: list[Observation] = []
    extra: dict[str, dict[str, Any]] = {}
    order: list[str] = []
    for agg in aggs:
        obs, ext = _observations(agg)
        observations += obs
        extra.update(ext)
        order += list(ext)
    text = table1_markdown(observations, selector or PaperSelector(), instances=order, extra=extra)
    failed = [
        f"{NAMES.get(p, p)} {n} (sweep {agg.sweep_id})"
        for agg in aggs
        for p, n in agg.failures.items()
        if n
    ]
    note = (
        "\n\nValues are means over each setting's instances of the per-instance medians "
        "(time) or single values (memory, cost), solved runs only."
    )
    if failed:
        note += " Unsolved runs, left out of the means: " + ", ".join(failed) + "."
    return text + note

"""The paper's Table 1 layout: each planner on each grid, a selector's pick marked.

One block per instance (headed by its group and id), one row per planner, the
columns of the paper's table. In each metric column the planner the selector picks
for that priority is in bold; a pick that is not the best on the instance (the
paper's red cell) carries ``✗`` and the planner that was best. Unsolved runs show
their status instead of numbers.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from gridpilot.selector.paper import FeatureSelector, Priority
from gridpilot.selector.rows import TIE_RTOL, Observation, performance_table

__all__ = ["table1_markdown"]

_HEADER = (
    "Algorithm",
    "Number of walls",
    "Wall length",
    "Obstacle density",
    "Grid size",
    "s/g distance",
    "Path cost",
    "Memory (KB)",
    "Solving time (ms)",
)
_COLUMNS = (Priority.PATH_COST, Priority.MEMORY, Priority.SOLVING_TIME)


def _cell(value: Any, digits: int = 3) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def table1_markdown(
    observations: Iterable[Observation],
    selector: FeatureSelector,
    *,
    instances: Sequence[str] | None = None,
    extra: Mapping[str, Mapping[str, Any]] | None = None,
) -> str:
    """Markdown table (see the module docstring).

    ``instances`` chooses and orders the blocks (default: the first instance of each
    group); ``extra[instance_id]`` may give ``walls`` and ``wall_length`` (features
    the selector does not compute but the paper's table shows).
    """
    observations = list(observations)
    by_instance: dict[str, dict[str, Observation]] = {}
    groups: dict[str, str] = {}
    for o in observations:
        by_instance.setdefault(o.instance_id, {})[o.planner] = o
        groups.setdefault(o.group, o.instance_id)
    chosen = list(instances) if instances is not None else sorted(groups.values())
    best: dict[Priority, dict[str, str]] = {}
    for priority in _COLUMNS:
        table = performance_table(observations, priority)
        vbs = table.best_planner()
        best[priority] = {i: table.planners[vbs[r]] for r, i in enumerate(table.instances)}
    lines = [
        f"Selector: {selector.name}. Bold: its pick for the column's priority; "
        "✗: the pick was not the best on that grid (the best is named).",
        "",
        "| " + " | ".join(_HEADER) + " |",
        "|" + "---|" * len(_HEADER),
    ]
    extra = extra or {}
    for instance in chosen:
        runs = by_instance.get(instance)
        if not runs:
            raise KeyError(f"no observations for instance {instance!r}")
        features = next(iter(runs.values())).features
        info = extra.get(instance, {})
        picks = {p: selector.decide(features, p).planner for p in _COLUMNS}
        size = f"{int(features.get('width', 0))}x{int(features.get('height', 0))}"
        group = next(iter(runs.values())).group
        lines.append(f"| *{group}: {instance}* |" + " |" * (len(_HEADER) - 1))
        for planner in sorted(runs):
            o = runs[planner]
            row = [
                planner,
                _cell(info.get("walls")),
                _cell(info.get("wall_length")),
                _cell(features.get("density")),
                size,
                _cell(features.get("sg_distance_euclidean")),
            ]
            for priority in _COLUMNS:
                value = o.value(priority)
                text = _cell(value) if value is not None else o.status
                if picks[priority] == planner:
                    text = f"**{text}**"
                    winner = best[priority].get(instance)
                    wv = runs[winner].value(priority) if winner in runs else None
                    if (
                        winner is not None
                        and winner != planner
                        and (value is None or wv is None or value > wv * (1 + TIE_RTOL))
                    ):
                        text += f" ✗ (best: {winner})"
                row.append(text)
            lines.append("| " + " | ".join(row) + " |")
        missing = {p: pk for p, pk in picks.items() if pk not in runs}
        for priority, pk in missing.items():
            lines.append(
                f"| {pk} (picked for {priority}, not measured) |" + " |" * (len(_HEADER) - 1)
            )
    return "\n".join(lines)

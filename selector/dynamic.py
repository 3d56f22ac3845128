"""Planner choice for dynamic requests (navigation episodes and sessions).

Priorities: ``reaction_time`` (the longest planning time of one move),
``total_planning_time`` (planning summed over the episode) and ``path_cost`` (here
the *traversed* cost over the omniscient optimum). The paper's rule stays the static
baseline (:mod:`gridpilot.selector.paper`); this one is fitted from the dynamic
sweeps: :func:`fit_dynamic` takes episode rows and, for each priority, picks the
planner with the smallest median of that priority's figure among the planners that
reached the goal in every episode where it was reachable. :data:`DEFAULT_DYNAMIC_RULE`
is that fit on the committed sweep (``docs/dynamic/``).
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from types import MappingProxyType
from typing import Any

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.errors import InputError

__all__ = [
    "DEFAULT_DYNAMIC_RULE",
    "DynamicDecision",
    "DynamicPriority",
    "DynamicRule",
    "dynamic_priority",
    "fit_dynamic",
]


class DynamicPriority(StrEnum):
    """What a navigating caller wants its planner to be best at."""

    REACTION_TIME = "reaction_time"
    TOTAL_PLANNING_TIME = "total_planning_time"
    PATH_COST = "path_cost"  #: traversed cost over the optimum


#: The episode figure each priority minimises.
METRIC = {
    DynamicPriority.REACTION_TIME: "max_move_planning_ms",
    DynamicPriority.TOTAL_PLANNING_TIME: "total_planning_ms",
    DynamicPriority.PATH_COST: "cost_ratio",
}


def dynamic_priority(text: str) -> DynamicPriority:
    """Parse a dynamic priority, with a message that lists the choices."""
    try:
        return DynamicPriority(text)
    except ValueError:
        choices = ", ".join(p.value for p in DynamicPriority)
        raise InputError(
            f"unknown priority {text!r} for a navigation request; choose one of {choices}"
        ) from None


@dataclass(frozen=True, slots=True)
class DynamicDecision:
    """A dynamic pick and its reasons (the ``selection`` object of a navigation reply)."""

    planner: str
    priority: DynamicPriority
    selector: str
    rule: str
    thresholds: Mapping[str, float] = field(default_factory=dict)
    alternatives: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        return {
            "method": "selector",
            "selector": self.selector,
            "priority": str(self.priority),
            "rule": self.rule,
            "features": {},
            "thresholds": dict(self.thresholds),
            "alternatives": list(self.alternatives),
        }


@dataclass(frozen=True, slots=True)
class DynamicRule:
    """Per priority, the planners ranked by their median figure (best first).

    ``medians[priority][planner]`` is the median the ranking read; ``source`` says
    which sweep it was fitted on.
    """

    ranking: Mapping[DynamicPriority, tuple[str, ...]]
    medians: Mapping[DynamicPriority, Mapping[str, float]]
    source: str

    @property
    def name(self) -> str:
        return f"dynamic:{self.source}"

    def select(self, problem: Problem, priority: DynamicPriority | str) -> DynamicDecision:
        """The planner for a navigation on ``problem`` under ``priority``; pure."""
        priority = dynamic_priority(str(priority))
        ranked = self.ranking[priority]
        best = ranked[0]
        figure = self.medians[priority].get(best)
        measured = "" if figure is None else f" ({figure:.4g})"
        return DynamicDecision(
            planner=best,
            priority=priority,
            selector=self.name,
            rule=(
                f"priority {priority} -> {best}: smallest median {METRIC[priority]}"
                f"{measured} over the dynamic sweep {self.source}"
            ),
            thresholds=MappingProxyType(
                {} if figure is None else {f"median_{METRIC[priority]}": figure}
            ),
            alternatives=ranked[1:],
        )


def fit_dynamic(rows: Iterable[Mapping[str, Any]], *, source: str) -> DynamicRule:
    """Fit a :class:`DynamicRule` from episode rows.

    Each row has ``planner``, ``instance`` (one id per map, start, goal and setting),
    ``status`` and the metrics named in :data:`METRIC`. A planner ranks only if it
    reached the goal in every instance some planner reached (so a fast planner that
    gives up cannot win).
    """
    rows = list(rows)
    reached: dict[str, set[Any]] = defaultdict(set)
    for row in rows:
        if row["status"] == "reached":
            reached[str(row["planner"])].add(row["instance"])
    solvable = set().union(*reached.values()) if reached else set()
    complete = {p for p, done in reached.items() if done >= solvable}
    if not complete:
        raise InputError("no planner reached the goal in every solvable episode: nothing to fit")
    ranking: dict[DynamicPriority, tuple[str, ...]] = {}
    medians: dict[DynamicPriority, Mapping[str, float]] = {}
    for priority, metric in METRIC.items():
        values: dict[str, list[float]] = defaultdict(list)
        for row in rows:
            if row["planner"] in complete and row["status"] == "reached":
                values[str(row["planner"])].append(float(row[metric]))
        med = {p: statistics.median(v) for p, v in values.items()}
        ranking[priority] = tuple(sorted(med, key=lambda p: (med[p], p)))
        medians[priority] = MappingProxyType(med)
    return DynamicRule(MappingProxyType(ranking), MappingProxyType(medians), source)


# Fitted by `python -m gridpilot.benchmarks.dynamic fit` on the unknown-terrain rows of
# the full sweep behind docs/dynamic/README.md (its "How to reproduce" re-runs it in
# about four minutes); CPU milliseconds.
DEFAULT_DYNAMIC_RULE = DynamicRule(
    ranking=MappingProxyType(
        {
            DynamicPriority.REACTION_TIME: (
                "astar",
                "jps",
                "rtaastar",
                "lrtastar",
                "arastar",
                "lpastar",
                "dstar_lite",
                "dstar",
                "adstar",
                "dijkstra",
            ),
            DynamicPriority.TOTAL_PLANNING_TIME: (
                "dstar_lite",
                "dstar",
                "astar",
                "rtaastar",
                "lrtastar",
                "jps",
                "lpastar",
                "adstar",
                "arastar",
                "dijkstra",
            ),
            DynamicPriority.PATH_COST: (
                "arastar",
                "lpastar",
                "dstar",
                "jps",
                "astar",
                "dijkstra",
                "rtaastar",
                "lrtastar",
                "dstar_lite",
                "adstar",
            ),
        }
    ),
    medians=MappingProxyType(
        {
            DynamicPriority.REACTION_TIME: MappingProxyType(
                {
                    "adstar": 1.6415,
                    "arastar": 0.9885,
                    "astar": 0.2148,
                    "dijkstra": 6.2684,
                    "dstar": 1.4131,
                    "dstar_lite": 1.0517,
                    "jps": 0.2634,
                    "lpastar": 1.0134,
                    "lrtastar": 0.5832,
                    "rtaastar": 0.3162,
                }
            ),
            DynamicPriority.TOTAL_PLANNING_TIME: MappingProxyType(
                {
                    "adstar": 26.0459,
                    "arastar": 29.0078,
                    "astar": 6.5573,
                    "dijkstra": 106.9938,
                    "dstar": 5.8675,
                    "dstar_lite": 5.1388,
                    "jps": 9.7344,
                    "lpastar": 21.5098,
                    "lrtastar": 7.9368,
                    "rtaastar": 6.571,
                }
            ),
            DynamicPriority.PATH_COST: MappingProxyType(
                {
                    "adstar": 1.1504,
                    "arastar": 1.0983,
                    "astar": 1.1049,
                    "dijkstra": 1.1072,
                    "dstar": 1.1031,
                    "dstar_lite": 1.1251,
                    "jps": 1.1033,
                    "lpastar": 1.1005,
                    "lrtastar": 1.1213,
                    "rtaastar": 1.1103,
                }
            ),
        }
    ),
    source="dynamic-unknown (full), 2026-12-17",
)

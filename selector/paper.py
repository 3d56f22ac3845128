"""The paper's Algorithm 1, kept exactly as the selector baseline.

* priority ``memory`` or ``path_cost`` -> ``dstar_lite``;
* priority ``solving_time`` -> ``rtaastar`` when the Euclidean start-goal distance is
  at least ``D`` (``D = 140`` in the paper, read off its plots), else ``arastar``.

The rule reads nothing but the priority and the start and goal cells, so it costs
nothing next to the planner it picks.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from types import MappingProxyType
from typing import Protocol

from gridpilot.plugins.contract import Problem

__all__ = [
    "PAPER_THRESHOLD",
    "Decision",
    "FeatureSelector",
    "PaperSelector",
    "Priority",
    "Selector",
    "decide_paper",
    "select_paper",
]

#: The paper's start-goal distance threshold D.
PAPER_THRESHOLD = 140.0


class Priority(StrEnum):
    """What the caller wants the chosen planner to be best at."""

    PATH_COST = "path_cost"
    MEMORY = "memory"
    SOLVING_TIME = "solving_time"


def _frozen(mapping: Mapping[str, float]) -> Mapping[str, float]:
    return MappingProxyType(dict(mapping))


@dataclass(frozen=True, slots=True)
class Decision:
    """A selector's pick and its reasons.

    Attributes
    ----------
    planner
        Name of the chosen planner.
    priority
        The priority the pick serves.
    selector
        Which selector decided (``"paper"``, or a calibration's id later).
    rule
        The rule that fired, in words a person can check.
    features
        The feature values the rule read (e.g. ``sg_distance_euclidean``).
    thresholds
        The thresholds the rule compared against (e.g. ``D``).
    alternatives
        The other planners the rule could have picked, most promising first.
    features_ms
        Time spent computing the features, when the selector computed them.
    """

    planner: str
    priority: Priority
    selector: str
    rule: str
    features: Mapping[str, float] = field(default_factory=dict)
    thresholds: Mapping[str, float] = field(default_factory=dict)
    alternatives: tuple[str, ...] = ()
    features_ms: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "features", _frozen(self.features))
        object.__setattr__(self, "thresholds", _frozen(self.thresholds))


class FeatureSelector(Protocol):
    """A selector that can also decide from precomputed features (for evaluation)."""

    @property
    def name(self) -> str:
        """Short id reported in :attr:`Decision.selector`."""
        ...

    def select(self, problem: Problem, priority: Priority) -> Decision:
        """The planner for ``problem`` under ``priority``; pure, no I/O."""
        ...

    def decide(self, features: Mapping[str, float], priority: Priority) -> Decision:
        """The planner for a problem with these features under ``priority``."""
        ...


class Selector(Protocol):
    """Anything that picks a planner for a problem and a priority, with reasons."""

    @property
    def name(self) -> str:
        """Short id reported in :attr:`Decision.selector`."""
        ...

    def select(self, problem: Problem, priority: Priority) -> Decision:
        """The planner for ``problem`` under ``priority``; pure, no I/O."""
        ...


def _euclidean(problem: Problem) -> float:
    (sx, sy), (gx, gy) = problem.start, problem.goal
    return math.hypot(gx - sx, gy - sy)


def decide_paper(
    features: Mapping[str, float],
    priority: Priority | str,
    *,
    threshold: float = PAPER_THRESHOLD,
) -> Decision:
    """Algorithm 1 on precomputed features (reads ``sg_distance_euclidean`` only)."""
    priority = Priority(priority)
    distance = float(features["sg_distance_euclidean"])
    read = {"sg_distance_euclidean": distance}
    if priority in (Priority.MEMORY, Priority.PATH_COST):
        return Decision(
            planner="dstar_lite",
            priority=priority,
            selector="paper",
            rule=f"priority {priority} -> dstar_lite",
            features=read,
            alternatives=("rtaastar", "arastar"),
        )
    if distance >= threshold:
        planner, other, op = "rtaastar", "arastar", ">="
    else:
        planner, other, op = "arastar", "rtaastar", "<"
    return Decision(
        planner=planner,
        priority=priority,
        selector="paper",
        rule=(
            f"priority solving_time and Euclidean start-goal distance "
            f"{distance:.3f} {op} D={threshold:g} -> {planner}"
        ),
        features=read,
        thresholds={"D": threshold},
        alternatives=(other, "dstar_lite"),
    )


def select_paper(
    problem: Problem, priority: Priority | str, *, threshold: float = PAPER_THRESHOLD
) -> Decision:
    """Algorithm 1 of the paper (see the module docstring)."""
    return decide_paper(
        {"sg_distance_euclidean": _euclidean(problem)}, priority, threshold=threshold
    )


@dataclass(frozen=True, slots=True)
class PaperSelector:
    """:func:`select_paper` as a :class:`Selector` with its threshold ``D``."""

    threshold: float = PAPER_THRESHOLD

    @property
    def name(self) -> str:
        return "paper"

    def select(self, problem: Problem, priority: Priority) -> Decision:
        return select_paper(problem, priority, threshold=self.threshold)

    def decide(self, features: Mapping[str, float], priority: Priority) -> Decision:
        return decide_paper(features, priority, threshold=self.threshold)

"""The selector's input record and the per-instance performance table built from it.

An :class:`Observation` is one planner's outcome on one benchmark instance, independent
of how it was stored (the benchmark module converts its database rows into these).
:func:`performance_table` turns observations into a matrix ``instances x planners`` of
one priority's metric, where an unsolved run (``no_path`` on a solvable instance,
``budget_exhausted``, a fault, a missing run) *counts as worst*: it gets
:data:`FAILURE_PENALTY` times the worst solved value on that instance, the way ASlib's
PAR10 scores a timeout, so it ranks below every solved run and regrets stay finite.
"""

from __future__ import annotations

import math
import statistics
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from gridpilot.selector.paper import Priority

__all__ = [
    "FAILURE_PENALTY",
    "METRIC_OF",
    "TIE_RTOL",
    "Observation",
    "PerformanceTable",
    "performance_table",
]

#: Column of each priority's metric (units in the names, as everywhere).
METRIC_OF: Mapping[Priority, str] = MappingProxyType(
    {
        Priority.PATH_COST: "path_cost",
        Priority.MEMORY: "memory_kb",
        Priority.SOLVING_TIME: "solving_time_ms",
    }
)
#: An unsolved run scores this many times the worst solved run on its instance.
FAILURE_PENALTY = 10.0
#: Metric values this close (relative) tie; ties break by solving time.
TIE_RTOL = 1e-9
_FLOOR = 1e-9  # regret divides by the best value; no metric is truly zero


@dataclass(frozen=True, slots=True)
class Observation:
    """One planner's outcome on one instance.

    Attributes
    ----------
    instance_id
        The instance (a benchmark problem).
    group
        Instance family or map: cross-validation never splits a group.
    features
        The instance's features (:func:`gridpilot.selector.features.compute_features`).
    status
        ``found`` counts as solved; anything else (``no_path``, ``budget_exhausted``,
        ``fault``, ``error``, ``timeout``) counts as worst.
    """

    instance_id: str
    group: str
    features: Mapping[str, float]
    planner: str
    planner_version: str
    status: str
    path_cost: float | None = None
    memory_kb: float | None = None
    solving_time_ms: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "features", MappingProxyType(dict(self.features)))

    def value(self, priority: Priority) -> float | None:
        """The priority's metric, or ``None`` when the run did not solve the instance."""
        raw: float | None = getattr(self, METRIC_OF[priority])
        if self.status != "found" or raw is None or not math.isfinite(raw):
            return None
        return float(raw)


@dataclass(frozen=True, slots=True, eq=False)
class PerformanceTable:
    """One priority's metric for every instance (rows) and planner (columns).

    ``values`` has failures already penalised; ``solved`` says which runs solved;
    ``time`` is the solving time used to break ties (penalised the same way).
    """

    priority: Priority
    instances: tuple[str, ...]
    groups: tuple[str, ...]
    planners: tuple[str, ...]
    features: tuple[Mapping[str, float], ...]
    values: NDArray[np.float64]
    time: NDArray[np.float64]
    solved: NDArray[np.bool_]
    versions: Mapping[str, str] = field(default_factory=dict)

    @property
    def best_value(self) -> NDArray[np.float64]:
        """The virtual best solver's metric on each instance."""
        return np.asarray(self.values.min(axis=1), dtype=np.float64)

    def regret(self) -> NDArray[np.float64]:
        """``values / best`` per instance and planner (1 for the best)."""
        best = np.maximum(self.best_value, _FLOOR)[:, None]
        return np.asarray(np.maximum(self.values, _FLOOR) / best, dtype=np.float64)

    def best_planner(self) -> NDArray[np.int64]:
        """Column of each instance's VBS pick: best metric, ties broken by solving time."""
        best = self.best_value[:, None]
        tied = self.values <= best + TIE_RTOL * np.abs(best)
        time = np.where(tied, self.time, np.inf)
        return np.asarray(np.argmin(time, axis=1), dtype=np.int64)

    def column(self, planner: str) -> int | None:
        """Column index of ``planner``, ``None`` when it was never observed."""
        return self.planners.index(planner) if planner in self.planners else None

    def subset(self, rows: Sequence[int] | NDArray[np.int64]) -> PerformanceTable:
        """The table restricted to these instance rows (planners unchanged)."""
        idx = np.asarray(rows, dtype=np.int64)
        return PerformanceTable(
            priority=self.priority,
            instances=tuple(self.instances[i] for i in idx),
            groups=tuple(self.groups[i] for i in idx),
            planners=self.planners,
            features=tuple(self.features[i] for i in idx),
            values=self.values[idx],
            time=self.time[idx],
            solved=self.solved[idx],
            versions=self.versions,
        )


def _penalise(raw: NDArray[np.float64]) -> NDArray[np.float64]:
    # NaN marks an unsolved run: FAILURE_PENALTY x the row's worst solved value.
    out = raw.copy()
    for i in range(out.shape[0]):
        row = out[i]
        ok = ~np.isnan(row)
        worst = float(row[ok].max()) if ok.any() else 1.0
        row[~ok] = FAILURE_PENALTY * max(worst, _FLOOR)
    return out


def performance_table(
    observations: Iterable[Observation],
    priority: Priority | str,
    *,
    planners: Sequence[str] | None = None,
) -> PerformanceTable:
    """Build the table for ``priority`` (see the module docstring).

    Instances that no planner solved are left out: they have no best planner, so
    they say nothing about selection. Several observations of one planner on one
    instance (repeated sweeps) combine as the median of the solved values.
    """
    priority = Priority(priority)
    value_runs: dict[tuple[str, str], list[float]] = defaultdict(list)
    time_runs: dict[tuple[str, str], list[float]] = defaultdict(list)
    info: dict[str, tuple[str, Mapping[str, float]]] = {}
    versions: dict[str, str] = {}
    seen_planners: set[str] = set()
    for obs in observations:
        info.setdefault(obs.instance_id, (obs.group, obs.features))
        seen_planners.add(obs.planner)
        versions[obs.planner] = obs.planner_version
        key = (obs.instance_id, obs.planner)
        value_runs.setdefault(key, [])
        time_runs.setdefault(key, [])
        value = obs.value(priority)
        if value is not None:
            value_runs[key].append(value)
            t = obs.value(Priority.SOLVING_TIME)
            time_runs[key].append(t if t is not None else math.inf)
    columns = tuple(planners) if planners is not None else tuple(sorted(seen_planners))
    ids = sorted(i for i in info if any(value_runs.get((i, p)) for p in columns))
    raw = np.full((len(ids), len(columns)), np.nan)
    raw_time = np.full((len(ids), len(columns)), np.nan)
    for r, i in enumerate(ids):
        for c, p in enumerate(columns):
            if value_runs.get((i, p)):
                raw[r, c] = statistics.median(value_runs[i, p])
                raw_time[r, c] = statistics.median(time_runs[i, p])
    solved = ~np.isnan(raw)
    # Ties are broken by solving time among solved runs only; an unsolved run's time
    # never matters because its value is penalised above every solved one.
    tie_time = np.where(solved & np.isfinite(raw_time), raw_time, np.inf)
    return PerformanceTable(
        priority=priority,
        instances=tuple(ids),
        groups=tuple(info[i][0] for i in ids),
        planners=columns,
        features=tuple(info[i][1] for i in ids),
        values=_penalise(raw) if len(ids) else raw,
        time=tie_time,
        solved=solved,
        versions=MappingProxyType({p: versions[p] for p in columns if p in versions}),
    )

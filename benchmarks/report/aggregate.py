"""A sweep's rows grouped by setting and planner: the numbers figures, tables and claims read.

Only solved runs enter a metric's statistics (a failed run has no path cost, and its
time measures the failure, not the search); failures are counted apart per planner.
"""

from __future__ import annotations

import math
import statistics
from collections import defaultdict
from dataclasses import dataclass
from typing import Any, NamedTuple

from sqlalchemy.orm import Session

from gridpilot.benchmarks.errors import EmptySweepError, SweepNotFoundError, UnknownPresetError
from gridpilot.benchmarks.presets import get_preset
from gridpilot.benchmarks.queries import get_sweep, result_rows

__all__ = ["METRICS", "NAMES", "Aggregates", "EmptySweepError", "Stat", "aggregate"]

#: Metric column and axis label, in the order the figures are drawn.
METRICS = (
    ("solving_time_ms", "Solving time (ms)"),
    ("memory_kb", "Memory allocation (KB)"),
    ("path_cost", "Path cost"),
)
#: Display names, in the order planners are listed.
NAMES = {
    "dstar": "D*",
    "dstar_lite": "D* Lite",
    "lpastar": "LPA*",
    "lrtastar": "LRTA*",
    "rtaastar": "RTAA*",
    "arastar": "ARA*",
    "astar": "A*",
    "dijkstra": "Dijkstra",
    "jps": "JPS",
}
_FEATURES = ("width", "height", "density", "sg_euclidean", "walls", "wall_length")


class Stat(NamedTuple):
    """One metric of one planner at one setting, over the setting's solved runs."""

    mean: float
    median: float
    p25: float
    p75: float
    n: int


def stat_of(values: list[float]) -> Stat:
    """Mean, median and quartiles of ``values`` (quartiles lie within the data)."""
    if len(values) == 1:
        v = values[0]
        return Stat(v, v, v, v, 1)
    q = statistics.quantiles(values, n=4, method="inclusive")
    return Stat(statistics.fmean(values), statistics.median(values), q[0], q[2], len(values))


@dataclass
class Aggregates:
    """Per sweep: ``data[metric][planner][x]`` is a :class:`Stat` over a setting's runs."""

    sweep_id: int
    preset: str
    varied: str
    xs: list[Any]
    planners: list[str]
    data: dict[str, dict[str, dict[Any, Stat]]]
    failures: dict[str, int]  #: planner -> rows that are not ``found``
    per_setting: dict[Any, dict[str, Any]]  #: x -> features of that setting (for tables)

    @property
    def categorical(self) -> bool:
        """Whether the settings are names (maps) rather than numbers."""
        return any(isinstance(x, str) for x in self.xs)

    def mean(self, metric: str, planner: str, x: Any) -> float | None:
        v = self.data.get(metric, {}).get(planner, {}).get(x)
        return None if v is None else v.mean

    def selector_features(self, x: Any) -> dict[str, float]:
        """A setting's mean features under the selector's names (what it decides from)."""
        setting = self.per_setting.get(x, {})
        return {
            "width": setting.get("width", 0.0),
            "height": setting.get("height", 0.0),
            "density": setting.get("density", 0.0),
            "sg_distance_euclidean": setting.get("sg_euclidean", 0.0),
        }


def _setting_values(sweep: dict[str, Any]) -> dict[str, Any]:
    value_of: dict[str, Any] = dict(sweep["config"].get("settings") or {})
    if value_of:
        return value_of
    try:
        return {s.label: s.value for s in get_preset(sweep["preset"]).settings}
    except UnknownPresetError:  # a sweep of a preset file or a map folder
        return {}


def aggregate(session: Session, sweep_id: int) -> Aggregates:
    """Aggregate one sweep's rows by setting and planner.

    Raises
    ------
    SweepNotFoundError
        No sweep has this id.
    EmptySweepError
        The sweep has no rows.
    """
    sweep = get_sweep(session, sweep_id=sweep_id)
    if sweep is None:
        raise SweepNotFoundError(sweep_id)
    value_of = _setting_values(sweep)
    cols = ("setting", "planner", "status", *(m for m, _ in METRICS), *_FEATURES)
    rows = result_rows(session, sweeps=[sweep_id], columns=cols, limit=None)
    if not rows:
        raise EmptySweepError(f"sweep {sweep_id} ({sweep['preset']}) has no results")
    raw: dict[str, dict[str, dict[Any, list[float]]]] = defaultdict(
        lambda: defaultdict(lambda: defaultdict(list))
    )
    failures: dict[str, int] = defaultdict(int)
    feats: dict[Any, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    planners: set[str] = set()
    for r in rows:
        x = value_of.get(r["setting"], r["setting"])
        planners.add(r["planner"])
        if r["status"] != "found":
            failures[r["planner"]] += 1
        for m, _ in METRICS:
            v = r[m]
            if v is not None and r["status"] == "found" and not math.isnan(v):
                raw[m][r["planner"]][x].append(float(v))
        for f in _FEATURES:
            if r[f] is not None:
                feats[x][f].append(float(r[f]))
    data = {
        m: {p: {x: stat_of(v) for x, v in xs.items()} for p, xs in by_p.items()}
        for m, by_p in raw.items()
    }
    xs = sorted(feats, key=lambda v: (isinstance(v, str), v))
    per_setting = {x: {f: statistics.fmean(v) for f, v in fs.items()} for x, fs in feats.items()}
    order = [p for p in NAMES if p in planners] + sorted(planners - set(NAMES))
    return Aggregates(
        sweep_id,
        sweep["preset"],
        sweep["config"].get("varied", "setting"),
        xs,
        order,
        data,
        dict(failures),
        per_setting,
    )

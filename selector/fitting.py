"""Fitting a calibration from benchmark observations.

Two methods:

``threshold``
    The paper's rule with its threshold re-fitted: for ``solving_time``, the
    Euclidean start-goal distance at which the fastest planner changes, where the
    planners on either side are whichever the data favours (not fixed to ARA* and
    RTAA*); for ``path_cost`` and ``memory``, the one planner best on the training data.
``tree``
    A small cost-sensitive decision tree over every feature and every planner seen.

Both fit by minimising the total regret (selected metric / best metric on the
instance, see :mod:`gridpilot.selector.rows`) over the training instances, not a label
impurity: a split is worth making only when it lowers the regret of the picks. Each
leaf or segment picks the planner with the least total regret on its training
instances and remembers the runners-up as the alternatives a decision reports.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from gridpilot.selector.calibrated import CalibrationModel
from gridpilot.selector.errors import CalibrationInputError
from gridpilot.selector.paper import Priority
from gridpilot.selector.rows import Observation, PerformanceTable, performance_table
from gridpilot.selector.rules import Leaf, Rule, Split, ThresholdRule, TreeRule

__all__ = ["METHODS", "fit", "fit_threshold", "fit_tree"]

METHODS = ("threshold", "tree")
Method = Literal["threshold", "tree"]
_GAIN_RTOL = 1e-9  # a split must lower total regret by more than this (relative)


def _ranking(regret: NDArray[np.float64], time: NDArray[np.float64]) -> NDArray[np.int64]:
    # Columns by total regret, then total (finite) solving time, then name order.
    total = regret.sum(axis=0)
    t = np.where(np.isfinite(time), time, 0.0).sum(axis=0)
    return np.asarray(np.lexsort((np.arange(total.size), t, total)), dtype=np.int64)


def _best_cut(
    x: NDArray[np.float64], regret: NDArray[np.float64], min_leaf: int
) -> tuple[float, float] | None:
    """``(cost, threshold)`` of the best split of rows on ``x``, or ``None``."""
    n = x.size
    if n < 2 * min_leaf:
        return None
    order = np.argsort(x, kind="stable")
    xs = x[order]
    cum = np.cumsum(regret[order], axis=0)
    total = cum[-1]
    left = cum[:-1].min(axis=1)  # cut after row i: rows 0..i on the left
    right = (total[None, :] - cum[:-1]).min(axis=1)
    cost = left + right
    sizes = np.arange(1, n)
    valid = (xs[1:] > xs[:-1]) & (sizes >= min_leaf) & (n - sizes >= min_leaf)
    if not valid.any():
        return None
    cost = np.where(valid, cost, np.inf)
    best = float(cost.min())
    # Equal-cost cuts span a gap the data cannot tell apart: take the middle one.
    ties = np.flatnonzero(cost <= best + 1e-12 * max(1.0, abs(best)))
    i = int(ties[len(ties) // 2])
    return best, float((xs[i] + xs[i + 1]) / 2.0)


def _feature_matrix(table: PerformanceTable, names: Sequence[str]) -> NDArray[np.float64]:
    return np.array(
        [[float(f[n]) for n in names] for f in table.features], dtype=np.float64
    ).reshape(len(table.features), len(names))


def _common_features(tables: Iterable[PerformanceTable]) -> tuple[str, ...]:
    names: set[str] | None = None
    for table in tables:
        for f in table.features:
            names = set(f) if names is None else names & set(f)
    return tuple(sorted(names or ()))


def _segment_rule(
    table: PerformanceTable, rows: NDArray[np.int64]
) -> tuple[str, tuple[str, ...], int]:
    regret = table.regret()[rows]
    order = _ranking(regret, table.time[rows])
    names = [table.planners[c] for c in order]
    return names[0], tuple(names[1:]), int(rows.size)


def _fit_threshold_rule(
    table: PerformanceTable, feature: str, max_thresholds: int, min_leaf: int
) -> ThresholdRule:
    x = _feature_matrix(table, [feature])[:, 0]
    regret = table.regret()
    segments: list[NDArray[np.int64]] = [np.arange(x.size, dtype=np.int64)]
    cuts: list[float] = []
    # Binary segmentation: split the segment whose best cut lowers total regret most.
    for _ in range(max_thresholds):
        best: tuple[float, int, float] | None = None
        for k, rows in enumerate(segments):
            now = float(regret[rows].sum(axis=0).min())
            found = _best_cut(x[rows], regret[rows], min_leaf)
            if found is None:
                continue
            gain = now - found[0]
            if gain > _GAIN_RTOL * max(1.0, now) and (best is None or gain > best[0]):
                best = (gain, k, found[1])
        if best is None:
            break
        _, k, t = best
        rows = segments.pop(k)
        segments += [rows[x[rows] < t], rows[x[rows] >= t]]
        cuts.append(t)
    segments.sort(key=lambda r: float(x[r].min()))
    fitted = [_segment_rule(table, rows) for rows in segments]
    return ThresholdRule(
        feature=feature,
        thresholds=tuple(sorted(cuts)),
        planners=tuple(f[0] for f in fitted),
        alternatives=tuple(f[1] for f in fitted),
        samples=tuple(f[2] for f in fitted),
    )


def _grow(
    table: PerformanceTable,
    xm: NDArray[np.float64],
    names: Sequence[str],
    rows: NDArray[np.int64],
    depth: int,
    max_depth: int,
    min_leaf: int,
) -> Split | Leaf:
    regret = table.regret()[rows]
    planner, alternatives, n = _segment_rule(table, rows)
    leaf = Leaf(
        planner=planner,
        alternatives=alternatives,
        samples=n,
        mean_regret=float(regret[:, table.planners.index(planner)].mean()),
    )
    if depth >= max_depth:
        return leaf
    now = float(regret.sum(axis=0).min())
    best: tuple[float, int, float] | None = None
    for j in range(len(names)):
        found = _best_cut(xm[rows, j], regret, min_leaf)
        if found is not None and (best is None or found[0] < best[0]):
            best = (found[0], j, found[1])
    if best is None or now - best[0] <= _GAIN_RTOL * max(1.0, now):
        return leaf
    _, j, t = best
    go_left = xm[rows, j] < t
    left = _grow(table, xm, names, rows[go_left], depth + 1, max_depth, min_leaf)
    right = _grow(table, xm, names, rows[~go_left], depth + 1, max_depth, min_leaf)
    if isinstance(left, Leaf) and isinstance(right, Leaf) and left.planner == right.planner:
        return leaf  # a split that picks the same planner on both sides says nothing
    return Split(feature=names[j], threshold=t, left=left, right=right)


def _tables(observations: Sequence[Observation]) -> dict[Priority, PerformanceTable]:
    out = {}
    for priority in Priority:
        table = performance_table(observations, priority)
        if table.instances:
            out[priority] = table
    return out


def _versions(tables: Mapping[Priority, PerformanceTable]) -> dict[str, str]:
    versions: dict[str, str] = {}
    for table in tables.values():
        versions.update(table.versions)
    return versions


def fit_threshold(
    observations: Iterable[Observation],
    *,
    feature: str = "sg_distance_euclidean",
    max_thresholds: int = 1,
    min_leaf: int = 3,
) -> CalibrationModel:
    """The paper's rule re-fitted (see the module docstring).

    ``max_thresholds`` cut points on ``feature`` for ``solving_time`` (1 = the paper's
    single ``D``); ``path_cost`` and ``memory`` get the one best planner.
    """
    tables = _tables(list(observations))
    rules: dict[Priority, Rule] = {}
    for priority, table in tables.items():
        cuts = max_thresholds if priority is Priority.SOLVING_TIME else 0
        rules[priority] = _fit_threshold_rule(table, feature, cuts, min_leaf)
    return CalibrationModel(
        method="threshold",
        rules=rules,
        planner_versions=_versions(tables),
        feature_names=(feature,),
        params={"max_thresholds": max_thresholds, "min_leaf": min_leaf},
    )


def fit_tree(
    observations: Iterable[Observation],
    *,
    features: Sequence[str] | None = None,
    max_depth: int = 3,
    min_leaf: int = 5,
) -> CalibrationModel:
    """A cost-sensitive tree per priority over ``features`` (default: all common ones)."""
    tables = _tables(list(observations))
    names = tuple(features) if features is not None else _common_features(tables.values())
    rules: dict[Priority, Rule] = {}
    for priority, table in tables.items():
        xm = _feature_matrix(table, names)
        rows = np.arange(len(table.instances), dtype=np.int64)
        rules[priority] = TreeRule(_grow(table, xm, names, rows, 0, max_depth, min_leaf))
    return CalibrationModel(
        method="tree",
        rules=rules,
        planner_versions=_versions(tables),
        feature_names=names,
        params={"max_depth": max_depth, "min_leaf": min_leaf},
    )


def fit(observations: Iterable[Observation], method: Method | str) -> CalibrationModel:
    """Fit ``method`` (``threshold`` or ``tree``) with its default settings."""
    if method == "threshold":
        return fit_threshold(observations)
    if method == "tree":
        return fit_tree(observations)
    raise CalibrationInputError(
        f"unknown calibration method {method!r}; choose from {', '.join(METHODS)}"
    )

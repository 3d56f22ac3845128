"""Calibrated selectors: rules fitted per priority from benchmark observations.

Two methods, one interface (:class:`CalibratedSelector`), one serialisable model
(:class:`CalibrationModel`, plain JSON, never pickle):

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

Splits compare ``feature < threshold`` (left) against ``feature >= threshold``
(right), the way Algorithm 1 compares the distance with ``D``.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from gridpilot.plugins.contract import Problem
from gridpilot.selector.errors import CalibrationFormatError, CalibrationInputError
from gridpilot.selector.features import COMPONENT_FEATURES, compute_features
from gridpilot.selector.paper import Decision, Priority, decide_paper
from gridpilot.selector.rows import Observation, PerformanceTable, performance_table

__all__ = [
    "METHODS",
    "SCHEMA_VERSION",
    "CalibratedSelector",
    "CalibrationModel",
    "Leaf",
    "Rule",
    "Split",
    "ThresholdRule",
    "TreeRule",
    "fit",
    "fit_threshold",
    "fit_tree",
]

METHODS = ("threshold", "tree")
SCHEMA_VERSION = 1
Method = Literal["threshold", "tree"]
_GAIN_RTOL = 1e-9  # a split must lower total regret by more than this (relative)


# -- rules -------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class ThresholdRule:
    """``planners[i]`` for ``thresholds[i-1] <= feature < thresholds[i]``.

    With no thresholds the rule is one planner for every problem.
    """

    feature: str
    thresholds: tuple[float, ...]
    planners: tuple[str, ...]
    alternatives: tuple[tuple[str, ...], ...]
    samples: tuple[int, ...]

    def decide(
        self, features: Mapping[str, float]
    ) -> tuple[str, str, dict[str, float], tuple[str, ...]]:
        """``(planner, rule text, thresholds compared, alternatives)``."""
        if not self.thresholds:
            return (
                self.planners[0],
                f"best on the training data ({self.samples[0]} instances) -> {self.planners[0]}",
                {},
                self.alternatives[0],
            )
        x = float(features[self.feature])
        i = int(np.searchsorted(np.asarray(self.thresholds), x, side="right"))
        parts = []
        if i > 0:
            parts.append(f"{self.feature} {x:.3f} >= {self.thresholds[i - 1]:.3f}")
        if i < len(self.thresholds):
            parts.append(f"{self.feature} {x:.3f} < {self.thresholds[i]:.3f}")
        thresholds = {f"{self.feature}[{k}]": t for k, t in enumerate(self.thresholds)}
        return (
            self.planners[i],
            f"{' and '.join(parts)} -> {self.planners[i]}",
            thresholds,
            (self.alternatives[i]),
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": "threshold",
            "feature": self.feature,
            "thresholds": list(self.thresholds),
            "planners": list(self.planners),
            "alternatives": [list(a) for a in self.alternatives],
            "samples": list(self.samples),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> ThresholdRule:
        return cls(
            feature=str(data["feature"]),
            thresholds=tuple(float(t) for t in data["thresholds"]),
            planners=tuple(str(p) for p in data["planners"]),
            alternatives=tuple(tuple(str(p) for p in a) for a in data["alternatives"]),
            samples=tuple(int(n) for n in data["samples"]),
        )


@dataclass(frozen=True, slots=True)
class Leaf:
    """A tree leaf: its planner, the runners-up, and its training support."""

    planner: str
    alternatives: tuple[str, ...]
    samples: int
    mean_regret: float


@dataclass(frozen=True, slots=True)
class Split:
    """``left`` when ``feature < threshold``, else ``right``."""

    feature: str
    threshold: float
    left: Split | Leaf
    right: Split | Leaf


def _node_to_json(node: Split | Leaf) -> dict[str, Any]:
    if isinstance(node, Leaf):
        return {
            "planner": node.planner,
            "alternatives": list(node.alternatives),
            "samples": node.samples,
            "mean_regret": node.mean_regret,
        }
    return {
        "feature": node.feature,
        "threshold": node.threshold,
        "left": _node_to_json(node.left),
        "right": _node_to_json(node.right),
    }


def _node_from_json(data: Mapping[str, Any]) -> Split | Leaf:
    if "planner" in data:
        return Leaf(
            planner=str(data["planner"]),
            alternatives=tuple(str(p) for p in data["alternatives"]),
            samples=int(data["samples"]),
            mean_regret=float(data["mean_regret"]),
        )
    return Split(
        feature=str(data["feature"]),
        threshold=float(data["threshold"]),
        left=_node_from_json(data["left"]),
        right=_node_from_json(data["right"]),
    )


@dataclass(frozen=True, slots=True)
class TreeRule:
    """A decision tree evaluated from its own JSON-able nodes (no scikit-learn)."""

    root: Split | Leaf

    def decide(
        self, features: Mapping[str, float]
    ) -> tuple[str, str, dict[str, float], tuple[str, ...]]:
        """``(planner, rule text, thresholds compared, alternatives)``."""
        node = self.root
        parts: list[str] = []
        thresholds: dict[str, float] = {}
        while isinstance(node, Split):
            x = float(features[node.feature])
            key = node.feature
            n = 2
            while key in thresholds:
                key = f"{node.feature}#{n}"
                n += 1
            thresholds[key] = node.threshold
            if x < node.threshold:
                parts.append(f"{node.feature} {x:.3f} < {node.threshold:.3f}")
                node = node.left
            else:
                parts.append(f"{node.feature} {x:.3f} >= {node.threshold:.3f}")
                node = node.right
        where = " and ".join(parts) if parts else "every problem"
        text = (
            f"{where} -> {node.planner} (leaf of {node.samples} training instances, "
            f"mean regret {node.mean_regret:.3f})"
        )
        return node.planner, text, thresholds, node.alternatives

    def features_used(self) -> set[str]:
        """Names of the features the tree reads."""
        out: set[str] = set()
        stack: list[Split | Leaf] = [self.root]
        while stack:
            node = stack.pop()
            if isinstance(node, Split):
                out.add(node.feature)
                stack += [node.left, node.right]
        return out

    def to_json(self) -> dict[str, Any]:
        return {"kind": "tree", "root": _node_to_json(self.root)}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> TreeRule:
        return cls(root=_node_from_json(data["root"]))


Rule = ThresholdRule | TreeRule


def _rule_from_json(data: Mapping[str, Any]) -> Rule:
    if data["kind"] == "threshold":
        return ThresholdRule.from_json(data)
    if data["kind"] == "tree":
        return TreeRule.from_json(data)
    raise CalibrationFormatError(f"unknown rule kind {data['kind']!r}")


# -- the model and the selector ------------------------------------------------------


@dataclass(frozen=True, slots=True)
class CalibrationModel:
    """A fitted selector: method, one rule per priority, and what it was fitted on.

    Attributes
    ----------
    method
        ``threshold`` or ``tree``.
    rules
        The rule for each priority it was fitted for.
    planner_versions
        Version of each planner in the training data (a calibration whose planners
        changed since is stale).
    feature_names
        The features the fit could use (all present on every training instance).
    """

    method: str
    rules: Mapping[Priority, Rule]
    planner_versions: Mapping[str, str]
    feature_names: tuple[str, ...]
    schema: int = SCHEMA_VERSION
    params: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "rules", MappingProxyType(dict(self.rules)))
        object.__setattr__(self, "planner_versions", MappingProxyType(dict(self.planner_versions)))
        object.__setattr__(
            self, "params", MappingProxyType({k: float(v) for k, v in self.params.items()})
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CalibrationModel):
            return NotImplemented
        return self.to_json() == other.to_json()

    def __hash__(self) -> int:
        return hash(self.dumps())

    def needs_components(self) -> bool:
        """Whether deciding needs the flood-based features."""
        return any(name in COMPONENT_FEATURES for name in self.feature_names)

    def to_json(self) -> dict[str, Any]:
        """Plain JSON types only; :meth:`from_json` restores an equal model."""
        return {
            "schema": self.schema,
            "method": self.method,
            "rules": {str(p): r.to_json() for p, r in sorted(self.rules.items())},
            "planner_versions": dict(sorted(self.planner_versions.items())),
            "feature_names": list(self.feature_names),
            "params": dict(sorted(self.params.items())),
        }

    def dumps(self) -> str:
        """The model as a JSON string (keys sorted, so equal models dump equal)."""
        return json.dumps(self.to_json(), sort_keys=True)

    @classmethod
    def from_json(cls, data: Mapping[str, Any] | str) -> CalibrationModel:
        """Rebuild a model from :meth:`to_json` output (or its string form)."""
        if isinstance(data, str):
            data = json.loads(data)
            assert isinstance(data, Mapping)
        if int(data.get("schema", 0)) != SCHEMA_VERSION:
            raise CalibrationFormatError(
                f"calibration schema {data.get('schema')!r} is not {SCHEMA_VERSION}; refit it"
            )
        return cls(
            method=str(data["method"]),
            rules={Priority(p): _rule_from_json(r) for p, r in data["rules"].items()},
            planner_versions={str(k): str(v) for k, v in data["planner_versions"].items()},
            feature_names=tuple(str(f) for f in data["feature_names"]),
            params={str(k): float(v) for k, v in data.get("params", {}).items()},
        )


@dataclass(frozen=True, slots=True)
class CalibratedSelector:
    """A :class:`CalibrationModel` as a selector; priorities it lacks use the paper rule."""

    model: CalibrationModel
    label: str = ""

    @property
    def name(self) -> str:
        return self.label or self.model.method

    def select(self, problem: Problem, priority: Priority) -> Decision:
        features = compute_features(problem, components=self.model.needs_components())
        decision = self.decide(features.as_dict(), priority)
        return dataclasses.replace(decision, features_ms=features.compute_ms)

    def decide(self, features: Mapping[str, float], priority: Priority) -> Decision:
        priority = Priority(priority)
        rule = self.model.rules.get(priority)
        if rule is None:
            paper = decide_paper(features, priority)
            return Decision(
                planner=paper.planner,
                priority=priority,
                selector=self.name,
                rule=f"no calibrated rule for {priority}; the paper's rule: {paper.rule}",
                features=paper.features,
                thresholds=paper.thresholds,
                alternatives=paper.alternatives,
            )
        planner, text, thresholds, alternatives = rule.decide(features)
        names = self.model.feature_names
        read = {k: float(features[k]) for k in names if k in features}
        return Decision(
            planner=planner,
            priority=priority,
            selector=self.name,
            rule=f"{self.model.method}: {text}",
            features=read,
            thresholds=thresholds,
            alternatives=alternatives,
        )


# -- fitting -------------------------------------------------------------------------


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

"""Calibrated selectors: a fitted :class:`CalibrationModel` and the selector that runs it.

A model holds one rule per priority (:mod:`gridpilot.selector.rules`), the planner
versions and features it was fitted on, and round-trips through plain JSON.
:class:`CalibratedSelector` has the interface of the paper's selector; a priority the
model has no rule for falls back to the paper's rule and says so. Fitting lives in
:mod:`gridpilot.selector.fitting`.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from gridpilot.plugins.contract import Problem
from gridpilot.selector.errors import CalibrationFormatError
from gridpilot.selector.features import COMPONENT_FEATURES, compute_features
from gridpilot.selector.paper import Decision, Priority, decide_paper
from gridpilot.selector.rules import Rule, rule_from_json

__all__ = ["SCHEMA_VERSION", "CalibratedSelector", "CalibrationModel"]

SCHEMA_VERSION = 1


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
            rules={Priority(p): rule_from_json(r) for p, r in data["rules"].items()},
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

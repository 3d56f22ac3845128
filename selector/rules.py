"""The rules a calibration holds, and their plain-JSON form (never pickle).

A :class:`ThresholdRule` cuts one feature into segments, one planner each (the
paper's rule is one cut on the start-goal distance); a :class:`TreeRule` is a small
decision tree of :class:`Split` and :class:`Leaf` nodes. Both compare
``feature < threshold`` (left) against ``feature >= threshold`` (right), the way
Algorithm 1 compares the distance with ``D``, and answer with the planner, the rule
in words, the thresholds compared and the alternatives.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from gridpilot.selector.errors import CalibrationFormatError

__all__ = ["Leaf", "Rule", "Split", "ThresholdRule", "TreeRule", "rule_from_json"]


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


def rule_from_json(data: Mapping[str, Any]) -> Rule:
    """The rule :meth:`ThresholdRule.to_json` or :meth:`TreeRule.to_json` wrote."""
    if data["kind"] == "threshold":
        return ThresholdRule.from_json(data)
    if data["kind"] == "tree":
        return TreeRule.from_json(data)
    raise CalibrationFormatError(f"unknown rule kind {data['kind']!r}")

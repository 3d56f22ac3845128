"""Calibrated selectors on synthetic observations where the right answer is known."""

from __future__ import annotations

import json
from collections.abc import Mapping

import numpy as np
import pytest
from synthetic import distance_world, observations

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.grid import Grid
from gridpilot.selector import (
    CalibratedSelector,
    CalibrationModel,
    Priority,
    fit,
    fit_threshold,
    fit_tree,
)
from gridpilot.selector.calibrated import Leaf, Split, TreeRule
from gridpilot.selector.errors import CalibrationFormatError
from gridpilot.selector.rows import FAILURE_PENALTY, performance_table


def test_threshold_refits_the_distance_and_chooses_the_planners() -> None:
    model = fit_threshold(distance_world(cut=100.0))
    rule = model.rules[Priority.SOLVING_TIME]
    assert rule.feature == "sg_distance_euclidean"  # type: ignore[union-attr]
    (d,) = rule.thresholds  # type: ignore[union-attr]
    assert 95.0 < d < 105.0
    assert rule.planners == ("fast_near", "fast_far")  # type: ignore[union-attr]
    selector = CalibratedSelector(model)
    assert selector.decide({"sg_distance_euclidean": 50.0}, Priority.SOLVING_TIME).planner == (
        "fast_near"
    )
    far = selector.decide({"sg_distance_euclidean": 250.0}, Priority.SOLVING_TIME)
    assert far.planner == "fast_far"
    assert f">= {d:.3f}" in far.rule and far.thresholds == {"sg_distance_euclidean[0]": d}
    assert far.alternatives[0] == "fast_near"


def test_threshold_path_cost_and_memory_take_the_best_planner() -> None:
    selector = CalibratedSelector(fit_threshold(distance_world()))
    features = {"sg_distance_euclidean": 10.0}
    assert selector.decide(features, Priority.PATH_COST).planner == "optimal"
    assert selector.decide(features, Priority.MEMORY).planner == "lean"


def test_threshold_without_a_change_has_no_cut() -> None:
    obs = distance_world(cut=1e9)  # fast_near is fastest everywhere
    rule = fit_threshold(obs).rules[Priority.SOLVING_TIME]
    assert rule.thresholds == () and rule.planners == ("fast_near",)  # type: ignore[union-attr]


def density_world(n: int = 150, seed: int = 1) -> list:  # type: ignore[type-arg]
    rng = np.random.default_rng(seed)
    feats = [
        {
            "density": float(rng.uniform(0.0, 0.5)),
            "sg_distance_euclidean": float(rng.uniform(10, 300)),
            "width": float(rng.integers(50, 500)),
        }
        for _ in range(n)
    ]

    def metrics(f: Mapping[str, float]) -> dict[str, tuple[float, float, float] | None]:
        sparse = f["density"] < 0.2
        return {
            "open_field": (10.0, 5.0, 1.0 if sparse else 9.0),
            "maze_runner": (10.0, 5.0, 4.0 if sparse else 3.0),
            "never": None,  # always fails: must never be picked
        }

    return observations(feats, metrics)


def test_tree_recovers_a_density_split() -> None:
    model = fit_tree(density_world())
    root = model.rules[Priority.SOLVING_TIME].root  # type: ignore[union-attr]
    assert isinstance(root, Split)
    assert root.feature == "density" and 0.18 < root.threshold < 0.22
    assert isinstance(root.left, Leaf) and root.left.planner == "open_field"
    assert isinstance(root.right, Leaf) and root.right.planner == "maze_runner"
    assert root.left.alternatives[-1] == "never"
    decision = CalibratedSelector(model).decide(
        {"density": 0.4, "sg_distance_euclidean": 20.0, "width": 60.0}, Priority.SOLVING_TIME
    )
    assert decision.planner == "maze_runner"
    assert "density 0.400 >= " in decision.rule and "density" in decision.thresholds
    assert decision.features["density"] == 0.4
    assert set(decision.alternatives) == {"open_field", "never"}


def test_ties_on_the_metric_break_by_solving_time() -> None:
    def metrics(f: Mapping[str, float]) -> dict[str, tuple[float, float, float] | None]:
        return {
            "slow_optimal": (7.0, 1.0, 9.0),
            "fast_optimal": (7.0, 1.0, 2.0),
            "bad": (9.0, 1.0, 1.0),
        }

    feats = [{"sg_distance_euclidean": float(d)} for d in range(1, 31)]
    obs = observations(feats, metrics)
    table = performance_table(obs, Priority.PATH_COST)
    assert {table.planners[c] for c in table.best_planner()} == {"fast_optimal"}
    for method in ("threshold", "tree"):
        selector = CalibratedSelector(fit(obs, method))
        assert selector.decide(feats[0], Priority.PATH_COST).planner == "fast_optimal"


def test_failures_count_as_worst() -> None:
    def metrics(f: Mapping[str, float]) -> dict[str, tuple[float, float, float] | None]:
        return {"solves": (5.0, 100.0, 50.0), "crashes": None}

    obs = observations([{"sg_distance_euclidean": 1.0}] * 4, metrics)
    table = performance_table(obs, Priority.SOLVING_TIME)
    col = table.column("crashes")
    assert col is not None and not table.solved[:, col].any()
    assert (table.values[:, col] == FAILURE_PENALTY * 50.0).all()
    selector = CalibratedSelector(fit_tree(obs))
    assert selector.decide({"sg_distance_euclidean": 1.0}, Priority.MEMORY).planner == "solves"


@pytest.mark.parametrize("method", ["threshold", "tree"])
def test_model_round_trips_through_json(method: str) -> None:
    model = fit(density_world(), method)
    text = json.dumps(model.to_json())
    again = CalibrationModel.from_json(json.loads(text))
    assert again == model
    assert again.dumps() == model.dumps()
    assert CalibrationModel.from_json(model.dumps()) == model
    assert dict(again.planner_versions) == {
        "open_field": "1.0",
        "maze_runner": "1.0",
        "never": "1.0",
    }
    for f in (
        {"density": 0.1, "sg_distance_euclidean": 5.0, "width": 99.0},
        {"density": 0.3, "sg_distance_euclidean": 200.0, "width": 400.0},
    ):
        for p in Priority:
            a = CalibratedSelector(model).decide(f, p)
            b = CalibratedSelector(again).decide(f, p)
            assert (a.planner, a.rule, dict(a.thresholds)) == (
                b.planner,
                b.rule,
                dict(b.thresholds),
            )


def test_from_json_rejects_another_schema() -> None:
    data = fit_threshold(distance_world()).to_json()
    data["schema"] = 99
    with pytest.raises(CalibrationFormatError, match="schema"):
        CalibrationModel.from_json(data)


def test_select_on_a_problem_reports_features_and_their_cost() -> None:
    model = CalibrationModel(
        method="tree",
        rules={
            Priority.SOLVING_TIME: TreeRule(
                Split("density", 0.5, Leaf("a", ("b",), 3, 1.0), Leaf("b", ("a",), 3, 1.0))
            )
        },
        planner_versions={"a": "1", "b": "1"},
        feature_names=("density", "sg_distance_euclidean"),
    )
    selector = CalibratedSelector(model, label="calibration:7")
    decision = selector.select(Problem(Grid.empty(20, 20), (0, 0), (19, 0)), Priority.SOLVING_TIME)
    assert decision.planner == "a" and decision.selector == "calibration:7"
    assert decision.features == {"density": 0.0, "sg_distance_euclidean": 19.0}
    assert decision.features_ms is not None and decision.features_ms > 0
    # A priority the model has no rule for falls back to the paper's rule, and says so.
    fallback = selector.decide({"sg_distance_euclidean": 19.0}, Priority.MEMORY)
    assert fallback.planner == "dstar_lite" and "paper" in fallback.rule

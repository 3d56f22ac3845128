"""The paper's Algorithm 1 as :func:`gridpilot.selector.select_paper`."""

from __future__ import annotations

import dataclasses

import pytest

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.grid import Grid
from gridpilot.selector import PAPER_THRESHOLD, PaperSelector, Priority, select_paper


def problem_at(distance_x: int, distance_y: int = 0) -> Problem:
    return Problem(Grid.empty(300, 300), (0, 0), (distance_x, distance_y))


@pytest.mark.parametrize(
    ("priority", "goal", "planner"),
    [
        (Priority.MEMORY, (200, 0), "dstar_lite"),
        (Priority.PATH_COST, (5, 5), "dstar_lite"),
        (Priority.SOLVING_TIME, (139, 0), "arastar"),
        (Priority.SOLVING_TIME, (140, 0), "rtaastar"),  # at D: RTAA*
        (Priority.SOLVING_TIME, (99, 99), "rtaastar"),  # hypot 140.007
        (Priority.SOLVING_TIME, (98, 99), "arastar"),  # hypot 139.30
    ],
    ids=["memory", "path-cost", "time-below-D", "time-at-D", "time-diag-above", "time-diag-below"],
)
def test_algorithm_1(priority: Priority, goal: tuple[int, int], planner: str) -> None:
    decision = select_paper(problem_at(*goal), priority)
    assert decision.planner == planner
    assert decision.priority is priority
    assert decision.selector == "paper"
    assert planner in decision.rule
    assert planner not in decision.alternatives
    assert decision.features["sg_distance_euclidean"] == pytest.approx(
        (goal[0] ** 2 + goal[1] ** 2) ** 0.5
    )


def test_threshold_is_configurable_and_reported() -> None:
    problem = problem_at(100)
    assert PAPER_THRESHOLD == 140.0
    assert PaperSelector().select(problem, Priority.SOLVING_TIME).planner == "arastar"
    low = PaperSelector(threshold=50).select(problem, Priority.SOLVING_TIME)
    assert low.planner == "rtaastar" and low.thresholds == {"D": 50}


def test_decision_is_frozen() -> None:
    decision = select_paper(problem_at(10), "solving_time")
    with pytest.raises(dataclasses.FrozenInstanceError):
        decision.planner = "astar"  # type: ignore[misc]
    with pytest.raises(TypeError):
        decision.features["sg_distance_euclidean"] = 0.0  # type: ignore[index]

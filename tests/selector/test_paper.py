"""Algorithm 1 reproduces the paper's picks on every row of its Table 1."""

from __future__ import annotations

import pytest
from testkit.paper_table import TABLE_1

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.grid import Grid
from gridpilot.selector import PaperSelector, Priority, decide_paper

COLUMN = {Priority.PATH_COST: 0, Priority.MEMORY: 1, Priority.SOLVING_TIME: 2}
# The paper's highlighted pick for each row and priority (yellow, green, blue/red).
HIGHLIGHTED = {
    Priority.PATH_COST: ["dstar_lite"] * 6,
    Priority.MEMORY: ["dstar_lite"] * 6,
    Priority.SOLVING_TIME: ["arastar"] * 6,
}
CASES = [
    pytest.param(row, priority, id=f"{TABLE_1[row][0]}-{priority}")
    for row in range(len(TABLE_1))
    for priority in Priority
]


@pytest.mark.parametrize(("row", "priority"), CASES)
def test_table_1_pick(row: int, priority: Priority) -> None:
    label, distance, measured = TABLE_1[row]
    decision = decide_paper({"sg_distance_euclidean": distance}, priority)
    assert decision.planner == HIGHLIGHTED[priority][row]
    best = min(measured, key=lambda p: measured[p][COLUMN[priority]])
    if label == "random-0.35-100-36" and priority is Priority.SOLVING_TIME:
        # The paper's one wrong pick (its red cell): the distance 36.069 < D = 140
        # sends Algorithm 1 to ARA* (136.500 ms), while RTAA* was fastest (55.832 ms).
        assert (decision.planner, best) == ("arastar", "rtaastar")
    else:
        assert decision.planner == best


def test_personalised_grid_through_select() -> None:
    # The personalised grids: 31 x 71, start (1, 1), goal (29, 69), distance 73.539.
    problem = Problem(Grid.empty(31, 71), (1, 1), (29, 69))
    decision = PaperSelector().select(problem, Priority.SOLVING_TIME)
    assert decision.features["sg_distance_euclidean"] == pytest.approx(73.539, abs=5e-4)
    assert decision.planner == "arastar"
    assert "73.539 < D=140" in decision.rule


@pytest.mark.parametrize(
    ("distance", "threshold", "planner"),
    [(139.999, 140.0, "arastar"), (140.0, 140.0, "rtaastar"), (60.0, 50.0, "rtaastar")],
    ids=["below", "at", "custom-D"],
)
def test_threshold_boundary(distance: float, threshold: float, planner: str) -> None:
    decision = decide_paper(
        {"sg_distance_euclidean": distance}, Priority.SOLVING_TIME, threshold=threshold
    )
    assert decision.planner == planner
    assert decision.thresholds == {"D": threshold}

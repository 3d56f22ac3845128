"""The Table 1 layout on the paper's own numbers marks exactly the paper's red cell."""

from __future__ import annotations

from testkit.paper_table import TABLE_1

from gridpilot.selector import Observation, PaperSelector
from gridpilot.selector.report import table1_markdown


def paper_observations() -> list[Observation]:
    out = []
    for label, distance, measured in TABLE_1:
        features = {"sg_distance_euclidean": distance, "width": 31.0, "height": 71.0}
        for planner, (cost, memory, time) in measured.items():
            out.append(
                Observation(
                    instance_id=label,
                    group=label,
                    features=features,
                    planner=planner,
                    planner_version="paper",
                    status="found",
                    path_cost=cost,
                    memory_kb=memory,
                    solving_time_ms=time,
                )
            )
    return out


def test_paper_table_marks_the_one_wrong_pick() -> None:
    labels = [row[0] for row in TABLE_1]
    text = table1_markdown(
        paper_observations(),
        PaperSelector(),
        instances=labels,
        extra={"walls-6-25": {"walls": 6, "wall_length": 25}},
    )
    lines = text.splitlines()
    assert lines[2].startswith("| Algorithm | Number of walls |")
    body = [line for line in lines[4:] if not line.startswith("| *")]
    assert len(body) == 3 * len(TABLE_1)
    assert "| *walls-6-25: walls-6-25* | | | | | | | | |" in lines
    wrong = [line for line in body if "✗" in line]
    assert wrong == [
        "| arastar | - | - | - | 31x71 | 36.069 | 97.426 | 825.953 "
        "| **136.500** ✗ (best: rtaastar) |"
    ]
    # D* Lite is bold in the path cost and memory columns of every block.
    dstar = [line for line in body if line.startswith("| dstar_lite |")]
    assert len(dstar) == 6 and all(line.count("**") == 4 for line in dstar)
    assert "| 6 | 25 |" in next(line for line in body if "177.480" in line)

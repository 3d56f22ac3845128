"""``gridpilot navigate``: the JSON the issue names, every episode kind, clear errors."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "plugins" / "dynamic"))
from validator import check_episode

from gridpilot.plugins.formats import load_grid_file
from gridpilot.service.cli import main

ROWS = [
    "..........",
    "....#.....",
    "....#.....",
    "....#.....",
    "..........",
]
KEYS = {"moves", "traversed_cost", "optimal_cost", "total_planning_ms", "max_move_planning_ms",
        "replans", "expansions"}  # fmt: skip


@pytest.fixture()
def map_file(tmp_path: Path) -> Path:
    path = tmp_path / "room.txt"
    path.write_text("\n".join(ROWS) + "\n")
    return path


def navigate(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict]:  # type: ignore[type-arg]
    code = main(["navigate", *args, "--json"])
    return code, json.loads(capsys.readouterr().out)


@pytest.mark.parametrize(
    "extra",
    [["--unknown", "--sensor-radius", "1"], ["--changes", "1/2", "--wait-moves", "5"], []],
    ids=["unknown", "changes", "known"],
)
@pytest.mark.parametrize("planner", ["dstar_lite", "astar", "rtaastar", "lpastar"])
def test_navigate_json(capsys, map_file: Path, planner: str, extra: list[str]) -> None:  # type: ignore[no-untyped-def]
    code, reply = navigate(capsys, "--map", str(map_file), "--start", "0,2", "--goal", "9,2",
                           "--planner", planner, *extra)  # fmt: skip
    assert reply["planner"] == planner
    assert set(reply["metrics"]) >= KEYS
    assert reply["trajectory"][0] == [0, 2]
    blocked = load_grid_file(map_file).blocked
    check_episode(
        reply, np.asarray(blocked), (0, 2), (9, 2), changing=bool(extra and "--changes" in extra)
    )
    assert code == (0 if reply["status"] == "reached" else 1)


def test_navigate_events_and_priority(capsys, map_file: Path, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    events = tmp_path / "doors.txt"
    events.write_text("# a wall closes the gap below\n1 4 4 blocked\n1 4 0 blocked\n")
    where = ["--map", str(map_file), "--start", "0,2", "--goal", "9,2"]
    code, reply = navigate(capsys, *where, "--priority", "total_planning_time",
                           "--events", str(events))  # fmt: skip
    assert code == 1 and reply["status"] == "unreachable"
    assert reply["selection"]["priority"] == "total_planning_time"


def test_navigate_bad_input(capsys, map_file: Path, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "bad.txt"
    bad.write_text("1 2 x blocked\n")
    code = main(["navigate", "--map", str(map_file), "--start", "0,2", "--goal", "9,2",
                 "--planner", "astar", "--events", str(bad)])  # fmt: skip
    assert code == 2 and "line 1" in capsys.readouterr().err
    code = main(["navigate", "--map", str(map_file), "--start", "4,2", "--goal", "9,2",
                 "--planner", "astar", "--unknown"])  # fmt: skip
    assert code == 2 and "blocked" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["navigate", "--map", str(map_file), "--start", "0,2", "--goal", "9,2",
              "--planner", "astar", "--changes", "5"])  # fmt: skip
    assert "K/M" in capsys.readouterr().err

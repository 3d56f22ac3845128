"""``gridpilot plan --batch``, ``--selector paper`` and the first-run line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import gridpilot.service.compile_note as compile_note
from gridpilot.service.cli import main


@pytest.fixture
def rows_map(tmp_path: Path) -> Path:
    path = tmp_path / "room.txt"
    path.write_text("....\n.#..\n....\n")
    return path


def test_plan_batch_answers_each_query_and_a_bad_one_fails_alone(
    tmp_path: Path, rows_map: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    batch = tmp_path / "batch.json"
    queries = [
        {"start": {"x": 0, "y": 0}, "goal": {"x": 3, "y": 2}},
        {"start": {"x": 1, "y": 1}, "goal": {"x": 3, "y": 2}},  # (1, 1) is blocked
        {"start": {"x": 0, "y": 2}, "goal": {"x": 3, "y": 0}},
    ]
    batch.write_text(json.dumps({"queries": queries}))
    code = main(["plan", "--map", str(rows_map), "--batch", str(batch), "--json"])
    assert code == 1  # one query failed
    results = json.loads(capsys.readouterr().out)["results"]
    assert [r["status"] for r in results] == ["found", "error", "found"]
    assert "blocked" in results[1]["error"]
    assert results[0]["path"][0] == [0, 0] and results[0]["path"][-1] == [3, 2]
    # (1, 1) blocks both diagonals beside it (no corner cutting): 3 straight, 1 diagonal
    assert results[0]["metrics"]["path_cost"] == pytest.approx(3 + 2**0.5)


def test_plan_batch_bad_file_exits_2(
    tmp_path: Path, rows_map: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    batch = tmp_path / "batch.json"
    batch.write_text(json.dumps({"queries": [{"start": {"x": 0}}]}))
    assert main(["plan", "--map", str(rows_map), "--batch", str(batch)]) == 2
    assert "batch query 0" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("selector", "name"), [("paper", "paper"), ("default", "shipped-default")]
)
def test_plan_selector_is_named_in_the_reply(
    tmp_path: Path,
    rows_map: Path,
    capsys: pytest.CaptureFixture[str],
    selector: str,
    name: str,
) -> None:
    db = f"sqlite:///{tmp_path / 'none.sqlite3'}"  # absent: no calibration is active
    args = ["plan", "--map", str(rows_map), "--start", "0,0", "--goal", "3,2", "--json",
            "--priority", "solving_time", "--selector", selector, "--db", db]  # fmt: skip
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["selection"]["selector"] == name


def test_first_run_line_is_printed_before_compiling(
    rows_map: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(compile_note, "kernel_cache_is_cold", lambda: True)
    assert main(["plan", "--map", str(rows_map), "--start", "0,0", "--goal", "3,2"]) == 0
    err = capsys.readouterr().err
    assert "compiling planner kernels, first run on this machine, about" in err


def test_no_first_run_line_with_a_warm_cache(
    rows_map: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["plan", "--map", str(rows_map), "--start", "0,0", "--goal", "3,2"]) == 0
    assert not compile_note.kernel_cache_is_cold()
    assert "compiling planner kernels" not in capsys.readouterr().err

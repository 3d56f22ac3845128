"""``gridpilot calibrate`` and ``gridpilot calibrations`` on a database with known sweeps."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from testkit.calibration_data import add_sweep

from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.benchmarks.db.migrate import upgrade
from gridpilot.service.cli import main


@pytest.fixture
def url(tmp_path: Path) -> str:
    url = f"sqlite:///{tmp_path / 'cli.sqlite3'}"
    engine = make_engine(url)
    upgrade(engine)
    with make_session_factory(engine).begin() as session:
        add_sweep(session, times={"astar": 1.0, "dijkstra": 2.0})
        add_sweep(session, times={"astar": 3.0, "dijkstra": 2.0})
    engine.dispose()
    return url


def test_calibrate_evaluate_activate_and_list(
    url: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    report = tmp_path / "out" / "calibration.md"
    args = ["calibrate", "--db", url, "--sweeps", "1", "--evaluate", "--activate"]
    assert main([*args, "--report", str(report)]) == 0
    out = capsys.readouterr().out
    assert "calibration 1 (threshold, active) fitted on 16 results from sweeps 1\n" in out
    assert "solving_time: always astar" in out
    header = next(line for line in out.splitlines() if line.startswith("priority"))
    assert "gap closed" in header
    for selector in ("paper", "threshold", "tree", "sbs", "vbs"):
        assert any(line.split()[1:2] == [selector] for line in out.splitlines()[3:]), selector
    text = report.read_text(encoding="utf-8")
    assert "| Algorithm | Number of walls |" in text and "| solving_time | tree |" in text

    assert main(["calibrate", "--db", url, "--sweeps", "2", "--method", "tree", "--json"]) == 0
    second = json.loads(capsys.readouterr().out)
    assert second["id"] == 2 and second["method"] == "tree" and not second["active"]
    assert second["model"]["rules"]["solving_time"]["root"]["planner"] == "dijkstra"

    assert main(["calibrations", "--db", url]) == 0
    header, *lines = capsys.readouterr().out.splitlines()
    assert header.split() == ["id", "method", "sweeps", "created_at", "flags"]
    assert lines[0].split()[:3] == ["2", "tree", "2"] and "ACTIVE" not in lines[0]
    assert lines[1].split()[:3] == ["1", "threshold", "1"] and "ACTIVE" in lines[1]
    # Synthetic rows carry version "?", which no installed planner has: flagged stale.
    assert "STALE: astar, dijkstra" in lines[1]


def test_calibrate_without_results_fails_clearly(
    url: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["calibrate", "--db", url, "--sweeps", "9"]) == 2
    assert "no benchmark results in sweeps [9]" in capsys.readouterr().err


def test_plan_by_priority_uses_the_active_calibration(
    url: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    grid = tmp_path / "grid.txt"
    grid.write_text("........\n..##....\n........\n", encoding="ascii")
    plan = ["plan", "--map", str(grid), "--start", "0,0", "--goal", "7,2", "--no-memory"]
    by_priority = [*plan, "--priority", "solving_time", "--db", url]
    assert main([*by_priority, "--json"]) == 0
    shipped = json.loads(capsys.readouterr().out)
    assert shipped["selection"]["selector"] == "shipped-default"
    assert main([*by_priority, "--selector", "paper", "--json"]) == 0
    paper = json.loads(capsys.readouterr().out)
    assert paper["planner"] == "arastar" and paper["selection"]["selector"] == "paper"

    assert main(["calibrate", "--db", url, "--sweeps", "2", "--activate"]) == 0
    capsys.readouterr()
    assert main([*by_priority, "--json"]) == 0
    calibrated = json.loads(capsys.readouterr().out)
    assert calibrated["planner"] == "dijkstra" and calibrated["status"] == "found"
    assert calibrated["selection"]["selector"] == "calibration:1"
    assert main(by_priority) == 0
    out = capsys.readouterr().out
    assert "selected    dijkstra for solving_time by calibration:1" in out
    # A named planner is not second-guessed, and cannot be combined with a priority.
    assert main([*plan, "--planner", "astar", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["selection"]["method"] == "explicit"
    with pytest.raises(SystemExit):
        main([*by_priority, "--planner", "astar"])


def test_evaluate_stores_nothing_and_smoke_sweeps_are_left_out(
    url: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from testkit.calibration_data import add_sweep as add

    from gridpilot.benchmarks.db.results import SweepRecord

    engine = make_engine(url)
    with make_session_factory(engine).begin() as session:
        smoke = add(session, times={"astar": 5.0, "dijkstra": 1.0})
        session.get_one(SweepRecord, smoke).preset = "smoke"
    engine.dispose()
    assert main(["calibrate", "--db", url, "--evaluate"]) == 0
    out = capsys.readouterr().out
    assert "evaluated only, not stored" in out
    assert "from sweeps 1, 2 (smoke sweeps left out; name them with --sweeps)" in out
    assert main(["calibrations", "--db", url]) == 0
    assert "no calibrations stored" in capsys.readouterr().out
    assert main(["calibrate", "--db", url, "--evaluate", "--store"]) == 0
    assert "calibration 1 (threshold, inactive)" in capsys.readouterr().out

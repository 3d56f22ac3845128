"""Calibrations stored through ``benchmarks.calibration_store`` (SQLite and PostgreSQL)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy.orm import Session
from testkit.calibration_data import add_sweep

from gridpilot.benchmarks.calibration_store import (
    CalibrationNotFoundError,
    activate_calibration,
    active_selector,
    calibrate,
    calibration_summary,
    get_active_calibration,
    get_calibration,
    list_calibrations,
    load_observations,
    selector_for,
    stale_planners,
)
from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.benchmarks.db.migrate import upgrade
from gridpilot.selector import CalibrationModel, Priority
from gridpilot.selector.errors import CalibrationInputError
from gridpilot.selector.features import BASE_FEATURES

pytest_plugins = ["db_fixtures"]


@pytest.fixture
def session(database_url: str) -> Iterator[Session]:
    engine = make_engine(database_url)
    upgrade(engine)
    try:
        with make_session_factory(engine).begin() as s:
            yield s
    finally:
        engine.dispose()


def test_observations_carry_selector_features(session: Session) -> None:
    sweep = add_sweep(session, times={"astar": 1.0, "dijkstra": 2.0})
    obs = load_observations(session, sweep_ids=[sweep])
    assert len(obs) == 16
    assert {o.group for o in obs} == {f"family-{i}" for i in range(4)}
    assert all(set(o.features) == set(BASE_FEATURES) for o in obs)
    assert load_observations(session, sweep_ids=[sweep + 1]) == []


def test_fit_store_activate_exactly_one(session: Session) -> None:
    fast_astar = add_sweep(session, times={"astar": 1.0, "dijkstra": 2.0}, versions={"astar": "1"})
    fast_dijkstra = add_sweep(session, times={"astar": 3.0, "dijkstra": 2.0})
    assert get_active_calibration(session) is None
    first = calibrate(session, sweep_ids=[fast_astar], activate=True, evaluate=True)
    second = calibrate(session, sweep_ids=[fast_dijkstra], method="tree")
    assert first.record.sweeps == [fast_astar] and first.record.method == "threshold"
    assert first.record.active and not second.record.active
    assert first.record.scores is not None
    rows = first.record.scores["cross_validation"]
    assert {(r["selector"], r["priority"]) for r in rows} >= {("tree", "solving_time")}
    picks = {
        r.id: selector_for(r).decide({"sg_distance_euclidean": 9.0}, Priority.SOLVING_TIME)
        for r in list_calibrations(session)
    }
    assert picks[first.record.id].planner == "astar"
    assert picks[second.record.id].planner == "dijkstra"
    assert picks[second.record.id].selector == f"calibration:{second.record.id}"

    activate_calibration(session, calibration_id=second.record.id)
    active = get_active_calibration(session)
    assert active is not None and active.id == second.record.id
    assert [r.active for r in list_calibrations(session)].count(True) == 1
    # The stored JSON is the fitted model, exactly.
    stored = CalibrationModel.from_json(
        get_calibration(session, calibration_id=second.record.id).model
    )
    assert stored == second.model
    with pytest.raises(CalibrationNotFoundError):
        activate_calibration(session, calibration_id=999)


def test_stale_planner_versions_are_flagged(session: Session) -> None:
    sweep = add_sweep(session, times={"astar": 1.0, "gone": 2.0}, versions={"astar": "0.9"})
    record = calibrate(session, sweep_ids=[sweep], evaluate=False).record
    stale = stale_planners(record, installed={"astar": "1.0"})
    assert stale == {
        "astar": {"fitted": "0.9", "installed": "1.0"},
        "gone": {"fitted": "?", "installed": None},
    }
    summary = calibration_summary(record, installed={"astar": "0.9", "gone": "?"})
    assert summary["stale"] is False and summary["sweeps"] == [sweep]


def test_calibrate_without_results_says_so(session: Session) -> None:
    with pytest.raises(CalibrationInputError, match="no benchmark results"):
        calibrate(session, sweep_ids=[42])


def test_active_selector_reads_the_database_without_creating_one(tmp_path: Path) -> None:
    missing = tmp_path / "absent.sqlite3"
    assert active_selector(url=f"sqlite:///{missing}").name == "paper"
    assert not missing.exists()
    url = f"sqlite:///{tmp_path / 'db.sqlite3'}"
    engine = make_engine(url)
    upgrade(engine)
    with make_session_factory(engine).begin() as s:
        assert active_selector(url=url).name == "paper"
        sweep = add_sweep(s, times={"astar": 1.0, "dijkstra": 2.0})
        record = calibrate(s, sweep_ids=[sweep], evaluate=False, activate=True).record
    engine.dispose()
    assert active_selector(url=url).name == f"calibration:{record.id}"

"""The benchmark tables on both backends: migrations reach them, instances and
results are idempotent by key, calibrations keep exactly one active."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from sqlalchemy import inspect, select
from sqlalchemy.engine import Engine
from sqlalchemy.exc import IntegrityError

from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.benchmarks.db.migrate import upgrade
from gridpilot.benchmarks.db.results import (
    CalibrationRecord,
    InstanceRecord,
    SweepRecord,
    activate_calibration,
    active_calibration,
    done_keys,
    insert_result,
    list_calibrations,
    put_calibration,
    put_instance,
)
from gridpilot.benchmarks.errors import CalibrationNotFoundError
from gridpilot.benchmarks.generators import personalised_instance

pytest_plugins = ["db_fixtures"]


@pytest.fixture
def migrated(database_url: str) -> Iterator[Engine]:
    engine = make_engine(database_url)
    upgrade(engine)
    yield engine
    engine.dispose()


def test_migration_creates_the_benchmark_tables_and_downgrades(migrated: Engine) -> None:
    names = set(inspect(migrated).get_table_names())
    assert {"grids", "instances", "sweeps", "results", "calibrations"} <= names
    from alembic import command

    from gridpilot.benchmarks.db.migrate import alembic_config

    with migrated.begin() as conn:
        config = alembic_config()
        config.attributes["connection"] = conn
        command.downgrade(config, "0001")
    assert "results" not in set(inspect(migrated).get_table_names())
    upgrade(migrated)
    assert "results" in set(inspect(migrated).get_table_names())


def _row(sweep_id: int, instance_id: str, planner: str) -> dict[str, object]:
    return {
        "sweep_id": sweep_id, "instance_id": instance_id, "setting": "s", "planner": planner,
        "planner_version": "1", "params": {}, "params_hash": "h", "heuristic": "euclidean",
        "status": "found", "repeats": 1, "path_cost": 1.0,
    }  # fmt: skip


def test_instances_and_results_are_idempotent(migrated: Engine) -> None:
    factory = make_session_factory(migrated)
    inst = personalised_instance(3, 16)
    with factory.begin() as s:
        assert put_instance(s, instance=inst) == inst.key
        assert put_instance(s, instance=inst) == inst.key
        sweep = SweepRecord(preset="p", config={}, config_hash="c", provenance={})
        s.add(sweep)
        s.flush()
        sid = sweep.id
    with factory.begin() as s:
        rec = s.get(InstanceRecord, inst.key)
        assert rec is not None and (rec.walls, rec.wall_length, rec.group_key) == (
            3,
            16,
            "personalised",
        )
        assert insert_result(s, values=_row(sid, inst.key, "astar")) is True
        assert insert_result(s, values=_row(sid, inst.key, "astar")) is False  # same key
        assert insert_result(s, values=_row(sid, inst.key, "dijkstra")) is True
    with factory() as s:
        assert done_keys(s, sweep_id=sid) == {
            (inst.key, "astar", "h"),
            (inst.key, "dijkstra", "h"),
        }
    # The unique key holds in the schema itself, not only in insert_result.
    from gridpilot.benchmarks.db.results import ResultRecord

    with pytest.raises(IntegrityError), factory.begin() as s:
        s.add(ResultRecord(**_row(sid, inst.key, "astar")))
        s.flush()


def test_one_active_calibration(migrated: Engine) -> None:
    factory = make_session_factory(migrated)
    with factory.begin() as s:
        a = put_calibration(
            s, method="threshold", model={"D": 120}, sweeps=[1], planner_versions={"a": "1"},
            activate=True,
        )  # fmt: skip
        b = put_calibration(
            s, method="tree", model={"nodes": []}, sweeps=[1, 2], planner_versions={}
        )
        assert active_calibration(s) is a
        activate_calibration(s, calibration_id=b.id)
    with factory() as s:
        active = active_calibration(s)
        assert active is not None and active.method == "tree" and active.model == {"nodes": []}
        assert [c.method for c in list_calibrations(s)] == ["threshold", "tree"]
        assert len(list(s.scalars(select(CalibrationRecord).where(CalibrationRecord.active)))) == 1
        with pytest.raises(CalibrationNotFoundError):
            activate_calibration(s, calibration_id=999)

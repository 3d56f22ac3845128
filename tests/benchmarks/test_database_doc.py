"""docs/database.md stays true: its tables and columns are the schema's, and each of
its SQL examples runs on SQLite and PostgreSQL against a real sweep's rows."""

from __future__ import annotations

import re
from pathlib import Path

from sqlalchemy import inspect, text
from testkit.sweeps import sweep_into

from gridpilot.benchmarks.db import make_engine
from gridpilot.benchmarks.db.base import Base
from gridpilot.benchmarks.executors import LocalExecutor

pytest_plugins = ["db_fixtures"]

DOC = Path(__file__).resolve().parents[2] / "docs" / "database.md"


def _examples() -> list[str]:
    return re.findall(r"```sql\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)


def test_every_table_and_column_is_documented() -> None:
    doc = DOC.read_text(encoding="utf-8")
    for table in Base.metadata.sorted_tables:
        assert f"### `{table.name}`" in doc, table.name
        for column in table.columns:
            # Grouped rows name the rest of a family by suffix (`_std`, `_min`, ...).
            name = column.name
            suffix = name.rsplit("_", 1)[-1]
            assert f"`{name}`" in doc or f"`_{suffix}`" in doc, f"{table.name}.{name}"


def test_the_examples_run_against_a_sweep(database_url: str) -> None:
    sweep_into(database_url, LocalExecutor(1), preset="smoke", planners=["astar", "dijkstra"])
    examples = _examples()
    assert len(examples) >= 4
    engine = make_engine(database_url)
    try:
        assert "results_view" in inspect(engine).get_view_names()
        with engine.connect() as conn:
            view_rows = conn.execute(text("SELECT COUNT(*) FROM results_view")).scalar_one()
            assert view_rows == conn.execute(text("SELECT COUNT(*) FROM results")).scalar_one()
            for sql in examples:
                rows = conn.execute(text(sql)).fetchall()
                assert rows or "status <> 'found'" in sql, sql
    finally:
        engine.dispose()

"""The database foundation: engines, the grids store and the migrations."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from sqlalchemy import inspect, text
from sqlalchemy.engine import Engine

from gridpilot.benchmarks.db import (
    Base,
    count_grids,
    default_database_url,
    delete_grid,
    get_grid,
    list_grids,
    make_engine,
    make_session_factory,
    put_grid,
    to_grid,
)
from gridpilot.benchmarks.db.migrate import current_revision, head_revision, is_at_head, upgrade
from gridpilot.plugins.grid import Grid

# Fixtures live in a named module, not a conftest.py: a second module called
# ``conftest`` would shadow the root one that other tests import from.
pytest_plugins = ["db_fixtures"]


@pytest.fixture
def engine(database_url: str) -> Iterator[Engine]:
    engine = make_engine(database_url)
    yield engine
    engine.dispose()


@pytest.fixture
def migrated(engine: Engine) -> Engine:
    upgrade(engine)
    return engine


def random_grid(width: int, height: int, seed: int, density: float = 0.3) -> Grid:
    rng = np.random.default_rng(seed)
    return Grid(rng.random((height, width)) < density)


def test_default_url_is_sqlite_file_in_working_directory(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("GRIDPILOT_DATABASE_URL", raising=False)
    assert default_database_url() == "sqlite:///gridpilot.sqlite3"
    monkeypatch.setenv("GRIDPILOT_DATABASE_URL", "postgresql+psycopg://u@h/db")
    assert default_database_url() == "postgresql+psycopg://u@h/db"


def test_bare_postgresql_url_uses_psycopg3() -> None:
    engine = make_engine("postgresql://user@localhost/gridpilot")
    assert engine.dialect.driver == "psycopg"


def test_sqlite_engine_pragmas(tmp_path: Path) -> None:
    engine = make_engine(f"sqlite:///{tmp_path / 'p.sqlite3'}")
    with engine.connect() as conn:
        assert conn.execute(text("PRAGMA foreign_keys")).scalar() == 1
        assert conn.execute(text("PRAGMA journal_mode")).scalar() == "wal"
        assert conn.execute(text("PRAGMA busy_timeout")).scalar() == 30000
    engine.dispose()


def test_empty_database_migrates_to_head_and_matches_models(engine: Engine) -> None:
    assert current_revision(engine) is None
    assert not is_at_head(engine)
    upgrade(engine)
    assert head_revision() is not None
    assert current_revision(engine) == head_revision()
    assert is_at_head(engine)
    with engine.connect() as conn:
        diff = compare_metadata(
            MigrationContext.configure(conn, opts={"compare_type": True}), Base.metadata
        )
    assert diff == []
    assert set(Base.metadata.tables) <= set(inspect(engine).get_table_names())
    upgrade(engine)  # at head already: a no-op
    assert is_at_head(engine)


def test_upgrade_accepts_a_url(database_url: str) -> None:
    upgrade(database_url)
    engine = make_engine(database_url)
    assert is_at_head(engine)
    engine.dispose()


def test_put_grid_is_content_addressed_and_idempotent(migrated: Engine) -> None:
    sessions = make_session_factory(migrated)
    grid = random_grid(37, 23, seed=1)  # 851 cells: not a multiple of 8
    with sessions.begin() as session:
        first = put_grid(session, grid=grid, source="generator")
        assert first.id == grid.content_hash
        assert (first.width, first.height, first.cells) == (37, 23, 851)
        assert first.density == pytest.approx(grid.density)
    with sessions.begin() as session:
        again = put_grid(session, grid=Grid(grid.blocked.copy()), name="later name")
        assert again.id == first.id
        assert again.source == "generator"  # the first write wins
        assert again.name == "later name"  # filled in where there was none
        assert count_grids(session) == 1
    with sessions() as session:
        record = get_grid(session, grid_id=grid.content_hash)
        assert record is not None
        back = to_grid(record)
        assert back == grid
        assert np.array_equal(back.blocked, grid.blocked)


def test_list_and_delete(migrated: Engine) -> None:
    sessions = make_session_factory(migrated)
    grids = [random_grid(10 + i, 5, seed=i) for i in range(5)]
    with sessions.begin() as session:
        for i, grid in enumerate(grids):
            put_grid(session, grid=grid, name=f"g{i}")
    with sessions() as session:
        page = list_grids(session, offset=1, limit=2)
        assert len(page) == 2
        everything = list_grids(session, limit=100, with_data=True)
        assert {r.id for r in everything} == {g.content_hash for g in grids}
        assert {to_grid(r) for r in everything} == set(grids)
    with sessions.begin() as session:
        assert delete_grid(session, grid_id=grids[0].content_hash)
        assert not delete_grid(session, grid_id=grids[0].content_hash)
        assert get_grid(session, grid_id=grids[0].content_hash) is None
        assert count_grids(session) == 4

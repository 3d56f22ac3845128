"""Database fixtures: a fresh SQLite file, and a fresh PostgreSQL database when
``GRIDPILOT_TEST_POSTGRES_URL`` names a server (skipped otherwise, a failure when
``GRIDPILOT_REQUIRE_POSTGRES=1``).

Load with ``pytest_plugins = ["db_fixtures"]`` in a test module: a ``conftest.py``
here would shadow the root one that other tests import from."""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy import text
from sqlalchemy.engine import make_url

from gridpilot.benchmarks.db import make_engine

POSTGRES_ENV = "GRIDPILOT_TEST_POSTGRES_URL"


def _fresh_postgres_database() -> Iterator[str]:
    server = os.environ.get(POSTGRES_ENV, "").strip()
    if not server:
        message = f"{POSTGRES_ENV} is not set: no PostgreSQL server to test against"
        if os.environ.get("GRIDPILOT_REQUIRE_POSTGRES") == "1":
            pytest.fail(message)
        pytest.skip(message)
    name = f"gridpilot_test_{uuid.uuid4().hex[:12]}"
    admin = make_engine(server, isolation_level="AUTOCOMMIT")
    try:
        with admin.connect() as conn:
            conn.execute(text(f'CREATE DATABASE "{name}"'))
        yield make_url(server).set(database=name).render_as_string(hide_password=False)
        with admin.connect() as conn:
            conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
    finally:
        admin.dispose()


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    """URL of an empty database on each backend."""
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path / 'test.sqlite3'}"
    else:
        yield from _fresh_postgres_database()

"""Database foundation: the declarative base, engines and sessions.

SQLite (a file in the working directory) is the default; PostgreSQL works through
the same URL setting with psycopg v3 (``postgresql+psycopg://user@host/db``). The
schema is owned by the Alembic migrations in ``migrations/`` (see
:mod:`gridpilot.benchmarks.db.migrate`); the models here are what those migrations must match.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import MetaData, event
from sqlalchemy.engine import URL, Engine, make_url
from sqlalchemy.orm import DeclarativeBase, Session, sessionmaker
from sqlalchemy.pool import StaticPool

from gridpilot.benchmarks.database_url import (
    DATABASE_URL_ENV,
    DEFAULT_SQLITE_FILE,
    default_database_url,
)

__all__ = [
    "DATABASE_URL_ENV",
    "DEFAULT_SQLITE_FILE",
    "Base",
    "default_database_url",
    "make_engine",
    "make_session_factory",
    "utc_iso",
    "utcnow",
]

#: Constraint names are spelled out so that migrations can drop or alter them by
#: name on every backend (SQLite batch mode needs names to recreate tables).
NAMING_CONVENTION = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


class Base(DeclarativeBase):
    """Base of every gridpilot table (grids here; instances, sweeps, results later)."""

    metadata = MetaData(naming_convention=NAMING_CONVENTION)


def utcnow() -> datetime:
    """Timezone-aware now, for ``created_at`` columns."""
    return datetime.now(UTC)


def utc_iso(moment: datetime | None) -> str | None:
    """ISO 8601 with its offset; SQLite hands stored UTC times back without one."""
    if moment is None:
        return None
    return (moment if moment.tzinfo is not None else moment.replace(tzinfo=UTC)).isoformat()


def _normalise(url: str | URL) -> URL:
    parsed = make_url(url)
    # A bare "postgresql://" would pick psycopg2, which is not a dependency.
    if parsed.drivername in {"postgresql", "postgres"}:
        parsed = parsed.set(drivername="postgresql+psycopg")
    return parsed


def _sqlite_pragmas(dbapi_connection: Any, _record: Any) -> None:
    cursor = dbapi_connection.cursor()
    try:
        cursor.execute("PRAGMA foreign_keys=ON")
        cursor.execute("PRAGMA busy_timeout=30000")
        # WAL lets readers (the service) run while one writer (a sweep) commits.
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=NORMAL")
    finally:
        cursor.close()


def make_engine(url: str | URL | None = None, **kwargs: Any) -> Engine:
    """An engine for ``url`` (default :func:`default_database_url`).

    SQLite connections get foreign keys on, WAL journaling and a 30 s busy
    timeout; an in-memory SQLite database shares one connection so that every
    session sees the same data.
    """
    from sqlalchemy import create_engine

    parsed = _normalise(url if url is not None else default_database_url())
    if parsed.get_backend_name() == "sqlite":
        memory = parsed.database in (None, "", ":memory:")
        if memory:
            kwargs.setdefault("poolclass", StaticPool)
            kwargs.setdefault("connect_args", {"check_same_thread": False})
        else:
            kwargs.setdefault("connect_args", {"timeout": 30})
        engine = create_engine(parsed, **kwargs)
        event.listen(engine, "connect", _sqlite_pragmas)
        return engine
    kwargs.setdefault("pool_pre_ping", True)
    return create_engine(parsed, **kwargs)


def make_session_factory(engine: Engine) -> sessionmaker[Session]:
    """Sessions bound to ``engine``; objects stay readable after commit."""
    return sessionmaker(bind=engine, expire_on_commit=False)

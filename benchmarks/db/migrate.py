"""Apply and inspect the Alembic migrations programmatically.

The script location is the installed ``gridpilot.migrations`` package, found as a
folder (never imported here: the migrations import the models of this package), so
this works from any working directory and from a wheel, with no ``alembic.ini``.
"""

from __future__ import annotations

import importlib.util

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy.engine import URL, Engine

from gridpilot.benchmarks.db.base import make_engine

__all__ = ["alembic_config", "current_revision", "head_revision", "is_at_head", "upgrade"]


def _script_location() -> str:
    spec = importlib.util.find_spec("gridpilot.migrations")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("gridpilot.migrations is not installed")
    return str(next(iter(spec.submodule_search_locations)))


def alembic_config(url: str | None = None) -> Config:
    """An Alembic config pointing at the installed migrations (and ``url``, if given)."""
    config = Config()
    config.set_main_option("script_location", _script_location())
    if url is not None:
        # ConfigParser interpolates '%', which URL-encoded passwords contain.
        config.set_main_option("sqlalchemy.url", url.replace("%", "%%"))
    return config


def upgrade(url_or_engine: str | URL | Engine, revision: str = "head") -> None:
    """Migrate the database to ``revision`` (default: the newest)."""
    owned = not isinstance(url_or_engine, Engine)
    engine = make_engine(url_or_engine) if not isinstance(url_or_engine, Engine) else url_or_engine
    try:
        with engine.begin() as connection:
            config = alembic_config()
            config.attributes["connection"] = connection
            command.upgrade(config, revision)
    finally:
        if owned:
            engine.dispose()


def current_revision(engine: Engine) -> str | None:
    """The revision the database is at, ``None`` for an unmigrated database."""
    with engine.connect() as connection:
        return MigrationContext.configure(connection).get_current_revision()


def head_revision() -> str | None:
    """The newest revision shipped with this version of gridpilot."""
    return ScriptDirectory.from_config(alembic_config()).get_current_head()


def is_at_head(engine: Engine) -> bool:
    """Whether the database is migrated to :func:`head_revision`."""
    return current_revision(engine) == head_revision()

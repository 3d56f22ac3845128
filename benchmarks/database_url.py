"""The database URL setting and its default, apart from the database code, so that
reading settings (``gridpilot serve`` does, before anything else) imports no
SQLAlchemy."""

from __future__ import annotations

import os

__all__ = ["DATABASE_URL_ENV", "DEFAULT_SQLITE_FILE", "default_database_url"]

DATABASE_URL_ENV = "GRIDPILOT_DATABASE_URL"
DEFAULT_SQLITE_FILE = "gridpilot.sqlite3"


def default_database_url() -> str:
    """``GRIDPILOT_DATABASE_URL`` if set, else a SQLite file in the working directory."""
    url = os.environ.get(DATABASE_URL_ENV, "").strip()
    if url:
        return url
    return f"sqlite:///{DEFAULT_SQLITE_FILE}"

"""gridpilot's database: SQLAlchemy 2.0 models, store functions and migrations.

Import the models through this package so that every table is registered on
:data:`Base.metadata` (the migrations compare against it).
"""

from gridpilot.benchmarks.db.base import (
    DATABASE_URL_ENV,
    Base,
    default_database_url,
    make_engine,
    make_session_factory,
)
from gridpilot.benchmarks.db.grids import (
    GridRecord,
    count_grids,
    delete_grid,
    get_grid,
    list_grids,
    put_grid,
    to_grid,
)

__all__ = [
    "DATABASE_URL_ENV",
    "Base",
    "GridRecord",
    "count_grids",
    "default_database_url",
    "delete_grid",
    "get_grid",
    "list_grids",
    "make_engine",
    "make_session_factory",
    "put_grid",
    "to_grid",
]

# The benchmark tables register on Base.metadata when this package is imported, so
# the migrations (and their models-match test) see them.
from gridpilot.benchmarks.db import episodes as episodes
from gridpilot.benchmarks.db import results as results

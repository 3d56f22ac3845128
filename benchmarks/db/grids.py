"""The content-addressed ``grids`` table and its store functions.

A row's id is the grid's SHA-256 :attr:`gridpilot.plugins.grid.Grid.content_hash`, so the same
cells always get the same id and storing a grid twice is a no-op. The cells are kept
bit-packed (row-major, most significant bit first, 1 = blocked), exactly as
:meth:`gridpilot.plugins.grid.Grid.to_bits` encodes them. The service's stored maps and the
benchmark instances' grids are rows of this one table.

Store functions take the session and keyword arguments only; they flush but never
commit, so the caller owns the transaction.
"""

from __future__ import annotations

from datetime import datetime

import numpy as np
from sqlalchemy import DateTime, Float, Integer, LargeBinary, String, func, select
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Mapped, Session, defer, mapped_column

from gridpilot.benchmarks.db.base import Base, utcnow
from gridpilot.plugins.grid import Grid

__all__ = [
    "SOURCES",
    "GridRecord",
    "count_grids",
    "delete_grid",
    "get_grid",
    "list_grids",
    "put_grid",
    "to_grid",
]

#: Where a stored grid came from (free text in the column; these are the ones used).
SOURCES = ("upload", "movingai", "generator", "paper")


class GridRecord(Base):
    """One stored grid; ``id`` is its SHA-256 content hash."""

    __tablename__ = "grids"

    id: Mapped[str] = mapped_column(String(64), primary_key=True)
    width: Mapped[int] = mapped_column(Integer)
    height: Mapped[int] = mapped_column(Integer)
    cells: Mapped[int] = mapped_column(Integer)
    density: Mapped[float] = mapped_column(Float)
    data: Mapped[bytes] = mapped_column(LargeBinary)
    name: Mapped[str | None] = mapped_column(String(255), default=None)
    source: Mapped[str] = mapped_column(String(32), default="upload")
    created_at: Mapped[datetime] = mapped_column(
        DateTime(timezone=True), default=utcnow, index=True
    )

    def __repr__(self) -> str:
        return f"GridRecord({self.id[:12]}, {self.width}x{self.height}, source={self.source!r})"


def put_grid(
    session: Session, *, grid: Grid, name: str | None = None, source: str = "upload"
) -> GridRecord:
    """Store ``grid`` (idempotent: the same content returns the existing row).

    A name given for a row stored earlier without one is filled in; an existing
    name is kept. Concurrent writers of the same grid are safe: the insert is an
    ``ON CONFLICT DO NOTHING`` on SQLite and PostgreSQL.
    """
    values = {
        "id": grid.content_hash,
        "width": grid.width,
        "height": grid.height,
        "cells": grid.cells,
        "density": grid.density,
        "data": np.packbits(grid.blocked, axis=None).tobytes(),
        "name": name,
        "source": source,
        "created_at": utcnow(),
    }
    dialect = session.get_bind().dialect.name
    if dialect == "sqlite":
        session.execute(sqlite.insert(GridRecord).values(values).on_conflict_do_nothing())
    elif dialect == "postgresql":
        session.execute(postgresql.insert(GridRecord).values(values).on_conflict_do_nothing())
    elif session.get(GridRecord, grid.content_hash) is None:
        session.add(GridRecord(**values))
    session.flush()
    record = session.get(GridRecord, grid.content_hash, populate_existing=True)
    assert record is not None
    if name is not None and record.name is None:
        record.name = name
        session.flush()
    return record


def get_grid(session: Session, *, grid_id: str) -> GridRecord | None:
    """The row with this id, or ``None``."""
    return session.get(GridRecord, grid_id)


def list_grids(
    session: Session, *, offset: int = 0, limit: int = 100, with_data: bool = False
) -> list[GridRecord]:
    """A page of rows, oldest first; ``data`` is left unloaded unless ``with_data``."""
    stmt = select(GridRecord).order_by(GridRecord.created_at, GridRecord.id)
    if not with_data:
        stmt = stmt.options(defer(GridRecord.data))
    return list(session.scalars(stmt.offset(offset).limit(limit)))


def count_grids(session: Session) -> int:
    """How many grids are stored."""
    return int(session.scalar(select(func.count()).select_from(GridRecord)) or 0)


def delete_grid(session: Session, *, grid_id: str) -> bool:
    """Delete the row; ``True`` if it existed."""
    record = session.get(GridRecord, grid_id)
    if record is None:
        return False
    session.delete(record)
    session.flush()
    return True


def to_grid(record: GridRecord) -> Grid:
    """The :class:`Grid` a row holds."""
    n = record.width * record.height
    flat = np.unpackbits(np.frombuffer(record.data, dtype=np.uint8), count=n)
    return Grid(flat.reshape(record.height, record.width).astype(np.bool_))

"""Who stored a map: the ``map_owners`` table, apart from the benchmark's references.

Grid ids are content hashes, so a user's upload and a benchmark instance can be the
same ``grids`` row. The upload is a ``map_owners`` row (the uploading key's id and
the packed size, for quotas); benchmark instances refer to the grid itself.
Deleting an upload removes its owner row, and the grid row too unless benchmark
instances still refer to it. A stored map is a grid with an owner row, or a grid
the benchmarks stored (source other than ``upload``).

Store functions take the session and keyword arguments only; they flush but never
commit, so the caller owns the transaction.
"""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import DateTime, ForeignKey, Integer, String, exists, func, or_, select
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Mapped, Session, defer, mapped_column

from gridpilot.benchmarks.db.base import Base, utcnow
from gridpilot.benchmarks.db.grids import GridRecord
from gridpilot.benchmarks.db.results import InstanceRecord

__all__ = [
    "MapOwnerRecord",
    "count_maps",
    "get_map",
    "grid_in_use",
    "list_maps",
    "owner_of",
    "owner_usage",
    "record_owner",
    "remove_map",
]


class MapOwnerRecord(Base):
    """The upload of one grid: which key stored it, and its packed size."""

    __tablename__ = "map_owners"

    grid_id: Mapped[str] = mapped_column(
        ForeignKey("grids.id", ondelete="CASCADE"), primary_key=True
    )
    owner: Mapped[str] = mapped_column(String(64), index=True)
    bytes: Mapped[int] = mapped_column(Integer)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


def _visible() -> object:
    has_owner = exists().where(MapOwnerRecord.grid_id == GridRecord.id)
    return or_(has_owner, GridRecord.source != "upload")


def record_owner(session: Session, *, grid_id: str, owner: str, nbytes: int) -> str:
    """Record ``owner`` as the uploader unless the grid has one; returns the owner."""
    values = {"grid_id": grid_id, "owner": owner, "bytes": nbytes, "created_at": utcnow()}
    dialect = session.get_bind().dialect.name
    if dialect == "sqlite":
        session.execute(sqlite.insert(MapOwnerRecord).values(values).on_conflict_do_nothing())
    elif dialect == "postgresql":
        session.execute(postgresql.insert(MapOwnerRecord).values(values).on_conflict_do_nothing())
    elif session.get(MapOwnerRecord, grid_id) is None:
        session.add(MapOwnerRecord(**values))
    session.flush()
    found = owner_of(session, grid_id=grid_id)
    assert found is not None
    return found


def owner_of(session: Session, *, grid_id: str) -> str | None:
    """The key id that uploaded the grid (``None``: no upload, a benchmark grid)."""
    return session.scalar(select(MapOwnerRecord.owner).where(MapOwnerRecord.grid_id == grid_id))


def owner_usage(session: Session, *, owner: str) -> tuple[int, int]:
    """Maps stored by ``owner`` and their packed bytes."""
    row = session.execute(
        select(func.count(), func.coalesce(func.sum(MapOwnerRecord.bytes), 0)).where(
            MapOwnerRecord.owner == owner
        )
    ).one()
    return int(row[0]), int(row[1])


def get_map(session: Session, *, grid_id: str) -> GridRecord | None:
    """The stored map with this id (a grid nobody uploaded and no benchmark stored is not
    one: its upload was deleted while benchmark rows kept the grid)."""
    stmt = select(GridRecord).where(GridRecord.id == grid_id, _visible())  # type: ignore[arg-type]
    return session.scalars(stmt.execution_options(populate_existing=True)).first()


def list_maps(session: Session, *, offset: int = 0, limit: int = 100) -> list[GridRecord]:
    """A page of stored maps (cells unloaded), oldest first."""
    stmt = (
        select(GridRecord)
        .where(_visible())  # type: ignore[arg-type]
        .order_by(GridRecord.created_at, GridRecord.id)
        .options(defer(GridRecord.data))
    )
    return list(session.scalars(stmt.offset(offset).limit(limit)))


def count_maps(session: Session) -> int:
    """How many stored maps there are."""
    stmt = select(func.count()).select_from(GridRecord).where(_visible())  # type: ignore[arg-type]
    return int(session.scalar(stmt) or 0)


def grid_in_use(session: Session, *, grid_id: str) -> bool:
    """Whether benchmark instances refer to the grid."""
    return bool(session.scalar(select(exists().where(InstanceRecord.grid_id == grid_id))))


def remove_map(session: Session, *, grid_id: str) -> None:
    """Delete the upload, and the grid unless benchmark instances refer to it."""
    record = session.get(MapOwnerRecord, grid_id)
    if record is not None:
        session.delete(record)
        session.flush()
    if not grid_in_use(session, grid_id=grid_id):
        grid = session.get(GridRecord, grid_id)
        if grid is not None:
            session.delete(grid)
            session.flush()

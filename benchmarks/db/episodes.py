"""The ``episodes`` table: one planner on one navigation case of a dynamic sweep.

Unique on ``(preset, case_key, planner)``, so a resumed sweep never writes a row
twice (:func:`insert_episode` ignores a row already there and reports it). Store
functions take the session and keyword arguments; they flush, never commit.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import JSON, BigInteger, DateTime, Float, Integer, String, UniqueConstraint, select
from sqlalchemy.orm import Mapped, Session, mapped_column

from gridpilot.benchmarks.db.base import Base, utcnow
from gridpilot.benchmarks.db.results import _insert_ignore

__all__ = [
    "EPISODE_COLUMNS",
    "EpisodeRecord",
    "done_episode_keys",
    "insert_episode",
    "list_episodes",
]


class EpisodeRecord(Base):
    """One navigation episode's outcome and metrics."""

    __tablename__ = "episodes"
    __table_args__ = (UniqueConstraint("preset", "case_key", "planner"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    preset: Mapped[str] = mapped_column(String(64), index=True)
    case_key: Mapped[str] = mapped_column(String(64))
    group: Mapped[str] = mapped_column(String(128))  #: map name or random size
    setting: Mapped[dict[str, Any]] = mapped_column(JSON)  #: kind, radius, density, k, m, ...
    planner: Mapped[str] = mapped_column(String(64), index=True)
    status: Mapped[str] = mapped_column(String(32))
    moves: Mapped[int] = mapped_column(Integer)
    traversed_cost: Mapped[float] = mapped_column(Float)
    optimal_cost: Mapped[float | None] = mapped_column(Float, default=None)
    cost_ratio: Mapped[float | None] = mapped_column(Float, default=None)
    total_planning_ms: Mapped[float] = mapped_column(Float)
    max_move_planning_ms: Mapped[float] = mapped_column(Float)
    max_later_move_ms: Mapped[float] = mapped_column(Float)  #: moves after the first
    first_move_ms: Mapped[float | None] = mapped_column(Float, default=None)  #: the first
    p95_move_planning_ms: Mapped[float] = mapped_column(Float)
    replans: Mapped[int] = mapped_column(Integer)
    expansions: Mapped[int] = mapped_column(BigInteger)
    wall_time_s: Mapped[float] = mapped_column(Float)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


#: The columns a row dict carries (everything but the id and the timestamp).
EPISODE_COLUMNS = tuple(
    c.name for c in EpisodeRecord.__table__.columns if c.name not in ("id", "created_at")
)


def insert_episode(session: Session, *, values: dict[str, Any]) -> bool:
    """Store one episode row; ``False`` when the sweep had it already."""
    return _insert_ignore(session, EpisodeRecord, {k: values[k] for k in EPISODE_COLUMNS})


def done_episode_keys(session: Session, *, preset: str) -> set[tuple[str, str]]:
    """``(case_key, planner)`` of every row of ``preset`` (what a resumed sweep skips)."""
    rows = session.execute(
        select(EpisodeRecord.case_key, EpisodeRecord.planner).where(EpisodeRecord.preset == preset)
    )
    return {(str(a), str(b)) for a, b in rows}


def list_episodes(
    session: Session, *, preset: str | None = None, planner: str | None = None
) -> list[dict[str, Any]]:
    """Episode rows as dicts, optionally of one preset and one planner."""
    query = select(EpisodeRecord).order_by(EpisodeRecord.id)
    if preset is not None:
        query = query.where(EpisodeRecord.preset == preset)
    if planner is not None:
        query = query.where(EpisodeRecord.planner == planner)
    return [{c: getattr(r, c) for c in ("id", *EPISODE_COLUMNS)} for r in session.scalars(query)]

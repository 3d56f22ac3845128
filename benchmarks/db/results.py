"""Benchmark tables: instances, sweeps, results and calibrations, with store functions.

* ``instances``: one benchmark problem, keyed by
  :attr:`gridpilot.benchmarks.generators.Instance.key` (a content address), its grid
  a row of the content-addressed ``grids`` table.
* ``sweeps``: one run of a preset with its configuration and provenance.
* ``results``: one planner on one instance in one sweep, unique on
  ``(sweep_id, instance_id, planner, params_hash)`` so a resumed sweep can never
  write a row twice. Failures and ``no_path`` are rows too (``status``, ``error``).
* ``calibrations``: fitted selectors (written by the selector's calibration code).

Store functions take the session and keyword arguments; they flush, never commit.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import (
    JSON,
    BigInteger,
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    String,
    Text,
    UniqueConstraint,
    select,
)
from sqlalchemy import inspect as sa_inspect
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Mapped, Session, mapped_column

from gridpilot.benchmarks.db.base import Base, utcnow
from gridpilot.benchmarks.db.grids import put_grid
from gridpilot.benchmarks.errors import CalibrationNotFoundError
from gridpilot.benchmarks.generators import Instance

__all__ = [
    "RESULT_METRICS",
    "STATUSES",
    "CalibrationRecord",
    "InstanceRecord",
    "ResultRecord",
    "SweepRecord",
    "activate_calibration",
    "active_calibration",
    "done_keys",
    "insert_result",
    "list_calibrations",
    "put_calibration",
    "put_instance",
]

#: Outcomes a result row can record: the planner's statuses and the runner's failures.
STATUSES = ("found", "no_path", "budget_exhausted", "fault", "error", "timeout")
#: Numeric result columns a query may aggregate (units in the names).
RESULT_METRICS = (
    "solving_time_ms",
    "solving_time_ms_mean",
    "solving_time_ms_std",
    "solving_time_ms_min",
    "solving_time_ms_max",
    "memory_kb",
    "path_cost",
    "path_length",
    "suboptimality",
    "expansions",
    "generated",
    "touched",
    "peak_open",
    "lookahead_iterations",
    "replans",
)


class InstanceRecord(Base):
    """A benchmark problem: grid, endpoints, generator inputs and features."""

    __tablename__ = "instances"

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    grid_id: Mapped[str] = mapped_column(ForeignKey("grids.id"), index=True)
    generator: Mapped[str] = mapped_column(String(32))
    params: Mapped[dict[str, Any]] = mapped_column(JSON)
    seed: Mapped[int | None] = mapped_column(BigInteger, default=None)
    start_x: Mapped[int] = mapped_column(Integer)
    start_y: Mapped[int] = mapped_column(Integer)
    goal_x: Mapped[int] = mapped_column(Integer)
    goal_y: Mapped[int] = mapped_column(Integer)
    movement: Mapped[str] = mapped_column(String(32))
    width: Mapped[int] = mapped_column(Integer)
    height: Mapped[int] = mapped_column(Integer)
    density: Mapped[float] = mapped_column(Float)
    sg_euclidean: Mapped[float] = mapped_column(Float)
    sg_octile: Mapped[float] = mapped_column(Float)
    walls: Mapped[int | None] = mapped_column(Integer, default=None)
    wall_length: Mapped[int | None] = mapped_column(Integer, default=None)
    optimal_cost: Mapped[float | None] = mapped_column(Float, default=None)
    group_key: Mapped[str] = mapped_column(String(255), index=True)
    features: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class SweepRecord(Base):
    """One run of a preset: configuration, provenance and progress."""

    __tablename__ = "sweeps"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    preset: Mapped[str] = mapped_column(String(64), index=True)
    config: Mapped[dict[str, Any]] = mapped_column(JSON)
    config_hash: Mapped[str] = mapped_column(String(64), index=True)
    provenance: Mapped[dict[str, Any]] = mapped_column(JSON)
    status: Mapped[str] = mapped_column(String(16), default="running")
    planned: Mapped[int] = mapped_column(Integer, default=0)
    started_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    finished_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True), default=None)


class ResultRecord(Base):
    """One planner on one instance in one sweep: every metric, or the failure."""

    __tablename__ = "results"
    __table_args__ = (UniqueConstraint("sweep_id", "instance_id", "planner", "params_hash"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    sweep_id: Mapped[int] = mapped_column(ForeignKey("sweeps.id", ondelete="CASCADE"), index=True)
    instance_id: Mapped[str] = mapped_column(ForeignKey("instances.id"), index=True)
    setting: Mapped[str] = mapped_column(String(64))
    planner: Mapped[str] = mapped_column(String(64), index=True)
    planner_version: Mapped[str] = mapped_column(String(64))
    params: Mapped[dict[str, Any]] = mapped_column(JSON)
    params_hash: Mapped[str] = mapped_column(String(64))
    heuristic: Mapped[str] = mapped_column(String(32))
    status: Mapped[str] = mapped_column(String(32), index=True)
    error: Mapped[str | None] = mapped_column(Text, default=None)
    repeats: Mapped[int] = mapped_column(Integer, default=0)
    solving_time_ms: Mapped[float | None] = mapped_column(Float, default=None)  #: median
    solving_time_ms_mean: Mapped[float | None] = mapped_column(Float, default=None)
    solving_time_ms_std: Mapped[float | None] = mapped_column(Float, default=None)
    solving_time_ms_min: Mapped[float | None] = mapped_column(Float, default=None)
    solving_time_ms_max: Mapped[float | None] = mapped_column(Float, default=None)
    memory_kb: Mapped[float | None] = mapped_column(Float, default=None)
    path_cost: Mapped[float | None] = mapped_column(Float, default=None)
    path_length: Mapped[int | None] = mapped_column(Integer, default=None)
    optimal_cost: Mapped[float | None] = mapped_column(Float, default=None)
    suboptimality: Mapped[float | None] = mapped_column(Float, default=None)
    expansions: Mapped[int | None] = mapped_column(BigInteger, default=None)
    generated: Mapped[int | None] = mapped_column(BigInteger, default=None)
    touched: Mapped[int | None] = mapped_column(BigInteger, default=None)
    peak_open: Mapped[int | None] = mapped_column(BigInteger, default=None)
    lookahead_iterations: Mapped[int | None] = mapped_column(BigInteger, default=None)
    replans: Mapped[int | None] = mapped_column(BigInteger, default=None)
    solutions: Mapped[list[Any] | None] = mapped_column(JSON, default=None)
    extras: Mapped[dict[str, Any] | None] = mapped_column(JSON, default=None)
    wall_time_s: Mapped[float | None] = mapped_column(Float, default=None)  #: the whole measure()
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


class CalibrationRecord(Base):
    """A fitted selector: method, model (JSON), provenance and evaluation scores."""

    __tablename__ = "calibrations"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    method: Mapped[str] = mapped_column(String(64))
    model: Mapped[dict[str, Any]] = mapped_column(JSON)
    sweeps: Mapped[list[int]] = mapped_column(JSON)
    planner_versions: Mapped[dict[str, str]] = mapped_column(JSON)
    scores: Mapped[dict[str, Any] | None] = mapped_column(JSON, default=None)
    active: Mapped[bool] = mapped_column(Boolean, default=False, index=True)
    note: Mapped[str | None] = mapped_column(Text, default=None)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)


def _insert_ignore(session: Session, model: type[Base], values: dict[str, Any]) -> bool:
    """Insert unless a unique key exists already; ``True`` if a row was written."""
    dialect = session.get_bind().dialect.name
    # RETURNING the key tells whether a row was written; rowcount is not reliable here
    # (psycopg reports -1 for ON CONFLICT DO NOTHING through SQLAlchemy).
    key = sa_inspect(model).primary_key[0]
    if dialect == "sqlite":
        stmt: Any = sqlite.insert(model).values(values).on_conflict_do_nothing().returning(key)
    elif dialect == "postgresql":
        stmt = postgresql.insert(model).values(values).on_conflict_do_nothing().returning(key)
    else:  # pragma: no cover - other backends: plain insert, caller handles conflicts
        session.add(model(**values))
        session.flush()
        return True
    return session.execute(stmt).first() is not None


def put_instance(session: Session, *, instance: Instance) -> str:
    """Store ``instance`` and its grid (idempotent); returns the instance id."""
    put_grid(
        session,
        grid=instance.grid,
        source="generator" if instance.generator != "movingai" else "movingai",
    )
    f = instance.features
    _insert_ignore(
        session,
        InstanceRecord,
        {
            "id": instance.key,
            "grid_id": instance.grid.content_hash,
            "generator": instance.generator,
            "params": instance.params,
            "seed": instance.seed,
            "start_x": instance.start[0],
            "start_y": instance.start[1],
            "goal_x": instance.goal[0],
            "goal_y": instance.goal[1],
            "movement": str(instance.movement),
            "width": f["width"],
            "height": f["height"],
            "density": f["density"],
            "sg_euclidean": f["sg_euclidean"],
            "sg_octile": f["sg_octile"],
            "walls": f.get("walls"),
            "wall_length": f.get("wall_length"),
            "optimal_cost": instance.optimal_cost,
            "group_key": instance.group,
            "features": f,
            "created_at": utcnow(),
        },
    )
    return instance.key


def insert_result(session: Session, *, values: dict[str, Any]) -> bool:
    """Write one result row unless its key is there already; ``True`` if written."""
    return _insert_ignore(session, ResultRecord, {"created_at": utcnow(), **values})


def done_keys(session: Session, *, sweep_id: int) -> set[tuple[str, str, str]]:
    """``(instance_id, planner, params_hash)`` of every result the sweep holds."""
    rows = session.execute(
        select(ResultRecord.instance_id, ResultRecord.planner, ResultRecord.params_hash).where(
            ResultRecord.sweep_id == sweep_id
        )
    )
    return {(r[0], r[1], r[2]) for r in rows}


def put_calibration(
    session: Session,
    *,
    method: str,
    model: dict[str, Any],
    sweeps: list[int],
    planner_versions: dict[str, str],
    scores: dict[str, Any] | None = None,
    note: str | None = None,
    activate: bool = False,
) -> CalibrationRecord:
    """Store a fitted selector; ``activate`` makes it the only active one."""
    record = CalibrationRecord(
        method=method,
        model=model,
        sweeps=list(sweeps),
        planner_versions=dict(planner_versions),
        scores=scores,
        note=note,
        active=False,
        created_at=utcnow(),
    )
    session.add(record)
    session.flush()
    if activate:
        activate_calibration(session, calibration_id=record.id)
    return record


def activate_calibration(session: Session, *, calibration_id: int) -> CalibrationRecord:
    """Make this calibration the active one (every other one inactive)."""
    record = session.get(CalibrationRecord, calibration_id)
    if record is None:
        raise CalibrationNotFoundError(calibration_id)
    for other in session.scalars(select(CalibrationRecord).where(CalibrationRecord.active)):
        other.active = False
    # Flush the deactivations first so at most one row is ever active.
    session.flush()
    record.active = True
    session.flush()
    return record


def active_calibration(session: Session) -> CalibrationRecord | None:
    """The active calibration, if any."""
    stmt = (
        select(CalibrationRecord)
        .where(CalibrationRecord.active)
        .order_by(CalibrationRecord.id.desc())
    )
    return session.scalars(stmt).first()


def list_calibrations(session: Session) -> list[CalibrationRecord]:
    """Every calibration, oldest first."""
    return list(session.scalars(select(CalibrationRecord).order_by(CalibrationRecord.id)))

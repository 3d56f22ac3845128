"""Reading benchmark results: sweeps, filtered result rows, grouped aggregates.

Columns come from the result row and its instance's features (``size`` is an alias
of ``width``, ``sg_distance`` of ``sg_euclidean``, ``preset`` is the sweep's).
Filters are strings ``column OP value`` with ``OP`` one of ``= != < <= > >=`` and
``value`` a number, a word or ``a|b|c`` (any of, with ``=``). Aggregates are
computed in Python over the selected rows (portable across SQLite and PostgreSQL,
which disagree on standard deviation and median).
"""

from __future__ import annotations

import math
import re
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from sqlalchemy import Select, func, select
from sqlalchemy.orm import Session
from sqlalchemy.sql.elements import ColumnElement

from gridpilot.benchmarks.db.results import (
    RESULT_METRICS,
    InstanceRecord,
    ResultRecord,
    SweepRecord,
)
from gridpilot.benchmarks.errors import QueryError

__all__ = [
    "COLUMNS",
    "Filter",
    "QueryError",
    "count_results",
    "get_sweep",
    "grouped_results",
    "list_sweeps",
    "parse_filter",
    "result_rows",
]


COLUMNS: dict[str, Any] = {
    "sweep_id": ResultRecord.sweep_id,
    "preset": SweepRecord.preset,
    "instance_id": ResultRecord.instance_id,
    "setting": ResultRecord.setting,
    "planner": ResultRecord.planner,
    "planner_version": ResultRecord.planner_version,
    "params_hash": ResultRecord.params_hash,
    "heuristic": ResultRecord.heuristic,
    "status": ResultRecord.status,
    "error": ResultRecord.error,
    "repeats": ResultRecord.repeats,
    "optimal_cost": ResultRecord.optimal_cost,
    "wall_time_s": ResultRecord.wall_time_s,
    **{m: getattr(ResultRecord, m) for m in RESULT_METRICS},
    "generator": InstanceRecord.generator,
    "group_key": InstanceRecord.group_key,
    "width": InstanceRecord.width,
    "height": InstanceRecord.height,
    "density": InstanceRecord.density,
    "sg_euclidean": InstanceRecord.sg_euclidean,
    "sg_octile": InstanceRecord.sg_octile,
    "walls": InstanceRecord.walls,
    "wall_length": InstanceRecord.wall_length,
    "seed": InstanceRecord.seed,
    "start_x": InstanceRecord.start_x,
    "start_y": InstanceRecord.start_y,
    "goal_x": InstanceRecord.goal_x,
    "goal_y": InstanceRecord.goal_y,
}
ALIASES = {"size": "width", "sg_distance": "sg_euclidean", "sweep": "sweep_id"}
_TEXT = {
    "preset",
    "instance_id",
    "setting",
    "planner",
    "planner_version",
    "params_hash",
    "heuristic",
    "status",
    "error",
    "generator",
    "group_key",
}
#: Columns a plain row listing shows, in order.
ROW_COLUMNS = (
    "sweep_id",
    "preset",
    "setting",
    "instance_id",
    "planner",
    "status",
    "solving_time_ms",
    "solving_time_ms_std",
    "memory_kb",
    "path_cost",
    "optimal_cost",
    "suboptimality",
    "expansions",
    "width",
    "height",
    "density",
    "sg_euclidean",
    "walls",
    "wall_length",
    "group_key",
    "error",
)
_FILTER = re.compile(r"^\s*([A-Za-z_]+)\s*(<=|>=|!=|=|<|>)\s*(.*?)\s*$")


def _column(name: str) -> tuple[str, Any]:
    key = ALIASES.get(name, name)
    if key not in COLUMNS:
        raise QueryError(f"unknown column {name!r}; choose from {', '.join(sorted(COLUMNS))}")
    return key, COLUMNS[key]


@dataclass(frozen=True, slots=True)
class Filter:
    """``column OP value(s)``."""

    column: str
    op: str
    values: tuple[Any, ...]

    def clause(self) -> ColumnElement[bool]:
        _, col = _column(self.column)
        clause: ColumnElement[bool]
        if self.op == "=":
            clause = col.in_(self.values) if len(self.values) > 1 else col == self.values[0]
        elif self.op == "!=":
            clause = col.not_in(self.values)
        else:
            v = self.values[0]
            clause = {"<": col < v, "<=": col <= v, ">": col > v, ">=": col >= v}[self.op]
        return clause


def parse_filter(text: str) -> Filter:
    """Parse ``density>=0.2``, ``planner=astar|dijkstra``, ``status!=found``."""
    m = _FILTER.match(text)
    if m is None:
        raise QueryError(f"cannot read filter {text!r}; write column=value, column<=number, ...")
    name, op, raw = m.groups()
    key, _ = _column(name)
    parts = [p for p in raw.split("|")] if op in {"=", "!="} else [raw]
    values: list[Any] = []
    for p in parts:
        if key in _TEXT:
            values.append(p)
            continue
        if p.lower() in {"null", "none"}:
            values.append(None)
            continue
        try:
            values.append(float(p))
        except ValueError:
            raise QueryError(f"{name} is numeric; {p!r} is not a number") from None
    return Filter(key, op, tuple(values))


def _base(sweeps: Sequence[int] | None, filters: Sequence[Filter]) -> Select[Any]:
    stmt = (
        select()
        .select_from(ResultRecord)
        .join(InstanceRecord, InstanceRecord.id == ResultRecord.instance_id)
        .join(SweepRecord, SweepRecord.id == ResultRecord.sweep_id)
    )
    if sweeps:
        stmt = stmt.where(ResultRecord.sweep_id.in_(list(sweeps)))
    for f in filters:
        stmt = stmt.where(f.clause())
    return stmt


def result_rows(
    session: Session,
    *,
    sweeps: Sequence[int] | None = None,
    filters: Sequence[Filter] = (),
    columns: Sequence[str] = ROW_COLUMNS,
    offset: int = 0,
    limit: int | None = 100,
) -> list[dict[str, Any]]:
    """Result rows with their instance features, ordered by sweep, setting, instance, planner."""
    keys = [_column(c)[0] for c in columns]
    stmt = _base(sweeps, filters).add_columns(*(COLUMNS[k].label(k) for k in keys))
    stmt = stmt.order_by(
        ResultRecord.sweep_id,
        ResultRecord.setting,
        ResultRecord.instance_id,
        ResultRecord.planner,
        ResultRecord.id,
    )
    stmt = stmt.offset(offset)
    if limit is not None:
        stmt = stmt.limit(limit)
    return [dict(r._mapping) for r in session.execute(stmt)]


def count_results(
    session: Session, *, sweeps: Sequence[int] | None = None, filters: Sequence[Filter] = ()
) -> int:
    """How many result rows match."""
    stmt = _base(sweeps, filters).add_columns(func.count(ResultRecord.id))
    return int(session.execute(stmt).scalar_one())


def _agg(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"mean": None, "std": None, "median": None, "min": None, "max": None}
    return {
        "mean": statistics.fmean(values),
        "std": statistics.pstdev(values) if len(values) > 1 else 0.0,
        "median": statistics.median(values),
        "min": min(values),
        "max": max(values),
    }


def grouped_results(
    session: Session,
    *,
    group_by: Sequence[str],
    metric: str = "solving_time_ms",
    sweeps: Sequence[int] | None = None,
    filters: Sequence[Filter] = (),
    offset: int = 0,
    limit: int | None = None,
) -> list[dict[str, Any]]:
    """One row per group: ``n`` rows, ``n_found``, and mean/std/median/min/max of ``metric``.

    The aggregates cover the rows whose metric is not null (a failed run has no
    time); ``n`` counts every row, failures included, so nothing hides.
    """
    mkey, mcol = _column(metric)
    if mkey in _TEXT:
        raise QueryError(f"metric must be numeric, {metric!r} is not")
    gkeys = [_column(g)[0] for g in group_by]
    stmt = _base(sweeps, filters).add_columns(
        *(COLUMNS[k].label(k) for k in gkeys),
        mcol.label("_metric"),
        ResultRecord.status.label("_status"),
    )
    groups: dict[tuple[Any, ...], tuple[list[float], list[str]]] = {}
    for r in session.execute(stmt):
        m = r._mapping
        key = tuple(m[k] for k in gkeys)
        vals, statuses = groups.setdefault(key, ([], []))
        statuses.append(m["_status"])
        v = m["_metric"]
        if v is not None and not (isinstance(v, float) and math.isnan(v)):
            vals.append(float(v))

    def order(k: tuple[Any, ...]) -> tuple[Any, ...]:
        return tuple((v is None, v if not isinstance(v, str) else 0, str(v)) for v in k)

    out = []
    for key in sorted(groups, key=order):
        vals, statuses = groups[key]
        row: dict[str, Any] = dict(zip(gkeys, key, strict=True))
        row["n"] = len(statuses)
        row["n_found"] = statuses.count("found")
        row["metric"] = mkey
        row.update(_agg(vals))
        out.append(row)
    end = None if limit is None else offset + limit
    return out[offset:end]


def _sweep_dict(
    s: SweepRecord, done: int, statuses: dict[str, int] | None = None
) -> dict[str, Any]:
    d: dict[str, Any] = {
        "id": s.id,
        "preset": s.preset,
        "status": s.status,
        "planned": s.planned,
        "done": done,
        "started_at": s.started_at.isoformat() if s.started_at else None,
        "finished_at": s.finished_at.isoformat() if s.finished_at else None,
        "planners": list(s.config.get("planners", [])),
        "repeats": s.config.get("repeats"),
    }
    if statuses is not None:
        d["statuses"] = statuses
    return d


def list_sweeps(
    session: Session, *, offset: int = 0, limit: int | None = None
) -> list[dict[str, Any]]:
    """Every sweep, oldest first, with how many of its planned runs are stored."""
    stmt_counts = select(ResultRecord.sweep_id, func.count(ResultRecord.id)).group_by(
        ResultRecord.sweep_id
    )
    counts = {int(k): int(v) for k, v in session.execute(stmt_counts)}
    stmt = select(SweepRecord).order_by(SweepRecord.id).offset(offset)
    if limit is not None:
        stmt = stmt.limit(limit)
    return [_sweep_dict(s, int(counts.get(s.id, 0))) for s in session.scalars(stmt)]


def get_sweep(session: Session, *, sweep_id: int) -> dict[str, Any] | None:
    """One sweep with its configuration, provenance and counts by status."""
    s = session.get(SweepRecord, sweep_id)
    if s is None:
        return None
    stmt = (
        select(ResultRecord.status, func.count(ResultRecord.id))
        .where(ResultRecord.sweep_id == sweep_id)
        .group_by(ResultRecord.status)
    )
    statuses = {str(k): int(v) for k, v in session.execute(stmt)}
    d = _sweep_dict(s, sum(statuses.values()), statuses)
    d["config"] = s.config
    d["provenance"] = s.provenance
    return d

"""Benchmark results over HTTP: sweeps, one sweep, and result rows (filtered,
grouped, paged), answered by :mod:`benchmarks.queries` like ``gridpilot bench``."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Query
from pydantic import BaseModel, Field

from benchmarks.queries import (
    QueryError,
    count_results,
    get_sweep,
    grouped_results,
    list_sweeps,
    parse_filter,
    result_rows,
)
from service.deps import SessionDep

__all__ = ["ResultPage", "SweepOut", "router"]

router = APIRouter(prefix="/v1/benchmarks", tags=["benchmarks"])


class SweepOut(BaseModel):
    """A sweep: preset, progress, planners (and, for one sweep, config and provenance)."""

    id: int
    preset: str
    status: str
    planned: int
    done: int
    started_at: str | None
    finished_at: str | None
    planners: list[str]
    repeats: int | None
    statuses: dict[str, int] | None = None
    config: dict[str, Any] | None = None
    provenance: dict[str, Any] | None = None


class ResultPage(BaseModel):
    """A page of result rows, or of groups when ``group_by`` was given."""

    total: int = Field(description="rows (or groups) matching, before paging")
    offset: int
    limit: int
    grouped: bool
    items: list[dict[str, Any]]


@router.get("/sweeps", response_model=list[SweepOut], summary="List benchmark sweeps")
def sweeps(
    session: SessionDep,
    offset: Annotated[int, Query(ge=0)] = 0,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
) -> list[dict[str, Any]]:
    return list_sweeps(session, offset=offset, limit=limit)


@router.get("/sweeps/{sweep_id}", response_model=SweepOut, summary="One sweep with provenance")
def sweep(sweep_id: int, session: SessionDep) -> dict[str, Any]:
    found = get_sweep(session, sweep_id=sweep_id)
    if found is None:
        raise HTTPException(404, f"no sweep {sweep_id}; GET /v1/benchmarks/sweeps lists them")
    return found


@router.get("/results", response_model=ResultPage, summary="Benchmark results")
def results(
    session: SessionDep,
    sweep: Annotated[
        list[int] | None, Query(description="sweep ids (repeatable); all if absent")
    ] = None,
    where: Annotated[
        list[str] | None,
        Query(description="filters like density>=0.2, planner=astar|dijkstra (repeatable)"),
    ] = None,
    group_by: Annotated[
        str | None, Query(description="comma-separated columns, e.g. planner,density")
    ] = None,
    metric: Annotated[str, Query(description="metric aggregated per group")] = "solving_time_ms",
    offset: Annotated[int, Query(ge=0)] = 0,
    limit: Annotated[int, Query(ge=1, le=10_000)] = 100,
) -> ResultPage:
    try:
        filters = [parse_filter(w) for w in where or []]
        if group_by:
            cols = [c.strip() for c in group_by.split(",") if c.strip()]
            groups = grouped_results(
                session, group_by=cols, metric=metric, sweeps=sweep, filters=filters
            )
            return ResultPage(
                total=len(groups),
                offset=offset,
                limit=limit,
                grouped=True,
                items=groups[offset : offset + limit],
            )
        total = count_results(session, sweeps=sweep, filters=filters)
        rows = result_rows(session, sweeps=sweep, filters=filters, offset=offset, limit=limit)
    except QueryError as exc:
        raise HTTPException(422, str(exc)) from None
    return ResultPage(total=total, offset=offset, limit=limit, grouped=False, items=rows)

"""Benchmark results over HTTP: sweeps, one sweep, and result rows (filtered,
grouped, paged), answered by :mod:`gridpilot.benchmarks.queries` like ``gridpilot bench``."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path, Query
from pydantic import BaseModel, Field

from gridpilot.benchmarks.errors import QueryError, SweepNotFoundError
from gridpilot.benchmarks.queries import (
    count_results,
    get_sweep,
    grouped_results,
    list_sweeps,
    parse_filter,
    result_rows,
)
from gridpilot.benchmarks.report import aggregate, check_claims
from gridpilot.service.deps import SessionDep
from gridpilot.service.routes.responses import problems

__all__ = ["ResultPage", "SweepOut", "router"]

router = APIRouter(prefix="/v1/benchmarks", tags=["benchmarks"])


# SQL engines take bounded integers; beyond these nothing can match anyway.
_MAX_OFFSET = _MAX_ID = 2**31 - 1


class SweepOut(BaseModel):
    """A sweep: preset, progress, planners (and, for one sweep, config and provenance)."""

    id: int = Field(description="Sweep id.")
    preset: str = Field(description="Preset the sweep ran, e.g. paper-distance.")
    status: str = Field(description="running, incomplete or finished.")
    planned: int = Field(description="Planner runs the sweep consists of.")
    done: int = Field(description="Runs with a stored result (failures included).")
    started_at: str | None = Field(description="When the sweep started (ISO 8601).")
    finished_at: str | None = Field(description="When it last finished (ISO 8601), if it did.")
    planners: list[str] = Field(description="Planners run on every instance.")
    repeats: int | None = Field(description="Timed repeats per run.")
    statuses: dict[str, int] | None = Field(
        default=None, description="Result rows by status (found, no_path, error, ...)."
    )
    config: dict[str, Any] | None = Field(
        default=None, description="Preset, planners, parameters, repeats, heuristic, settings."
    )
    provenance: dict[str, Any] | None = Field(
        default=None, description="Versions, CPU model and count, start and end time, notes."
    )


class ResultPage(BaseModel):
    """A page of result rows, or of groups when ``group_by`` was given."""

    total: int = Field(description="Rows (or groups) matching, before paging.")
    offset: int = Field(description="Index of the first item on this page.")
    limit: int = Field(description="Most items a page holds.")
    grouped: bool = Field(description="Whether the items are groups (group_by given).")
    items: list[dict[str, Any]] = Field(
        description="Result rows with instance features, or groups with n, n_found and "
        "mean/std/median/min/max of the metric."
    )


@router.get(
    "/sweeps",
    response_model=list[SweepOut],
    summary="List benchmark sweeps",
    description="Every sweep, oldest first, with how many of its planned runs are stored.",
    responses=problems(422, 503),
)
def sweeps(
    session: SessionDep,
    offset: Annotated[
        int, Query(ge=0, le=_MAX_OFFSET, description="Index of the first sweep.")
    ] = 0,
    limit: Annotated[int, Query(ge=1, le=1000, description="Most sweeps to return.")] = 100,
) -> list[dict[str, Any]]:
    return list_sweeps(session, offset=offset, limit=limit)


@router.get(
    "/sweeps/{sweep_id}",
    response_model=SweepOut,
    summary="One sweep with provenance",
    description="A sweep's configuration, provenance and result counts by status.",
    responses=problems(404, 422, 503),
)
def sweep(
    sweep_id: Annotated[int, Path(ge=0, le=_MAX_ID, description="Sweep id.")], session: SessionDep
) -> dict[str, Any]:
    found = get_sweep(session, sweep_id=sweep_id)
    if found is None:
        raise SweepNotFoundError(sweep_id)
    return found


@router.get(
    "/results",
    response_model=ResultPage,
    summary="Benchmark results",
    description=(
        "Result rows joined with their instance's features, filtered by `where` "
        "(`column OP value`, OP one of = != < <= > >=, `a|b` for any of), or grouped by "
        "`group_by` columns with aggregates of `metric`; paged by offset and limit."
    ),
    responses=problems(422, 503),
)
def results(
    session: SessionDep,
    sweep: Annotated[
        list[int] | None, Query(description="Sweep ids (repeatable); all if absent.")
    ] = None,
    where: Annotated[
        list[str] | None,
        Query(description="Filters like density>=0.2, planner=astar|dijkstra (repeatable)."),
    ] = None,
    group_by: Annotated[
        str | None, Query(description="Comma-separated columns, e.g. planner,density.")
    ] = None,
    metric: Annotated[str, Query(description="Metric aggregated per group.")] = "solving_time_ms",
    offset: Annotated[
        int, Query(ge=0, le=_MAX_OFFSET, description="Index of the first item.")
    ] = 0,
    limit: Annotated[int, Query(ge=1, le=10_000, description="Most items to return.")] = 100,
) -> ResultPage:
    # Checked here: FastAPI does not apply item bounds to a repeated query parameter.
    bad = [s for s in sweep or [] if not 0 <= s <= _MAX_ID]
    if bad:
        raise QueryError(f"sweep ids must be 0..{_MAX_ID}, got {bad[0]}")
    # A QueryError (unknown column, bad filter, non-numeric metric) -> 422 bad_query.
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
    return ResultPage(total=total, offset=offset, limit=limit, grouped=False, items=rows)


@router.get(
    "/claims",
    response_model=list[dict[str, Any]],
    summary="The paper's claims checked on sweeps",
    description=(
        "Each claim of the paper's sections 4 and 6 about the given sweeps' presets, "
        "checked against their results as `gridpilot bench report` does: `holds` is "
        "true, false or null (not checkable), `detail` the numbers that decided it."
    ),
    responses=problems(404, 422, 503),
)
def claims(
    session: SessionDep,
    sweep: Annotated[list[int], Query(description="Sweep ids (repeatable).")],
) -> list[dict[str, Any]]:
    bad = [s for s in sweep if not 0 <= s <= _MAX_ID]
    if bad:
        raise QueryError(f"sweep ids must be 0..{_MAX_ID}, got {bad[0]}")
    aggs = [aggregate(session, s) for s in sweep]  # SweepNotFoundError: 404
    presets = {a.preset for a in aggs}
    return [c for c in check_claims(aggs) if c["preset"] in presets]

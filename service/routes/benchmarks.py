"""Benchmark results over HTTP: sweeps, one sweep, and result rows (filtered,
grouped, paged), answered by :mod:`gridpilot.benchmarks.queries` like ``gridpilot bench``."""

from __future__ import annotations

import csv
import io
from collections.abc import Callable
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Path, Query, Request, Response
from pydantic import BaseModel, Field

from gridpilot.benchmarks.errors import InstanceNotFoundError, QueryError, SweepNotFoundError
from gridpilot.benchmarks.queries import (
    count_results,
    get_instance,
    get_sweep,
    grouped_results,
    list_sweeps,
    parse_filter,
    result_rows,
)
from gridpilot.plugins.errors import InputError
from gridpilot.service.auth import WriteKey
from gridpilot.service.deps import SessionDep
from gridpilot.service.problems import ServiceUnavailableError, UnknownQueryParameterError
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import WHOLE

__all__ = ["ResultPage", "SweepOut", "SweepStart", "router"]

router = APIRouter(prefix="/v1/benchmarks", tags=["benchmarks"])


def _only(*known: str) -> Callable[[Request], None]:
    def check(request: Request) -> None:
        for name in request.query_params:
            if name not in known:
                raise UnknownQueryParameterError(name, sorted(known))

    return check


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
    eta_s: float | None = Field(
        default=None, description="Seconds left at the pace so far, while it runs."
    )
    job_running: bool | None = Field(
        default=None, description="Whether this server's background job is running it."
    )


class SweepStart(BaseModel):
    """A sweep to run in the background: a preset, or a preset file's content."""

    model_config = {"extra": "forbid"}

    preset: str | None = Field(default=None, description="A preset name (bench presets).")
    preset_spec: dict[str, Any] | None = Field(
        default=None, description="A preset file's content as JSON (bench presets --show)."
    )
    planners: list[str] | None = Field(default=None, description="Default: the preset's.")
    instances: int | None = Field(default=None, ge=1, le=10_000, description="Per setting.")
    repeats: int | None = Field(default=None, ge=1, le=10_000, description="Timed repeats.")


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
        WHOLE, Query(ge=0, le=_MAX_OFFSET, description="Index of the first sweep.")
    ] = 0,
    limit: Annotated[WHOLE, Query(ge=1, le=1000, description="Most sweeps to return.")] = 100,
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
    sweep_id: Annotated[WHOLE, Path(ge=0, le=_MAX_ID, description="Sweep id.")],
    session: SessionDep,
    request: Request,
) -> dict[str, Any]:
    found = get_sweep(session, sweep_id=sweep_id)
    if found is None:
        raise SweepNotFoundError(sweep_id)
    jobs = getattr(request.app.state, "sweep_jobs", None)
    found["job_running"] = None if jobs is None else jobs.running(sweep_id)
    found["eta_s"] = _eta_s(found)
    return found


def _eta_s(sweep: dict[str, Any]) -> float | None:
    from datetime import UTC, datetime

    if sweep["status"] != "running" or not sweep["done"] or not sweep["started_at"]:
        return None
    elapsed = (datetime.now(UTC) - datetime.fromisoformat(sweep["started_at"])).total_seconds()
    return max(0.0, float(elapsed / sweep["done"] * (sweep["planned"] - sweep["done"])))


def _start_sweep(jobs: Any, body: SweepStart) -> int:
    from gridpilot.benchmarks.runner import SweepRequest

    if (body.preset is None) == (body.preset_spec is None):
        raise InputError("give exactly one of preset and preset_spec")
    request = SweepRequest(
        preset=body.preset,
        preset_spec=body.preset_spec,
        planners=body.planners,
        instances=body.instances,
        repeats=body.repeats,
        new=True,
    )
    sweep_id: int = jobs.start(request)
    return sweep_id


@router.post(
    "/sweeps",
    response_model=SweepOut,
    status_code=202,
    summary="Start a sweep in the background",
    description=(
        "Records the sweep and its instances and runs it in a worker process; poll "
        "`GET /v1/benchmarks/sweeps/{id}` for planned, done and eta_s. A server restart "
        "resumes it."
    ),
    responses=problems(422, 503),
)
async def start_sweep(
    body: SweepStart, request: Request, session: SessionDep, _caller: WriteKey
) -> dict[str, Any]:
    from starlette.concurrency import run_in_threadpool

    jobs = getattr(request.app.state, "sweep_jobs", None)
    if jobs is None:
        raise ServiceUnavailableError("background sweeps are not available in this app")
    sweep_id = await run_in_threadpool(_start_sweep, jobs, body)
    found = get_sweep(session, sweep_id=sweep_id)
    assert found is not None
    found["job_running"] = jobs.running(sweep_id)
    return found


@router.get(
    "/sweeps/{sweep_id}/leaderboard",
    summary="Planners ranked per setting",
    description=(
        "For each map or setting of the sweep, its planners ranked by `metric` (mean over "
        "solved runs, lower is better), with `pick` marking the paper rule's choice."
    ),
    responses=problems(404, 422, 503),
    dependencies=[Depends(_only("metric"))],
)
def sweep_leaderboard(
    sweep_id: Annotated[WHOLE, Path(ge=0, le=_MAX_ID, description="Sweep id.")],
    session: SessionDep,
    metric: Annotated[
        Literal["solving_time_ms", "memory_kb", "path_cost"],
        Query(description="Metric to rank by."),
    ] = "solving_time_ms",
) -> list[dict[str, Any]]:
    from gridpilot.benchmarks.report import aggregate, leaderboard

    if get_sweep(session, sweep_id=sweep_id) is None:
        raise SweepNotFoundError(sweep_id)
    try:
        agg = aggregate(session, sweep_id)
    except LookupError:
        return []  # a sweep without results has nobody to rank
    return leaderboard(agg, metric)


@router.get(
    "/instances/{instance_id}",
    summary="One benchmark instance",
    description=(
        "The instance a result row names in `instance_id`: endpoints, generator inputs, "
        "features, and `grid_id`, whose grid `GET /v1/maps/{grid_id}` serves."
    ),
    responses=problems(404, 422, 503),
)
def instance(
    instance_id: Annotated[str, Path(max_length=64, description="Instance id.")],
    session: SessionDep,
) -> dict[str, Any]:
    found = get_instance(session, instance_id=instance_id)
    if found is None:
        raise InstanceNotFoundError(instance_id)
    found["links"] = {"grid": f"/v1/maps/{found['grid_id']}?grid=rows"}
    return found


def _csv(items: list[dict[str, Any]]) -> Response:
    buf = io.StringIO()
    cols = list(items[0]) if items else []
    writer = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore")
    writer.writeheader()
    writer.writerows(items)
    return Response(buf.getvalue(), media_type="text/csv; charset=utf-8")


@router.get(
    "/results",
    response_model=ResultPage,
    summary="Benchmark results",
    description=(
        "Result rows joined with their instance's features, filtered by `where` "
        "(`column OP value`, OP one of = != < <= > >=, `a|b` for any of), or grouped by "
        "`group_by` columns with aggregates of `metric`; paged by offset and limit."
    ),
    responses={
        200: {"content": {"text/csv": {}}, "description": "JSON page, or CSV rows"},
        **problems(422, 503),
    },
    dependencies=[
        Depends(_only("sweep", "where", "group_by", "metric", "offset", "limit", "format"))
    ],
)
def results(
    session: SessionDep,
    sweep: Annotated[
        list[WHOLE] | None, Query(description="Sweep ids (repeatable); all if absent.")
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
        WHOLE, Query(ge=0, le=_MAX_OFFSET, description="Index of the first item.")
    ] = 0,
    limit: Annotated[WHOLE, Query(ge=1, le=10_000, description="Most items to return.")] = 100,
    format: Annotated[
        Literal["json", "csv"], Query(description="json (a page) or csv (the page's items).")
    ] = "json",
) -> ResultPage | Response:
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
        page = ResultPage(
            total=len(groups),
            offset=offset,
            limit=limit,
            grouped=True,
            items=groups[offset : offset + limit],
        )
    else:
        total = count_results(session, sweeps=sweep, filters=filters)
        rows = result_rows(session, sweeps=sweep, filters=filters, offset=offset, limit=limit)
        page = ResultPage(total=total, offset=offset, limit=limit, grouped=False, items=rows)
    return _csv(page.items) if format == "csv" else page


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
    sweep: Annotated[list[WHOLE], Query(description="Sweep ids (repeatable).")],
) -> list[dict[str, Any]]:
    bad = [s for s in sweep if not 0 <= s <= _MAX_ID]
    if bad:
        raise QueryError(f"sweep ids must be 0..{_MAX_ID}, got {bad[0]}")
    # Imported here: the report package brings matplotlib, which the service's start
    # (and every other route) does not need.
    from gridpilot.benchmarks.report import aggregate, check_claims
    from gridpilot.benchmarks.report.paper_claims import CLAIMS

    aggs = [aggregate(session, s) for s in sweep]  # SweepNotFoundError: 404
    presets = {a.preset for a in aggs}
    return [c for c in check_claims(aggs, CLAIMS) if c["preset"] in presets]

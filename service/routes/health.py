"""Liveness, readiness, Prometheus metrics, and the load benchmark's floor route."""

from __future__ import annotations

from fastapi import APIRouter, Request, Response
from fastapi.responses import JSONResponse
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest
from sqlalchemy import text
from starlette.concurrency import run_in_threadpool

from gridpilot.benchmarks.db.migrate import current_revision, head_revision
from gridpilot.service.auth import PlanKey
from gridpilot.service.problems import problem_response
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import Health, Readiness
from gridpilot.service.state import ServiceState
from gridpilot.service.warmup import COMPILING, READY

__all__ = ["router"]

router = APIRouter(tags=["health"])


@router.get("/healthz", response_model=Health, summary="The process is up")
async def healthz() -> dict[str, str]:
    """Answers as long as the event loop runs; no checks, no I/O."""
    return {"status": "ok"}


@router.head("/healthz", summary="The process is up (headers only)", response_class=Response)
async def healthz_head() -> Response:
    """As ``GET /healthz``, for probes that send HEAD."""
    return Response(status_code=200, media_type="application/json")


def _database_check(state: ServiceState) -> tuple[bool, str]:
    try:
        with state.engine.connect() as conn:
            conn.execute(text("SELECT 1"))
        current, head = current_revision(state.engine), head_revision()
    except Exception as exc:
        return False, f"database unreachable: {type(exc).__name__}: {exc}"
    if current != head:
        return False, f"database at migration {current}, head is {head}; run the migrations"
    return True, f"reachable, at migration head {head}"


@router.get(
    "/readyz",
    response_model=Readiness,
    summary="Ready to plan",
    responses=problems(503),
)
async def readyz(request: Request) -> Response:
    """Registry loaded, kernels warm, workers up, database reachable and at head."""
    state: ServiceState | None = getattr(request.app.state, "gridpilot", None)
    if state is None:
        return problem_response(503, "not_ready", "the service is starting")
    checks: dict[str, str] = {}
    failures: list[str] = []
    checks["registry"] = (
        f"{len(state.registry.planners)} planners, {len(state.registry.broken)} broken"
    )
    if not state.registry.planners:
        failures.append("no planner is installed")
    report = state.warm_report
    compiling = [k for k, v in report.items() if v == COMPILING]
    failed = sorted(k for k, v in report.items() if v not in (READY, COMPILING))
    if not state.settings.warm:
        checks["kernels"] = "not warmed at start (warm setting off): first plans compile"
    elif compiling:
        checks["kernels"] = state.warmup.summary() + f": {', '.join(compiling)}"
        failures.append(state.warmup.summary())
    elif failed:
        checks["kernels"] = f"warm-up failed for {', '.join(failed)}"
    else:
        checks["kernels"] = "warm"
    checks["executor"] = (
        f"{state.executor.threads} threads for thread planners, "
        f"{state.pool.size} worker processes for process planners"
    )
    alive = state.pool.alive
    # Dead workers leave the count at once (the supervisor retires them, and a spare
    # takes over); replacements are named until they are warm, so the figure is never
    # better than the truth.
    checks["workers"] = (
        f"{alive} of {state.pool.size} alive"
        + (f", {state.pool.replacing} being replaced" if state.pool.replacing else "")
        + f"; {state.pool.spares_ready} of {state.pool.spares} spare ready"
    )
    if alive == 0:
        failures.append("no planning worker is alive")
    ok, detail = await run_in_threadpool(_database_check, state)
    checks["database"] = detail
    if not ok:
        failures.append(detail)
    ready = sorted(k for k, v in report.items() if v == READY)
    if failures:
        return problem_response(
            503,
            "not_ready",
            "; ".join(failures),
            headers={"Retry-After": "1"},
            checks=checks,
            ready_planners=ready,
            compiling_planners=compiling,
        )
    return JSONResponse(
        {"status": "ready", "checks": checks, "ready_planners": ready, "compiling_planners": []}
    )


@router.get(
    "/metrics",
    summary="Prometheus metrics",
    response_class=Response,
    responses={200: {"content": {CONTENT_TYPE_LATEST: {}}, "description": "Text exposition."}},
)
async def metrics(request: Request) -> Response:
    """Request counts and latencies, plans per planner and status, worker restarts."""
    state: ServiceState | None = getattr(request.app.state, "gridpilot", None)
    if state is None:
        return Response(b"", media_type=CONTENT_TYPE_LATEST)
    state.telemetry.worker_restarts.set(state.pool.restarts)
    state.telemetry.workers_alive.set(state.pool.alive)
    state.telemetry.workers_spare.set(state.pool.spares_ready)
    state.telemetry.pool_size.labels("thread").set(state.executor.threads)
    state.telemetry.pool_size.labels("process").set(state.pool.size)
    state.telemetry.pool_size.labels("spare").set(state.pool.spares)
    state.telemetry.compiling.set(len(state.warmup.pending))
    return Response(generate_latest(state.telemetry.registry), media_type=CONTENT_TYPE_LATEST)


#: About the size of a small plan's reply, so the floor is of the same size class.
_FLOOR_BODY = b'{"status":"found","floor":"' + b"." * 560 + b'"}'


@router.post("/v1/floor", include_in_schema=False)
async def floor(request: Request, _caller: PlanKey) -> Response:
    """The load benchmark's floor: reads the body, answers a constant of a small plan
    reply's size; what a route of this app costs with no work in it (the plan route's
    key check included)."""
    await request.body()
    return Response(_FLOOR_BODY, media_type="application/json")

"""Liveness, readiness and Prometheus metrics."""

from __future__ import annotations

from fastapi import APIRouter, Request, Response
from fastapi.responses import JSONResponse
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest
from sqlalchemy import text
from starlette.concurrency import run_in_threadpool

from gridpilot.benchmarks.db.migrate import current_revision, head_revision
from gridpilot.service.problems import problem_response
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import Health, Readiness
from gridpilot.service.state import ServiceState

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
    cold = {k: v for k, v in state.warm_report.items() if v != "ok"}
    if not state.settings.warm:
        checks["kernels"] = "not warmed at start (warm setting off): first plans compile"
    elif cold:
        checks["kernels"] = f"warm-up failed for {', '.join(sorted(cold))}"
    else:
        checks["kernels"] = "warm"
    alive = state.pool.alive
    # Dead workers leave the count at once (the supervisor retires them); replacements
    # are named until they are warm, so the figure is never better than the truth.
    checks["workers"] = f"{alive} of {state.pool.size} alive" + (
        f", {state.pool.replacing} being replaced" if state.pool.replacing else ""
    )
    if alive == 0:
        failures.append("no planning worker is alive")
    ok, detail = await run_in_threadpool(_database_check, state)
    checks["database"] = detail
    if not ok:
        failures.append(detail)
    if failures:
        return problem_response(
            503, "not_ready", "; ".join(failures), headers={"Retry-After": "1"}, checks=checks
        )
    return JSONResponse({"status": "ready", "checks": checks})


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
    return Response(generate_latest(state.telemetry.registry), media_type=CONTENT_TYPE_LATEST)

"""The FastAPI application factory.

Nothing is built at import time: :func:`create_app` returns an app whose lifespan
loads the registry, opens the database, applies or checks the migrations, and then
starts, in the background, the kernels' compilation (:mod:`gridpilot.service.warmup`)
and the worker pool, so the port accepts connections within a second or two even on
a first run; ``/readyz`` tells what is still compiling. It all stops with the app.
"""

from __future__ import annotations

import asyncio
import gc
import logging
import os
import sys
import threading
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from fastapi import Depends, FastAPI
from starlette.concurrency import run_in_threadpool

from gridpilot import plugins
from gridpilot.benchmarks.db.base import make_engine, make_session_factory
from gridpilot.benchmarks.db.migrate import head_revision, is_at_head, upgrade
from gridpilot.plugins.allocator import hold_steady
from gridpilot.service import routes
from gridpilot.service.admission import Admission, default_limit
from gridpilot.service.auth import read_access
from gridpilot.service.compile_note import FIRST_COMPILE_S, kernel_cache_is_cold
from gridpilot.service.executor import PlanExecutor
from gridpilot.service.keys import KeyRing
from gridpilot.service.origins import OriginGuardMiddleware, install_cors
from gridpilot.service.pool import WorkerPool
from gridpilot.service.problems import install_problem_handlers
from gridpilot.service.ratelimit import RateLimitMiddleware, parse_limit
from gridpilot.service.routes.responses import install_problem_schema, problems
from gridpilot.service.safety import Drain, SafetyMiddleware
from gridpilot.service.selection import ActiveSelector
from gridpilot.service.sessions import InProcessSessionStore
from gridpilot.service.settings import Settings
from gridpilot.service.state import MapCache, ServiceState
from gridpilot.service.supervisor import supervise
from gridpilot.service.sweep_jobs import SweepJobs
from gridpilot.service.telemetry import BodyLimitAndMetricsMiddleware, Telemetry
from gridpilot.service.warmup import Warmup
from gridpilot.service.web import install_web
from gridpilot.service.worker import load_planners

__all__ = ["create_app"]

log = logging.getLogger("gridpilot.service")

#: The GIL switch interval of a service process (see the lifespan).
SWITCH_INTERVAL_S = 0.001

DESCRIPTION = """\
Heuristic-search path planning on 2-D occupancy grids.

Plan with a named planner or give a priority and let the selector pick one; grids
come inline (text rows or bit-packed base64) or by the id of a stored map. Errors
are `application/problem+json` (RFC 9457) with a machine `code`.
"""


def _start_pool(pool: WorkerPool, fresh: list[Any]) -> None:
    try:
        pool.start(fresh)
    except Exception:
        log.exception("the worker pool failed to start; process planners are unavailable")


def _start(settings: Settings, telemetry: Telemetry) -> ServiceState:
    keys = KeyRing.load(settings.api_keys.get_secret_value(), settings.api_keys_file)
    registry = load_planners(settings.extra_planners)
    engine = make_engine(settings.database_url)
    if settings.migrate:
        upgrade(engine)
    elif not is_at_head(engine):
        # Serve anyway: /readyz answers 503 with the reason until someone migrates.
        log.warning(
            "the database is not at migration head %s; run the migrations "
            "or start with GRIDPILOT_MIGRATE=true",
            head_revision(),
        )
    warmup = Warmup(
        registry,
        enabled=settings.warm,
        processes=os.cpu_count() or 1,
        extra_planners=settings.extra_planners,
    )
    pool = WorkerPool(
        settings.workers,
        spares=settings.spare_workers,
        extra_planners=settings.extra_planners,
        warm=settings.warm,
        # New workers and spares are spawned only once the kernels are warm (below).
        quiet=warmup.wait,
    )
    if warmup.enabled and kernel_cache_is_cold():
        log.warning(
            "compiling planner kernels, first run on this machine, about %d s; "
            "/healthz answers now, /readyz tells the progress",
            FIRST_COMPILE_S,
        )
    # The worker processes are spawned before the compile threads start: spawning
    # while a thread compiles kernels crashed the service process twice in the tests.
    # The spares and later replacements wait for the warm-up to end (quiet).
    fresh = pool.spawn_all()
    warmup.start()
    threading.Thread(
        target=_start_pool, args=(pool, fresh), name="gridpilot-pool", daemon=True
    ).start()
    executor = PlanExecutor(
        registry,
        threads=settings.plan_threads,
        pool=pool,
        warmup=warmup,
        grace_ms=settings.kill_grace_ms,
        queue_timeout_ms=settings.queue_timeout_ms,
        paper_repeats=settings.paper_repeats,
    )
    sessions = make_session_factory(engine)
    return ServiceState(
        settings=settings,
        registry=registry,
        engine=engine,
        sessions=sessions,
        # Half a second: an activation or deletion on another instance shows within 1 s.
        selector=ActiveSelector(sessions, ttl_s=0.5),
        pool=pool,
        telemetry=telemetry,
        warmup=warmup,
        executor=executor,
        maps=MapCache(settings.map_cache_size, fresh_s=0.5),
        replanning=InProcessSessionStore(settings.max_sessions, settings.session_ttl_s),
        keys=keys,
        admission=Admission(
            default_limit(
                settings.max_plans_per_key,
                settings.workers,
                shared=keys.enabled or settings.insecure,
            ),
            settings.admission_wait_ms / 1000.0,
        ),
    )


def create_app(settings: Settings | None = None) -> FastAPI:
    """A new app for ``settings`` (default: from the environment)."""
    settings = settings if settings is not None else Settings()
    telemetry = Telemetry()
    drain = Drain()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        # Planning threads hand the GIL back between slices; a short switch interval
        # (default 5 ms) lets the event loop take it at once, so /healthz stays fast.
        sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL_S))
        state = await run_in_threadpool(_start, settings, telemetry)
        app.state.gridpilot = state
        app.state.sweep_jobs = SweepJobs(state.engine)
        await run_in_threadpool(app.state.sweep_jobs.resume_interrupted)
        log.info(
            "gridpilot accepting connections: %d planners, %d threads, %d workers "
            "(and %d spare), database %s",
            len(state.registry.planners),
            state.executor.threads,
            state.pool.size,
            state.pool.spares,
            state.engine.url.render_as_string(hide_password=True),
        )
        # What is loaded by now lives as long as the process: take it out of the
        # cyclic collector's full passes, which walked some 200k objects (100-700 ms
        # pauses on 2 busy cores) every few large replies, such as a 1000-query batch.
        gc.freeze()
        hold_steady()  # planners' times independent of what ran before (plugins.allocator)
        supervisor = asyncio.create_task(supervise(state.pool))
        try:
            yield
        finally:
            supervisor.cancel()
            app.state.gridpilot = None
            await run_in_threadpool(app.state.sweep_jobs.close)
            state.warmup.close()
            state.executor.close()
            await run_in_threadpool(state.pool.close)
            state.engine.dispose()

    app = FastAPI(
        title="gridpilot",
        version=getattr(plugins, "__version__", "0.1.0"),
        description=DESCRIPTION,
        lifespan=lifespan,
        # Served by install_web from the package's own assets (no CDN).
        docs_url=None,
        redoc_url=None,
    )
    app.state.gridpilot = None
    app.state.drain = drain
    install_problem_handlers(app)
    install_problem_schema(app)
    # Added inside out: the last one added sees a request first.
    app.add_middleware(
        BodyLimitAndMetricsMiddleware,
        max_body_bytes=settings.max_body_bytes,
        telemetry=telemetry,
    )
    app.add_middleware(OriginGuardMiddleware, allowed_origins=settings.allowed_origins)
    app.add_middleware(
        RateLimitMiddleware,
        per_key=parse_limit(settings.rate_limit_key, setting="rate_limit_key"),
        per_address=parse_limit(settings.rate_limit_address, setting="rate_limit_address"),
    )
    install_cors(app, settings)
    app.add_middleware(SafetyMiddleware, drain=drain)
    app.include_router(routes.plan.router)
    app.include_router(routes.batch.router)
    app.include_router(routes.maps.router)
    # Reads of these routers follow the open_reads setting (maps and calibrations
    # declare their keys route by route).
    reads: dict[str, Any] = {
        "dependencies": [Depends(read_access)],
        "responses": problems(401, 403, 429),
    }
    app.include_router(routes.planners.router, **reads)
    app.include_router(routes.health.router)
    app.include_router(routes.benchmarks.router, **reads)
    app.include_router(routes.episodes.router, **reads)
    app.include_router(routes.calibrations.router)
    app.include_router(routes.patches.router)
    app.include_router(routes.sessions.router)
    app.include_router(routes.navigate.router)
    install_web(app)
    return app

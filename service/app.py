"""The FastAPI application factory.

Nothing is built at import time: :func:`create_app` returns an app whose lifespan
loads the registry, warms the kernels (here, which also fills numba's on-disk cache,
and then in every worker), opens the database, applies or checks the migrations and
starts the worker pool; it all stops when the app stops.
"""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI
from starlette.concurrency import run_in_threadpool

from gridpilot import plugins
from gridpilot.benchmarks.db.base import make_engine, make_session_factory
from gridpilot.benchmarks.db.migrate import head_revision, is_at_head, upgrade
from gridpilot.service import routes
from gridpilot.service.pool import WorkerPool
from gridpilot.service.problems import install_problem_handlers
from gridpilot.service.routes.responses import install_problem_schema
from gridpilot.service.selection import ActiveSelector
from gridpilot.service.sessions import InProcessSessionStore
from gridpilot.service.settings import Settings
from gridpilot.service.state import MapCache, ServiceState
from gridpilot.service.telemetry import BodyLimitAndMetricsMiddleware, Telemetry
from gridpilot.service.web import install_web
from gridpilot.service.worker import load_planners, warm_up

__all__ = ["create_app"]

log = logging.getLogger("gridpilot.service")

DESCRIPTION = """\
Heuristic-search path planning on 2-D occupancy grids.

Plan with a named planner or give a priority and let the selector pick one; grids
come inline (text rows or bit-packed base64) or by the id of a stored map. Errors
are `application/problem+json` (RFC 9457) with a machine `code`.
"""


def _start(settings: Settings, telemetry: Telemetry) -> ServiceState:
    registry = load_planners(settings.extra_planners)
    warm_report = warm_up(registry) if settings.warm else {}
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
    pool = WorkerPool(settings.workers, extra_planners=settings.extra_planners, warm=settings.warm)
    try:
        pool.start()
    except BaseException:
        pool.close()
        engine.dispose()
        raise
    if pool.warm_report:
        warm_report = pool.warm_report
    sessions = make_session_factory(engine)
    return ServiceState(
        settings=settings,
        registry=registry,
        engine=engine,
        sessions=sessions,
        selector=ActiveSelector(sessions),
        pool=pool,
        telemetry=telemetry,
        maps=MapCache(settings.map_cache_size),
        warm_report=warm_report,
        replanning=InProcessSessionStore(settings.max_sessions, settings.session_ttl_s),
    )


def create_app(settings: Settings | None = None) -> FastAPI:
    """A new app for ``settings`` (default: from the environment)."""
    settings = settings if settings is not None else Settings()
    telemetry = Telemetry()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        state = await run_in_threadpool(_start, settings, telemetry)
        app.state.gridpilot = state
        log.info(
            "gridpilot ready: %d planners, %d workers, database %s",
            len(state.registry.planners),
            state.pool.size,
            state.engine.url.render_as_string(hide_password=True),
        )
        try:
            yield
        finally:
            app.state.gridpilot = None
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
    install_problem_handlers(app)
    install_problem_schema(app)
    app.add_middleware(
        BodyLimitAndMetricsMiddleware,
        max_body_bytes=settings.max_body_bytes,
        telemetry=telemetry,
    )
    app.include_router(routes.plan.router)
    app.include_router(routes.maps.router)
    app.include_router(routes.planners.router)
    app.include_router(routes.health.router)
    app.include_router(routes.benchmarks.router)
    app.include_router(routes.calibrations.router)
    app.include_router(routes.patches.router)
    app.include_router(routes.sessions.router)
    app.include_router(routes.navigate.router)
    install_web(app)
    return app

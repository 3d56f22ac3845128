"""The worker supervisor: a task of the app's lifespan that finds planning workers
that died while idle and has the pool replace them, well within a second."""

from __future__ import annotations

import asyncio
import logging

from starlette.concurrency import run_in_threadpool

from gridpilot.service.pool import WorkerPool

__all__ = ["supervise"]

log = logging.getLogger("gridpilot.pool")


async def supervise(pool: WorkerPool, *, every_s: float = 0.2) -> None:
    """Check the pool every ``every_s`` seconds until cancelled."""
    while True:
        await asyncio.sleep(every_s)
        try:
            await run_in_threadpool(pool.replace_dead)
        except Exception:  # the supervisor must outlive any one bad check
            log.exception("checking the planning workers failed")

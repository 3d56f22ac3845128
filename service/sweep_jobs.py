"""Sweeps over HTTP: each one a background job in its own worker process.

``POST /v1/benchmarks/sweeps`` records the sweep and its instances (so the reply
carries its id and planned runs) and starts a process that runs it with the
ordinary runner, which resumes a sweep by skipping every row already stored. The
planner runs happen in that process and its executor's children, never in the
service's process, so plan requests keep their latency. At most
``max_jobs`` run at once. On shutdown the jobs are stopped; a sweep they leave
``running`` is started again when the service next starts, and finishes with the
same rows it would have had.
"""

from __future__ import annotations

import logging
import multiprocessing
from multiprocessing.process import BaseProcess
from typing import Any

from sqlalchemy import select
from sqlalchemy.engine import Engine
from sqlalchemy.exc import DBAPIError

from gridpilot.benchmarks.db.base import make_engine, make_session_factory
from gridpilot.benchmarks.db.results import SweepRecord
from gridpilot.benchmarks.executors import LocalExecutor
from gridpilot.benchmarks.runner import SweepRequest, prepare_sweep, run_sweep
from gridpilot.service.problems import ServiceUnavailableError

__all__ = ["ORIGIN", "SweepJobs"]

#: Provenance ``origin`` of sweeps started over HTTP (the ones a restart resumes).
ORIGIN = "http"
log = logging.getLogger(__name__)


def _run_job(url: str, sweep_id: int, workers: int) -> None:
    # A fresh process: its own engine, registry and executor.
    engine = make_engine(url)
    try:
        run_sweep(SweepRequest(resume=sweep_id), engine=engine, executor=LocalExecutor(workers))
    finally:
        engine.dispose()


class SweepJobs:
    """The running sweep jobs of one service process."""

    def __init__(self, engine: Engine, *, max_jobs: int = 1, workers: int = 1) -> None:
        self.engine, self.max_jobs, self.workers = engine, max_jobs, workers
        self._jobs: dict[int, BaseProcess] = {}
        self._ctx = multiprocessing.get_context("spawn")

    def _reap(self) -> None:
        for sweep_id in [i for i, p in self._jobs.items() if not p.is_alive()]:
            self._jobs.pop(sweep_id).join()

    def running(self, sweep_id: int) -> bool:
        """Whether a job of this process is running the sweep."""
        self._reap()
        return sweep_id in self._jobs

    def _launch(self, sweep_id: int) -> None:
        url = self.engine.url.render_as_string(hide_password=False)
        proc = self._ctx.Process(
            target=_run_job, args=(url, sweep_id, self.workers), name=f"sweep-{sweep_id}"
        )
        proc.start()
        self._jobs[sweep_id] = proc

    def start(self, request: SweepRequest) -> int:
        """Record the sweep and start its job; its id.

        Raises
        ------
        ServiceUnavailableError
            ``max_jobs`` sweeps are running already.
        """
        self._reap()
        if len(self._jobs) >= self.max_jobs:
            raise ServiceUnavailableError(
                f"{len(self._jobs)} sweep job(s) running, the limit is {self.max_jobs}; "
                "try again when one finishes"
            )
        sweep_id = prepare_sweep(
            SweepRequest(**{**_fields(request), "origin": ORIGIN}), engine=self.engine
        )
        if sweep_id not in self._jobs:
            self._launch(sweep_id)
        return sweep_id

    def resume_interrupted(self) -> list[int]:
        """Start a job for every HTTP sweep left ``running`` by an earlier process."""
        try:
            with make_session_factory(self.engine)() as session:
                stmt = select(SweepRecord).where(SweepRecord.status == "running")
                ids = [s.id for s in session.scalars(stmt) if s.provenance.get("origin") == ORIGIN]
        except DBAPIError as exc:  # not migrated yet: /readyz says so; nothing to resume
            log.warning("not resuming sweeps: %s", str(exc).splitlines()[0])
            return []
        for sweep_id in ids[: self.max_jobs]:
            log.info("resuming sweep %s, interrupted by a restart", sweep_id)
            self._launch(sweep_id)
        return ids[: self.max_jobs]

    def close(self) -> None:
        """Stop every job; their sweeps stay ``running`` and resume at the next start."""
        for proc in self._jobs.values():
            proc.terminate()
        for proc in self._jobs.values():
            proc.join(timeout=10)
        self._jobs.clear()


def _fields(request: SweepRequest) -> dict[str, Any]:
    return {f: getattr(request, f) for f in SweepRequest.__dataclass_fields__}

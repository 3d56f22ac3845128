"""A pool of planning worker processes with a hard backstop.

Each worker has the registry loaded and the kernels warm (:mod:`gridpilot.service.worker`).
A request borrows an idle worker, sends it the job and waits at most
``time limit + grace``; a worker still busy after that is killed and replaced in
the background, and the request ends as :class:`BudgetExceededError` (504). The
waiting happens in a small thread pool (pipes polled with a timeout), so the event
loop never blocks and the pool works under any event loop (uvicorn, test clients).

Starting a worker takes seconds (a fresh interpreter importing numpy, numba and the
planners), so the pool keeps ``spares`` warm workers beside its ``size``: a worker
that dies or is killed is replaced by a spare at once, and a new spare is started
in the background. Spares and replacements are only spawned once ``quiet()``
returns (the service passes the kernel warm-up's wait: two unexplained crashes of
the service process came when workers were spawned while its threads compiled
kernels); the workers themselves are spawned before the warm-up begins.
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib
import logging
import multiprocessing
import queue
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from typing import Any

from gridpilot.plugins.errors import BudgetExceededError, GridpilotError, PlannerFault
from gridpilot.service.problems import ServiceUnavailableError, WorkerLostError
from gridpilot.service.worker import PlanJob, PlanOutcome, worker_main

__all__ = ["WorkerPool"]

log = logging.getLogger("gridpilot.pool")


@dataclass(eq=False)
class _Worker:
    process: BaseProcess
    conn: Connection
    pid: int = 0
    warm_report: dict[str, str] = field(default_factory=dict)


def _rebuild_error(module: str, qualname: str, message: str, attrs: dict[str, Any]) -> Exception:
    """The worker's typed error, rebuilt here (a plain GridpilotError if unknown)."""
    cls: Any = GridpilotError
    try:
        found = getattr(importlib.import_module(module), qualname)
        if isinstance(found, type) and issubclass(found, GridpilotError):
            cls = found
    except (ImportError, AttributeError):
        pass
    error: Exception = cls.__new__(cls)
    error.args = (message,)
    error.__dict__.update(attrs)
    return error


class WorkerPool:
    """``size`` planning processes; :meth:`submit` runs a job on one of them."""

    def __init__(
        self,
        size: int,
        *,
        spares: int = 1,
        extra_planners: Sequence[str] = (),
        warm: bool = True,
        start_timeout_s: float = 600.0,
        quiet: Callable[[], object] = lambda: None,
    ) -> None:
        self.size = size
        #: Warm workers kept ready to replace a lost one (see the module docstring).
        self.spares = spares
        self._quiet = quiet
        self._extra = tuple(extra_planners)
        self._warm = warm
        self._start_timeout_s = start_timeout_s
        # spawn, not fork: the service process runs threads and an event loop.
        self._ctx = multiprocessing.get_context("spawn")
        self._idle: queue.SimpleQueue[_Worker] = queue.SimpleQueue()
        self._workers: set[_Worker] = set()
        self._spare: deque[_Worker] = deque()
        self._spares_starting = 0
        self._lock = threading.Lock()
        self._threads = ThreadPoolExecutor(max_workers=4 * size + 4, thread_name_prefix="plan")
        self._closed = False
        self.restarts = 0
        self.replacing = 0  # replacements started and not yet ready
        self.warm_report: dict[str, str] = {}

    # -- lifecycle ---------------------------------------------------------------

    def _spawn(self) -> _Worker:
        parent, child = self._ctx.Pipe(duplex=True)
        process = self._ctx.Process(
            target=worker_main,
            args=(child, self._extra, self._warm),
            name="gridpilot-worker",
            daemon=True,
        )
        process.start()
        child.close()
        return _Worker(process, parent)

    def _await_ready(self, worker: _Worker) -> None:
        try:
            if not worker.conn.poll(self._start_timeout_s):
                raise TimeoutError("worker did not become ready")
            message = worker.conn.recv()
        except (EOFError, OSError, TimeoutError) as exc:
            self._kill(worker)
            raise ServiceUnavailableError(f"a planning worker failed to start: {exc}") from exc
        _, worker.pid, worker.warm_report = message
        self.warm_report = dict(worker.warm_report)

    def spawn_all(self) -> list[_Worker]:
        """Start every worker process, without waiting for it (see :meth:`start`)."""
        return [self._spawn() for _ in range(self.size)]

    def start(self, fresh: list[_Worker] | None = None) -> None:
        """Wait until each worker (spawned now, or by :meth:`spawn_all`) is warm
        (blocking), then start the spares in the background once ``quiet()`` returns:
        on a first run they would take cores from the kernels' compilation."""
        for worker in fresh if fresh is not None else self.spawn_all():
            self._await_ready(worker)
            with self._lock:
                self._workers.add(worker)
            self._idle.put(worker)
        self._refill_spares()

    def _kill(self, worker: _Worker) -> None:
        if worker.process.is_alive():
            worker.process.kill()
        worker.process.join(timeout=5)
        worker.conn.close()
        with self._lock:
            self._workers.discard(worker)

    def _retire(self, worker: _Worker) -> None:
        """Kill ``worker`` and replace it (once, however many callers notice): by a
        spare at once if one is ready, else by a new process started in the background."""
        with self._lock:
            known = worker in self._workers
            self._workers.discard(worker)
        self._kill(worker)
        if known and not self._swap_in_spare():
            self._replace_later()

    def _swap_in_spare(self) -> bool:
        while True:
            with self._lock:
                if self._closed or not self._spare:
                    return False
                spare = self._spare.popleft()
                alive = spare.process.is_alive()
                if alive:
                    self._workers.add(spare)
                    self.restarts += 1
            if alive:
                self._idle.put(spare)
                log.info("spare worker %d took over; starting a new spare", spare.pid)
                self._refill_spares()
                return True
            self._kill(spare)  # died while waiting: try the next one
            self._refill_spares()

    def _refill_spares(self) -> None:
        """Start spares in the background until ``spares`` are ready or starting."""
        with self._lock:
            missing = self.spares - len(self._spare) - self._spares_starting
            if self._closed or missing <= 0:
                return
            self._spares_starting += missing
        for _ in range(missing):
            threading.Thread(target=self._start_spare, name="gridpilot-spare", daemon=True).start()

    def _spawn_ready(self, what: str) -> _Worker | None:
        """A new worker that said it is ready, after at most five attempts (``None``:
        all failed, or the pool closed meanwhile)."""
        for attempt in range(5):
            self._quiet()
            if self._closed:
                return None
            try:
                worker = self._spawn()
                self._await_ready(worker)
            except Exception:
                if self._closed:  # shutting down: its failure is expected, not news
                    return None
                log.exception("%s failed (attempt %d)", what, attempt + 1)
                time.sleep(1.0 + attempt)
                continue
            return worker
        return None

    def _start_spare(self) -> None:
        try:
            spare = self._spawn_ready("starting a spare worker")
            if spare is None:
                return
            with self._lock:
                keep = not self._closed
                if keep:
                    self._spare.append(spare)
            if not keep:
                self._kill(spare)
        finally:
            with self._lock:
                self._spares_starting -= 1

    def _replace_later(self) -> None:
        with self._lock:
            self.replacing += 1

        def replace() -> None:
            try:
                attempt_replacement()
            finally:
                with self._lock:
                    self.replacing -= 1

        def attempt_replacement() -> None:
            worker = self._spawn_ready("replacing a planning worker")
            if worker is None:
                return
            with self._lock:
                if self._closed:
                    self._kill(worker)
                    return
                self._workers.add(worker)
                self.restarts += 1
            self._idle.put(worker)

        threading.Thread(target=replace, name="gridpilot-respawn", daemon=True).start()

    def close(self) -> None:
        """Stop every worker (politely, then by force)."""
        with self._lock:
            self._closed = True
            workers = list(self._workers) + list(self._spare)
            self._spare.clear()
        for worker in workers:
            with contextlib.suppress(OSError):
                worker.conn.send(None)
        deadline = time.monotonic() + 3.0
        for worker in workers:
            worker.process.join(timeout=max(0.0, deadline - time.monotonic()))
            self._kill(worker)
        self._threads.shutdown(wait=False, cancel_futures=True)

    def replace_dead(self) -> int:
        """Kill-and-replace every worker whose process died while idle (the supervisor
        calls this a few times a second); returns how many were found."""
        with self._lock:
            dead = [w for w in self._workers if not w.process.is_alive()]
            dead_spares = [w for w in self._spare if not w.process.is_alive()]
            for spare in dead_spares:
                self._spare.remove(spare)
        for worker in dead:
            log.warning("planning worker %d died: replacing it", worker.pid)
            self._retire(worker)
        for spare in dead_spares:
            log.warning("spare worker %d died: starting another", spare.pid)
            self._kill(spare)
        if dead_spares:
            self._refill_spares()
        return len(dead)

    # -- state -------------------------------------------------------------------

    @property
    def alive(self) -> int:
        with self._lock:
            return sum(1 for w in self._workers if w.process.is_alive())

    @property
    def pids(self) -> list[int]:
        with self._lock:
            return sorted(w.pid for w in self._workers)

    @property
    def spares_ready(self) -> int:
        """Spare workers warm and waiting."""
        with self._lock:
            return sum(1 for w in self._spare if w.process.is_alive())

    @property
    def spare_pids(self) -> list[int]:
        with self._lock:
            return sorted(w.pid for w in self._spare)

    # -- work --------------------------------------------------------------------

    def run(self, job: PlanJob, *, timeout_s: float, queue_timeout_s: float) -> PlanOutcome:
        """Run ``job`` on an idle worker (blocking); see the module docstring."""
        if self._closed:
            raise ServiceUnavailableError("the service is shutting down")
        deadline = time.monotonic() + queue_timeout_s
        while True:
            try:
                worker = self._idle.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                raise ServiceUnavailableError(
                    f"every planning worker stayed busy for {queue_timeout_s:g} s; retry later"
                ) from None
            with self._lock:
                known = worker in self._workers
            if known and worker.process.is_alive():
                break
            self._retire(worker)  # died while idle, before the supervisor saw it
        try:
            worker.conn.send(job)
            if not worker.conn.poll(timeout_s):
                log.warning("worker %d overran %.3f s: killed", worker.pid, timeout_s)
                self._retire(worker)
                raise BudgetExceededError(
                    f"planner {job.planner!r} ignored its time limit of {job.time_limit_ms:g} ms "
                    f"and was stopped after {timeout_s:.3f} s; its worker was replaced"
                )
            reply: tuple[Any, ...] = worker.conn.recv()
        except (EOFError, OSError) as exc:
            self._retire(worker)
            raise WorkerLostError(
                f"the planning worker running {job.planner!r} died before it replied "
                f"({str(exc) or 'its process ended'}); it is being replaced, retry the request"
            ) from None
        self._idle.put(worker)
        kind = reply[0]
        if kind == "ok":
            outcome: PlanOutcome = reply[1]
            return outcome
        if kind == "error":
            raise _rebuild_error(*reply[1:])
        _kind, exc_type, trace = reply
        log.error(
            "planner %r raised %s in worker %d:\n%s", job.planner, exc_type, worker.pid, trace
        )
        raise PlannerFault(
            job.planner, f"raised an unexpected {exc_type}; the server's log has the traceback"
        )

    async def submit(
        self, job: PlanJob, *, timeout_s: float, queue_timeout_s: float
    ) -> PlanOutcome:
        """:meth:`run` off the event loop."""
        loop = asyncio.get_running_loop()
        return await loop.run_in_executor(
            self._threads,
            lambda: self.run(job, timeout_s=timeout_s, queue_timeout_s=queue_timeout_s),
        )

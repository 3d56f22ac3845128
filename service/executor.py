"""Where a plan runs: a thread of the service process, or a worker process.

A planner whose class declares ``Execution.THREAD`` (its kernels release the GIL
and it polls its budget between slices) runs on a thread pool here, with no pipe
hop; it is stopped by its cooperative budget. Every other planner runs in the
worker pool (:mod:`gridpilot.service.pool`), whose hard kill is the backstop for
code that ignores its budget. Callers use one method, whatever the mode::

    outcome = await state.executor.run(task)

A threaded plan that overruns ``time limit + grace`` is answered as
:class:`BudgetExceededError` (504) at once; its thread cannot be killed and ends
with its budget check, which the conformance suite holds THREAD planners to.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import pydantic

from gridpilot.plugins.capabilities import Execution
from gridpilot.plugins.contract import Budget, Problem
from gridpilot.plugins.errors import BudgetExceededError, GridpilotError
from gridpilot.plugins.harness import PlanOutcome, plan_many
from gridpilot.plugins.registry import Registry
from gridpilot.service.pool import WorkerPool
from gridpilot.service.problems import ServiceUnavailableError
from gridpilot.service.warmup import Warmup
from gridpilot.service.worker import PlanJob, execute, pack_grid

__all__ = ["PlanExecutor", "PlanTask"]

log = logging.getLogger("gridpilot.executor")

#: A batch is cut into about this many chunks per planning thread (so the threads
#: stay busy when queries differ in size), of at least _MIN_CHUNK queries each.
_CHUNKS_PER_THREAD, _MIN_CHUNK = 4, 16


@dataclass(frozen=True, slots=True)
class PlanTask:
    """One checked plan to run: the problem is checked, the params parsed, once."""

    planner: str
    problem: Problem
    params: pydantic.BaseModel
    time_limit_ms: float
    max_expansions: int | None = None
    measure: str = "once"  #: ``once`` or ``paper``
    memory: bool = False  #: with ``once``: measure memory_kb in a further run
    packed: bytes | None = None  #: the grid bit-packed, when already known

    def budget(self) -> Budget:
        return Budget(time_limit_ms=self.time_limit_ms, max_expansions=self.max_expansions)

    def limited(self, time_limit_ms: float) -> PlanTask:
        """This task with another time limit. Spelled out here, beside the fields, so a
        new field is not forgotten (``dataclasses.replace`` inspects them on every call)."""
        return PlanTask(
            self.planner, self.problem, self.params, time_limit_ms, self.max_expansions,
            self.measure, self.memory, self.packed,
        )  # fmt: skip


class PlanExecutor:
    """Runs :class:`PlanTask` values on threads or worker processes (module docstring).

    Parameters
    ----------
    threads
        Size of the thread pool for THREAD planners.
    pool
        The worker processes for PROCESS planners.
    warmup
        Compile state: a planner still compiling is refused with a 503.
    """

    def __init__(
        self,
        registry: Registry,
        *,
        threads: int,
        pool: WorkerPool,
        warmup: Warmup,
        grace_ms: float,
        queue_timeout_ms: float,
        paper_repeats: int = 5,
    ) -> None:
        self.registry = registry
        self.threads = threads
        self.pool = pool
        self.warmup = warmup
        self.grace_ms = grace_ms
        self.queue_timeout_ms = queue_timeout_ms
        self.paper_repeats = paper_repeats
        self._threads = ThreadPoolExecutor(
            max_workers=threads, thread_name_prefix="gridpilot-plan"
        )

    def mode(self, planner: str) -> Execution:
        """Where ``planner`` runs, as its class declares."""
        return self.registry.get(planner).capabilities.execution

    def _run_here(self, task: PlanTask, queued_ns: int) -> PlanOutcome:
        waited_ms = (time.perf_counter_ns() - queued_ns) / 1e6
        if waited_ms > self.queue_timeout_ms:
            raise ServiceUnavailableError(
                f"every planning thread stayed busy for {waited_ms / 1000:.1f} s; retry later"
            )
        return execute(
            self.registry.get(task.planner),
            task.problem,
            task.params,
            task.budget(),
            measure=task.measure,
            memory=task.memory,
            repeats=self.paper_repeats,
        )

    def _job(self, task: PlanTask) -> PlanJob:
        grid = task.problem.grid
        return PlanJob(
            planner=task.planner,
            params=task.params.model_dump(mode="json"),
            width=grid.width,
            height=grid.height,
            packed=task.packed if task.packed is not None else pack_grid(grid),
            start=task.problem.start,
            goal=task.problem.goal,
            movement=str(task.problem.movement),
            heuristic=str(task.problem.heuristic),
            time_limit_ms=task.time_limit_ms,
            max_expansions=task.max_expansions,
            measure_memory=task.memory,
            measure=task.measure,
            repeats=self.paper_repeats,
        )

    def _timeout_s(self, task: PlanTask) -> float:
        # Every mode fits in the limit: plan_paper bounds its whole protocol by it, and
        # plan_once's memory run gets what the timed run left.
        return (task.time_limit_ms + self.grace_ms) / 1000.0

    def run_sync(self, task: PlanTask) -> PlanOutcome:
        """:meth:`run`, blocking, in the calling thread: a batch's planning thread, or the
        event loop itself for a plan small enough to run there (``planning.run_task``)."""
        self.warmup.check(task.planner)
        if self.mode(task.planner) is Execution.THREAD:
            return self._run_here(task, time.perf_counter_ns())
        return self.pool.run(
            self._job(task),
            timeout_s=self._timeout_s(task),
            queue_timeout_s=self.queue_timeout_ms / 1000.0,
        )

    async def run(self, task: PlanTask) -> PlanOutcome:
        """Run ``task`` where its planner declares it may run; never on the event loop."""
        self.warmup.check(task.planner)
        if self.mode(task.planner) is not Execution.THREAD:
            return await self.pool.submit(
                self._job(task),
                timeout_s=self._timeout_s(task),
                queue_timeout_s=self.queue_timeout_ms / 1000.0,
            )
        loop = asyncio.get_running_loop()
        future = loop.run_in_executor(self._threads, self._run_here, task, time.perf_counter_ns())
        timeout = self._timeout_s(task) + self.queue_timeout_ms / 1000.0
        try:
            return await asyncio.wait_for(asyncio.shield(future), timeout)
        except TimeoutError:
            log.warning("planner %s overran %.3f s in a thread", task.planner, timeout)
            raise BudgetExceededError(
                f"planner {task.planner!r} did not stop at its time limit of "
                f"{task.time_limit_ms:g} ms; the request was answered after {timeout:.3f} s"
            ) from None

    async def run_many(self, tasks: Sequence[PlanTask]) -> list[PlanOutcome | GridpilotError]:
        """Run ``tasks`` in order, spread over the threads; a failing task fails alone."""
        if not tasks:
            return []
        chunks = max(1, min(self.threads, len(tasks)))
        size = -(-len(tasks) // chunks)
        parts = [tasks[i : i + size] for i in range(0, len(tasks), size)]
        loop = asyncio.get_running_loop()
        futures = [loop.run_in_executor(self._threads, self._run_part, part) for part in parts]
        results: list[PlanOutcome | GridpilotError] = []
        for done in await asyncio.gather(*futures):
            results.extend(done)
        return results

    def _run_part(self, tasks: Sequence[PlanTask]) -> list[PlanOutcome | GridpilotError]:
        out: list[PlanOutcome | GridpilotError] = []
        for task in tasks:
            try:
                out.append(self.run_sync(task))
            except GridpilotError as exc:
                out.append(exc)
        return out

    async def run_batch(
        self,
        planner: str,
        problems: Sequence[Problem],
        params: pydantic.BaseModel,
        budget: Budget,
        *,
        deadline_ns: int,
    ) -> list[PlanOutcome | GridpilotError]:
        """Many checked problems for one planner, in order; a failing one fails alone.

        A THREAD planner runs them in chunks on the planning threads, each chunk one
        :func:`~gridpilot.plugins.harness.plan_many` call (so a thread reuses its
        working arrays and the map's padded grid from query to query); ``deadline_ns``
        bounds them all. Any other planner's queries go to the worker pool one by one.
        """
        if not problems:
            return []
        try:
            self.warmup.check(planner)
        except GridpilotError as exc:
            return [exc] * len(problems)
        if self.mode(planner) is not Execution.THREAD:
            limit = budget.time_limit_ms
            assert limit is not None, "the service always sets a time limit"
            tasks = [PlanTask(planner, p, params, limit, budget.max_expansions) for p in problems]
            turns = asyncio.Semaphore(
                max(1, self.pool.size)
            )  # a job waits for a worker, not a queue
            return list(await asyncio.gather(*(self._submit(t, turns) for t in tasks)))
        chunk = max(_MIN_CHUNK, -(-len(problems) // (_CHUNKS_PER_THREAD * self.threads)))
        loop = asyncio.get_running_loop()
        queued = time.perf_counter_ns()
        futures = [
            loop.run_in_executor(
                self._threads,
                self._run_chunk,
                planner,
                problems[i : i + chunk],
                params,
                budget,
                deadline_ns,
                queued,
            )
            for i in range(0, len(problems), chunk)
        ]
        timeout = max(0.0, (deadline_ns - time.perf_counter_ns()) / 1e9) + self.grace_ms / 1000
        try:
            parts = await asyncio.wait_for(asyncio.shield(asyncio.gather(*futures)), timeout)
        except TimeoutError:
            log.warning("planner %s overran a batch's time limit in a thread", planner)
            raise BudgetExceededError(
                f"planner {planner!r} did not stop at the batch's time limit; the request "
                f"was answered after {timeout:.3f} s"
            ) from None
        return [outcome for part in parts for outcome in part]

    async def _submit(
        self, task: PlanTask, turns: asyncio.Semaphore
    ) -> PlanOutcome | GridpilotError:
        async with turns:
            try:
                return await self.run(task)
            except GridpilotError as exc:
                return exc

    def _run_chunk(
        self,
        planner: str,
        problems: Sequence[Problem],
        params: pydantic.BaseModel,
        budget: Budget,
        deadline_ns: int,
        queued_ns: int,
    ) -> list[PlanOutcome | GridpilotError]:
        waited_ms = (time.perf_counter_ns() - queued_ns) / 1e6
        if waited_ms > self.queue_timeout_ms:
            busy = ServiceUnavailableError(
                f"every planning thread stayed busy for {waited_ms / 1000:.1f} s; retry later"
            )
            return [busy] * len(problems)
        chosen = self.registry.get(planner)
        return plan_many(chosen, problems, params, budget, deadline_ns=deadline_ns)

    def close(self) -> None:
        self._threads.shutdown(wait=False, cancel_futures=True)

    def describe(self) -> dict[str, Any]:
        """Pool sizes, for ``/metrics`` and ``/readyz``."""
        return {"threads": self.threads, "processes": self.pool.size}

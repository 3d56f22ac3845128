"""Where planner runs execute: local worker processes or a Dask cluster.

A :class:`Task` is one planner on one instance, self-contained and picklable (the
grid travels bit-packed). :func:`run_task` measures it through
:func:`gridpilot.plugins.harness.measure` and turns every failure into an outcome, so no
case is ever dropped. Executors only run tasks and hand the outcomes back to the
caller's callback, in the caller's process: the runner is the single writer.

* :class:`LocalExecutor`: ``workers`` processes, each running one task at a time so
  a timing is never disturbed by another run in the same process. A task that
  overruns its hard timeout has its worker killed and replaced; a worker that dies
  is reported as an ``error`` outcome.
* :class:`DaskExecutor`: ``dask.distributed`` (a scheduler address, or a
  ``LocalCluster`` of single-threaded worker processes when none is given).
"""

from __future__ import annotations

import contextlib
import logging
import math
import multiprocessing as mp
import os
import queue
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

__all__ = ["DaskExecutor", "Executor", "LocalExecutor", "Outcome", "Task", "run_task"]

log = logging.getLogger(__name__)

Outcome = dict[str, Any]
OnResult = Callable[["Task", Outcome], None]


@dataclass(frozen=True, slots=True)
class Task:
    """One planner on one instance, with everything a remote worker needs."""

    instance_id: str
    setting: str
    planner: str
    params: dict[str, Any]
    params_hash: str
    width: int
    height: int
    bits: str
    start: tuple[int, int]
    goal: tuple[int, int]
    movement: str
    heuristic: str
    repeats: int
    time_limit_ms: float | None
    optimal_cost: float | None
    hard_timeout: float | None = None  #: seconds; default from the repeats and time limit

    @property
    def key(self) -> tuple[str, str, str]:
        return (self.instance_id, self.planner, self.params_hash)

    def hard_timeout_s(self) -> float:
        """Wall-clock limit after which the run is stopped from outside."""
        if self.hard_timeout is not None:
            return self.hard_timeout
        per_call = (self.time_limit_ms or 60_000.0) / 1000.0
        return (self.repeats + 2) * per_call + 60.0


def _none_if_nan(x: float | None) -> float | None:
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else x


def run_task(task: Task) -> Outcome:
    """Measure ``task`` (in whatever process runs it); never raises."""
    from gridpilot.plugins.contract import Budget, Problem
    from gridpilot.plugins.errors import GridpilotError, PlannerFault
    from gridpilot.plugins.grid import Grid, Heuristic, Movement
    from gridpilot.plugins.harness import measure
    from gridpilot.plugins.registry import default_registry

    t0 = time.perf_counter()
    base: Outcome = {"planner_version": "?", "repeats": task.repeats, "pid": os.getpid()}
    try:
        planner = default_registry().get(task.planner)
        base["planner_version"] = str(planner.version)
        params = planner.parse_params(task.params)
        grid = Grid.from_bits(task.width, task.height, task.bits, max_cells=None)
        problem = Problem(
            grid, task.start, task.goal, Movement(task.movement), Heuristic(task.heuristic)
        )
        budget = Budget(time_limit_ms=task.time_limit_ms)
        m = measure(
            planner, problem, params, budget, repeats=task.repeats, optimal_cost=task.optimal_cost
        ).metrics
    except PlannerFault as exc:
        return {
            **base,
            "status": "fault",
            "error": str(exc),
            "wall_time_s": time.perf_counter() - t0,
        }
    except GridpilotError as exc:
        return {
            **base,
            "status": "error",
            "error": f"{type(exc).__name__}: {exc}",
            "wall_time_s": time.perf_counter() - t0,
        }
    except Exception as exc:
        tb = "".join(traceback.format_exception(exc)[-4:])
        return {
            **base,
            "status": "error",
            "error": f"{type(exc).__name__}: {exc}\n{tb}",
            "wall_time_s": time.perf_counter() - t0,
        }
    return {
        **base,
        "status": str(m.status),
        "error": None,
        "solving_time_ms": m.solving_time_ms,
        "solving_time_ms_mean": m.solving_time_ms_mean,
        "solving_time_ms_std": m.solving_time_ms_std,
        "solving_time_ms_min": m.solving_time_ms_min,
        "solving_time_ms_max": m.solving_time_ms_max,
        "memory_kb": m.memory_kb,
        "path_cost": _none_if_nan(m.path_cost),
        "path_length": m.path_length,
        "optimal_cost": m.optimal_cost,
        "suboptimality": m.suboptimality,
        "expansions": m.expansions,
        "generated": m.generated,
        "touched": m.touched,
        "peak_open": m.peak_open,
        "lookahead_iterations": m.lookahead_iterations,
        "replans": m.replans,
        "solutions": [
            {
                "epsilon": s.epsilon,
                "cost": s.cost,
                "elapsed_ms": s.elapsed_ms,
                "expansions": s.expansions,
            }
            for s in m.solutions
        ],
        "extras": {k: float(v) for k, v in m.extras.items()},
        "wall_time_s": time.perf_counter() - t0,
    }


class Executor:
    """Runs tasks and calls ``on_result(task, outcome)`` in the caller's process."""

    def run(self, tasks: Iterable[Task], on_result: OnResult) -> None:
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:
        return {}


def _worker_main(inbox: Any, outbox: Any, parent_pid: int) -> None:
    # Orphaned workers (their parent was killed) notice and leave instead of lingering.
    while True:
        try:
            item = inbox.get(timeout=1.0)
        except queue.Empty:
            if os.getppid() != parent_pid:
                return
            continue
        if item is None:
            return
        seq, task = item
        outbox.put((os.getpid(), seq, run_task(task)))


@dataclass
class _Worker:
    process: Any
    inbox: Any
    busy: tuple[int, Task, float] | None = None  # (seq, task, started)


class LocalExecutor(Executor):
    """A pool of worker processes, one task per worker at a time, with hard timeouts."""

    def __init__(self, workers: int | None = None) -> None:
        self.workers = max(1, workers or (os.cpu_count() or 1))
        self._ctx = mp.get_context("spawn")

    def describe(self) -> dict[str, Any]:
        return {"executor": "local", "workers": self.workers}

    def _spawn(self, outbox: Any) -> _Worker:
        inbox = self._ctx.Queue()
        proc = self._ctx.Process(
            target=_worker_main, args=(inbox, outbox, os.getpid()), daemon=True
        )
        proc.start()
        return _Worker(proc, inbox)

    def run(self, tasks: Iterable[Task], on_result: OnResult) -> None:
        pending = list(tasks)
        pending.reverse()  # pop() from the end keeps the given order
        if not pending:
            return
        outbox = self._ctx.Queue()
        pool = [self._spawn(outbox) for _ in range(min(self.workers, len(pending)))]
        by_pid = {w.process.pid: w for w in pool}
        seq = 0

        def deliver(message: tuple[int, int, Outcome]) -> None:
            pid, done_seq, outcome = message
            w = by_pid.get(pid)
            if w is not None and w.busy is not None and w.busy[0] == done_seq:
                task = w.busy[1]
                w.busy = None
                on_result(task, outcome)

        try:
            while pending or any(w.busy for w in pool):
                for w in pool:
                    if w.busy is None and pending:
                        task = pending.pop()
                        w.busy = (seq, task, time.monotonic())
                        w.inbox.put((seq, task))
                        seq += 1
                with contextlib.suppress(queue.Empty):
                    deliver(outbox.get(timeout=0.2))
                now = time.monotonic()
                for i, w in enumerate(pool):
                    if w.busy is None:
                        continue
                    _, task, started = w.busy
                    overdue = now - started > task.hard_timeout_s()
                    if not overdue and w.process.is_alive():
                        continue
                    if overdue:
                        w.process.kill()
                        limit = task.hard_timeout_s()
                        error = f"killed after {now - started:.1f} s (hard limit {limit:.0f} s)"
                        status = "timeout"
                    else:
                        # It may have posted its result just before dying: drain first.
                        time.sleep(0.05)
                        while True:
                            try:
                                deliver(outbox.get_nowait())
                            except queue.Empty:
                                break
                        if w.busy is None:
                            continue
                        error = f"worker process died (exit code {w.process.exitcode})"
                        status = "error"
                    w.busy = None
                    w.process.join(timeout=5)
                    del by_pid[w.process.pid]
                    fresh = self._spawn(outbox)
                    pool[i] = fresh
                    by_pid[fresh.process.pid] = fresh
                    on_result(
                        task,
                        {
                            "status": status,
                            "error": error,
                            "planner_version": "?",
                            "repeats": task.repeats,
                            "wall_time_s": now - started,
                        },
                    )
        finally:
            for w in pool:
                if w.process.is_alive():
                    w.inbox.put(None)
            for w in pool:
                w.process.join(timeout=5)
                if w.process.is_alive():
                    w.process.kill()


class DaskExecutor(Executor):
    """``dask.distributed``: tasks go to the cluster, outcomes come back to the writer."""

    def __init__(self, scheduler: str | None = None, workers: int | None = None) -> None:
        self.scheduler = scheduler
        self.workers = max(1, workers or (os.cpu_count() or 1))

    def describe(self) -> dict[str, Any]:
        return {
            "executor": "dask",
            "scheduler": self.scheduler or "LocalCluster",
            "workers": self.workers,
        }

    def run(self, tasks: Iterable[Task], on_result: OnResult) -> None:
        import distributed

        # distributed is only partly typed; treat it as dynamic here.
        dist: Any = distributed
        Client, LocalCluster, as_completed = dist.Client, dist.LocalCluster, dist.as_completed

        items = list(tasks)
        if not items:
            return
        cluster = None
        if self.scheduler is None:
            cluster = LocalCluster(
                n_workers=self.workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
            )
            client = Client(cluster)
        else:
            client = Client(self.scheduler)
        try:
            submitted = [(client.submit(run_task, t, pure=False), t) for t in items]
            task_of = {f.key: t for f, t in submitted}
            for future in as_completed([f for f, _ in submitted]):
                task = task_of[future.key]
                try:
                    outcome = future.result()
                except Exception as exc:  # the worker died or the task could not run
                    outcome = {
                        "status": "error",
                        "error": f"dask: {type(exc).__name__}: {exc}",
                        "planner_version": "?",
                        "repeats": task.repeats,
                    }
                on_result(task, outcome)
                future.release()
        finally:
            client.close()
            if cluster is not None:
                cluster.close()

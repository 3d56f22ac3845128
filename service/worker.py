"""The planning worker: a process with the registry loaded and the kernels warm.

It reads :class:`PlanJob` values from its pipe, runs them through the measuring
harness and writes back :class:`PlanOutcome` values. It imports no web or database
code, so that spawning a replacement is quick. Grids travel bit-packed (bytes) and
paths come back as int32 arrays: no per-cell Python objects cross the pipe.
"""

from __future__ import annotations

import importlib
import os
import signal
import traceback
from collections.abc import Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

import numpy as np

from gridpilot.plugins.allocator import hold_steady
from gridpilot.plugins.capabilities import Execution
from gridpilot.plugins.contract import Budget, Planner, Problem
from gridpilot.plugins.errors import GridpilotError, InputError
from gridpilot.plugins.grid import Grid, Heuristic, Movement
from gridpilot.plugins.harness import PlanOutcome, measure, plan_many, plan_once, plan_paper
from gridpilot.plugins.registry import BrokenPlugin, PlannerInfo, Registry, load_registry

__all__ = [
    "PlanJob",
    "PlanOutcome",
    "execute",
    "load_planners",
    "pack_grid",
    "run_job",
    "unpack_grid",
    "warm_planner",
    "warm_up",
    "worker_main",
]


@dataclass(frozen=True, slots=True)
class PlanJob:
    """One plan request as the worker receives it (already validated by the service)."""

    planner: str
    params: dict[str, Any]
    width: int
    height: int
    packed: bytes  #: ``np.packbits`` of the cells, row-major
    start: tuple[int, int]
    goal: tuple[int, int]
    movement: str
    heuristic: str
    time_limit_ms: float
    max_expansions: int | None
    measure_memory: bool
    measure: str = "once"  #: ``once`` (one run) or ``paper`` (the full protocol)
    repeats: int = 5  #: timed runs of the paper protocol


def pack_grid(grid: Grid) -> bytes:
    return np.packbits(grid.blocked, axis=None).tobytes()


def unpack_grid(width: int, height: int, packed: bytes) -> Grid:
    flat = np.unpackbits(np.frombuffer(packed, dtype=np.uint8), count=width * height)
    return Grid(flat.reshape(height, width).view(np.bool_))


def load_planners(extra: Sequence[str] = ()) -> Registry:
    """The entry-point registry plus ``module:Class`` planners named in ``extra``.

    An extra planner that fails to import or is not a planner is listed as broken,
    as a bad entry point would be.
    """
    registry = load_registry()
    if not extra:
        return registry
    planners = dict(registry.planners)
    broken = list(registry.broken)
    for spec in extra:
        module_name, _, attr = spec.partition(":")
        try:
            cls = getattr(importlib.import_module(module_name), attr)
            if not (isinstance(cls, type) and issubclass(cls, Planner)):
                raise TypeError(f"{spec} is not a gridpilot.plugins.contract.Planner subclass")
            cls.Params()
            planners[cls.name] = PlannerInfo(cls.name, cls(), "(extra)", "0", spec)
        except Exception as exc:
            broken.append(BrokenPlugin(spec, "(extra)", "0", spec, f"{type(exc).__name__}: {exc}"))
    return Registry(planners, tuple(broken))


def _warm_problems() -> list[Problem]:
    # A tiny maze with a reachable goal, and one whose goal is walled in: between
    # them every kernel a plan can reach (search, path extraction, flood fill) compiles.
    rows = np.zeros((8, 8), dtype=np.bool_)
    rows[3, 1:7] = True
    walled = rows.copy()
    walled[5:8, 5] = True
    walled[5, 5:8] = True
    return [
        Problem(Grid(rows), (0, 0), (7, 7)),
        Problem(Grid(rows), (0, 0), (7, 7), Movement.FOUR, Heuristic.EUCLIDEAN),
        Problem(Grid(walled), (0, 0), (7, 7)),
    ]


def warm_planner(planner: Planner) -> str:
    """Run ``planner`` on tiny problems (compiling its kernels); ``"ok"`` or the error."""
    try:
        params = planner.Params()
        warmed = 0
        for problem in _warm_problems():
            budget = Budget(time_limit_ms=60_000)
            try:
                measure(planner, problem, params, budget, warmup=False)
            except InputError:
                continue  # e.g. a movement model this planner does not handle
            plan_many(planner, [problem], params, budget)  # its batch path's kernels too
            warmed += 1
        return "ok" if warmed else "no warm-up problem suits this planner"
    except Exception as exc:
        return f"{type(exc).__name__}: {exc}"


def warm_up(registry: Registry, only: Execution | None = None) -> dict[str, str]:
    """Warm every planner (or those whose declared execution is ``only``)."""
    return {
        info.name: warm_planner(info.planner)
        for info in registry
        if only is None or info.planner.capabilities.execution is only
    }


def execute(
    planner: Planner,
    problem: Problem,
    params: Any,
    budget: Budget,
    *,
    measure: str = "once",
    memory: bool = False,
    repeats: int = 5,
) -> PlanOutcome:
    """One checked run (:func:`plan_once`) or the paper's protocol (:func:`plan_paper`)."""
    if measure == "paper":
        return plan_paper(planner, problem, params, budget, repeats=repeats)
    return plan_once(planner, problem, params, budget, memory=memory)


def run_job(registry: Registry, job: PlanJob) -> PlanOutcome:
    """Plan ``job`` within its time limit and measure it as it asks (:func:`execute`)."""
    planner = registry.get(job.planner)
    params = planner.parse_params(job.params)
    grid = unpack_grid(job.width, job.height, job.packed)
    problem = Problem(grid, job.start, job.goal, Movement(job.movement), Heuristic(job.heuristic))
    budget = Budget(time_limit_ms=job.time_limit_ms, max_expansions=job.max_expansions)
    return execute(
        planner,
        problem,
        params,
        budget,
        measure=job.measure,
        memory=job.measure_memory,
        repeats=job.repeats,
    )


def worker_main(conn: Connection, extra_planners: Sequence[str], warm: bool) -> None:
    """Process entry point: load, warm, say ready, then serve jobs until told to stop."""
    # Ctrl-C reaches the whole process group; the service stops its workers itself.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    hold_steady()  # planners' times independent of what ran before (plugins.allocator)
    registry = load_planners(extra_planners)
    # Threaded planners run in the service process: a worker warms only its own kind.
    report = warm_up(registry, Execution.PROCESS) if warm else {}
    conn.send(("ready", os.getpid(), report))
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return  # the service went away
        if job is None:
            return
        reply: tuple[Any, ...]
        try:
            reply = ("ok", run_job(registry, job))
        except GridpilotError as exc:
            # Custom __init__ signatures do not survive pickling: send the class, the
            # message and the attributes, and rebuild the error on the other side.
            attrs = {k: v for k, v in vars(exc).items() if not k.startswith("_")}
            reply = ("error", type(exc).__module__, type(exc).__qualname__, str(exc), attrs)
        except Exception as exc:
            # The traceback is for the server's log; the client is told the type only
            # (messages of arbitrary exceptions may hold paths of this machine).
            reply = ("crash", type(exc).__name__, traceback.format_exc(limit=8))
        conn.send(reply)

"""From a plan request to a reply: resolve the grid, check the problem, choose the
planner, run it where it may run, shape the outcome. No algorithm logic.

A small plan (at most ``loop_plan_cells`` cells, a planner that declares
``Execution.THREAD`` and was warmed at start, one run without a memory run) runs on
the event loop: such a search takes tens of microseconds, less than the hop to a
planning thread and back. Its time limit there is ``loop_plan_ms``; a search that
needs more is run again on a planning thread with what is left of the request's
limit, so the loop is never held longer than that (plus one slice of its work).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from starlette.concurrency import run_in_threadpool

from gridpilot.benchmarks.db.grids import to_grid
from gridpilot.benchmarks.db.owners import get_map
from gridpilot.plugins.capabilities import Execution
from gridpilot.plugins.contract import Problem, Status
from gridpilot.plugins.formats import grid_from_rows
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.harness import PlanOutcome
from gridpilot.selector import Decision, PaperSelector, Selector
from gridpilot.selector.planning import PlanReport
from gridpilot.service.executor import PlanTask
from gridpilot.service.problems import MapNotFoundError, TimeLimitError
from gridpilot.service.schemas import BitsGrid, MapRef, PlanRequest, RowsGrid
from gridpilot.service.state import ServiceState

__all__ = [
    "decode_grid",
    "load_map",
    "plan",
    "resolve_problem",
    "run_task",
    "select",
    "selector_for",
    "time_limit",
]

# Grids above this many cells are decoded off the event loop.
_OFFLOAD_CELLS = 250_000


_ROW_CHARS = b".#@"
_FREE = ord(".")


def _rows_fast(rows: list[str], max_cells: int) -> Grid | None:
    # The hot path of inline plans: one join, a check that every byte is one of
    # ".#@" (bytes.translate deletes them all), one comparison over the cells.
    # Anything unusual (ragged rows, odd characters, too many cells) returns None and
    # the full parser reports it with its line and column.
    if not rows or not rows[0]:
        return None
    width = len(rows[0])
    if width * len(rows) > max_cells or not all(map(width.__eq__, map(len, rows))):
        return None
    try:
        text = "".join(rows).encode("ascii")
    except UnicodeEncodeError:
        return None
    if text.translate(None, _ROW_CHARS):
        return None
    data = np.frombuffer(text, dtype=np.uint8)
    return Grid((data != _FREE).reshape(len(rows), width))


def decode_grid(spec: RowsGrid | BitsGrid, *, max_cells: int) -> Grid:
    """The grid an inline spec describes (typed errors on bad input)."""
    if isinstance(spec, RowsGrid):
        grid = _rows_fast(spec.rows, max_cells)
        if grid is not None:
            return grid
        return grid_from_rows(spec.rows, max_cells=max_cells)
    return Grid.from_bits(spec.width, spec.height, spec.bits, max_cells=max_cells)


def _spec_cells(spec: RowsGrid | BitsGrid) -> int:
    if isinstance(spec, RowsGrid):
        return len(spec.rows) * (len(spec.rows[0]) if spec.rows else 0)
    return max(spec.width, 0) * max(spec.height, 0)


def _load_map_sync(state: ServiceState, map_id: str) -> tuple[Grid, bytes]:
    with state.sessions() as session:
        record = get_map(session, grid_id=map_id)
        if record is None:
            raise MapNotFoundError(map_id)
        grid, packed = to_grid(record), bytes(record.data)
    state.maps.put(map_id, grid, packed)
    return grid, packed


async def load_map(state: ServiceState, map_id: str) -> tuple[Grid, bytes]:
    """A stored map, decoded (cached by id)."""
    cached = state.maps.get(map_id)
    if cached is not None:
        return cached
    return await run_in_threadpool(_load_map_sync, state, map_id)


async def resolve_problem(
    state: ServiceState, request: PlanRequest
) -> tuple[Problem, bytes | None, MapRef | None]:
    """The checked problem, the packed cells if already known, and the map used."""
    max_cells = state.settings.max_cells
    packed: bytes | None = None
    ref = None
    if request.map_id is not None:
        grid, packed = await load_map(state, request.map_id)
        ref = MapRef(id=request.map_id, content_hash=grid.content_hash)
    else:
        assert request.grid is not None
        if _spec_cells(request.grid) > _OFFLOAD_CELLS:
            grid = await run_in_threadpool(decode_grid, request.grid, max_cells=max_cells)
        else:
            grid = decode_grid(request.grid, max_cells=max_cells)
    problem = Problem(
        grid,
        (request.start.x, request.start.y),
        (request.goal.x, request.goal.y),
        request.movement,
        request.heuristic,
    )
    problem.check()
    return problem, packed, ref


def selector_for(state: ServiceState, name: str) -> Selector:
    """The selector a request names: ``default`` (the active one) or ``paper``."""
    return PaperSelector() if name == "paper" else state.selector


def select(
    state: ServiceState, request: PlanRequest, problem: Problem
) -> tuple[str, Decision | None]:
    """The planner to run and the selector's decision (``None``: named in the request)."""
    if request.planner is not None:
        return request.planner, None
    assert request.priority is not None
    decision = selector_for(state, request.selector).select(problem, request.priority)
    return decision.planner, decision


def time_limit(state: ServiceState, requested: float | None) -> float:
    """The request's time limit, checked against the server's ceiling."""
    settings = state.settings
    if requested is None:
        return min(settings.default_time_limit_ms, settings.max_time_limit_ms)
    if requested > settings.max_time_limit_ms:
        raise TimeLimitError(requested, settings.max_time_limit_ms)
    return requested


def _on_loop(state: ServiceState, task: PlanTask) -> bool:
    # Only with the kernels warmed at start: a first call that compiles (seconds)
    # must not hold the loop.
    return (
        state.settings.warm
        and task.measure == "once"
        and not task.memory
        and task.problem.grid.cells <= state.settings.loop_plan_cells
        and state.executor.mode(task.planner) is Execution.THREAD
    )


async def run_task(state: ServiceState, task: PlanTask) -> PlanOutcome:
    """Run ``task``: a small one on the event loop, any other where its planner
    declares it may run (see the module docstring)."""
    if not _on_loop(state, task):
        return await state.executor.run(task)
    started = time.perf_counter_ns()
    slice_ms = min(task.time_limit_ms, state.settings.loop_plan_ms)
    outcome = state.executor.run_sync(task.limited(slice_ms))
    if outcome.status is not Status.BUDGET_EXHAUSTED or slice_ms >= task.time_limit_ms:
        return outcome
    limit = task.max_expansions
    if limit is not None and int(outcome.metrics.get("expansions") or 0) >= limit:
        return outcome  # the expansion limit ended it, not the loop's slice
    left_ms = task.time_limit_ms - (time.perf_counter_ns() - started) / 1e6
    if left_ms <= 0:
        return outcome
    return await state.executor.run(task.limited(left_ms))


async def plan(state: ServiceState, request: PlanRequest) -> dict[str, Any]:
    """Run the request; returns the reply (see ``PlanResponse``), its path still an
    array: encode it with :func:`gridpilot.service.encoding.json_response`."""
    limit_ms = time_limit(state, request.time_limit_ms)
    problem, packed, ref = await resolve_problem(state, request)  # checked here, once
    name, decision = select(state, request, problem)
    planner = state.registry.get(name)  # UnknownPlannerError lists the installed ones
    params = planner.parse_params(request.params)  # BadParametersError before any search
    task = PlanTask(
        planner=name,
        problem=problem,
        params=params,
        time_limit_ms=limit_ms,
        max_expansions=request.max_expansions,
        measure=request.measure,
        memory=request.measure_memory,
        packed=packed,
    )
    outcome = await run_task(state, task)
    state.telemetry.count_plans(name, outcome.status)
    reply = PlanReport.of(name, outcome, decision).to_json(path_as_array=True)
    reply["map"] = ref.model_dump() if ref is not None else None
    return reply

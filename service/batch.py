"""Many queries on one stored map (``POST /v1/maps/{id}/plans``): the map is decoded
once, the planner's params parsed once, every query checked on its own, and the
queries spread over the planning threads. A bad query fails alone: its result is
a problem document, and the others are answered as usual."""

from __future__ import annotations

from typing import Any

from gridpilot.plugins.contract import Problem
from gridpilot.plugins.errors import GridpilotError
from gridpilot.plugins.harness import ONE_RUN
from gridpilot.selector import Selector
from gridpilot.service.executor import PlanTask
from gridpilot.service.planning import load_map, selector_for, time_limit
from gridpilot.service.problems import BatchTooLargeError, problem_of
from gridpilot.service.schemas import BatchRequest, MapRef
from gridpilot.service.state import ServiceState

__all__ = ["plan_batch"]


def _tasks(
    state: ServiceState, request: BatchRequest, problems: list[Problem | GridpilotError]
) -> list[PlanTask | GridpilotError]:
    limit_ms = time_limit(state, request.time_limit_ms)
    parsed: dict[str, Any] = {}
    selector: Selector | None = None
    if request.priority is not None:
        selector = selector_for(state, request.selector)
    tasks: list[PlanTask | GridpilotError] = []
    for problem in problems:
        if isinstance(problem, GridpilotError):
            tasks.append(problem)
            continue
        try:
            if selector is not None:
                assert request.priority is not None
                name = selector.select(problem, request.priority).planner
            else:
                assert request.planner is not None
                name = request.planner
            if name not in parsed:  # once per planner, not once per query
                parsed[name] = state.registry.get(name).parse_params(request.params)
        except GridpilotError as exc:
            tasks.append(exc)
            continue
        tasks.append(PlanTask(name, problem, parsed[name], limit_ms, request.max_expansions))
    return tasks


async def plan_batch(state: ServiceState, map_id: str, request: BatchRequest) -> dict[str, Any]:
    """The reply of ``POST /v1/maps/{map_id}/plans`` (paths still arrays)."""
    limit = state.settings.max_batch_queries
    if len(request.queries) > limit:
        raise BatchTooLargeError(len(request.queries), limit)
    grid, _ = await load_map(state, map_id)
    problems: list[Problem | GridpilotError] = []
    for q in request.queries:
        problem = Problem(
            grid, (q.start.x, q.start.y), (q.goal.x, q.goal.y), request.movement, request.heuristic
        )
        try:
            problem.check()
        except GridpilotError as exc:
            problems.append(exc)
            continue
        problems.append(problem)
    tasks = _tasks(state, request, problems)
    runnable = [t for t in tasks if isinstance(t, PlanTask)]
    outcomes = iter(await state.executor.run_many(runnable))
    results: list[dict[str, Any]] = []
    for task in tasks:
        done = next(outcomes) if isinstance(task, PlanTask) else task
        if isinstance(done, GridpilotError):
            results.append({"status": "error", "problem": problem_of(done)})
            continue
        assert isinstance(task, PlanTask)
        state.telemetry.plans.labels(task.planner, done.status).inc()
        results.append(
            {
                "status": str(done.status),
                "planner": task.planner,
                "path": done.path,
                "metrics": done.metrics,
            }
        )
    return {
        "results": results,
        "measured": dict(ONE_RUN),
        "map": MapRef(id=map_id, content_hash=grid.content_hash).model_dump(),
    }

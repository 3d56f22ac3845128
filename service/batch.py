"""Many queries on one stored map (``POST /v1/maps/{id}/plans``).

The map is decoded once (and padded once, in the kernels' layout cache), every
query checked on its own, the planner's params parsed once per planner, and the
queries of each planner run in chunks on the planning threads
(:meth:`~gridpilot.service.executor.PlanExecutor.run_batch`), each thread reusing
its working arrays from query to query. A bad query fails alone: its result is a
problem document, and the others are answered as usual.

Each query has the request's time limit and expansion limit; the batch as a whole
runs within the server's largest time limit (``max_time_limit_ms``): a query not
finished by then is answered with a ``budget_exceeded`` problem.
"""

from __future__ import annotations

import time
from collections import Counter
from typing import Any

from gridpilot.plugins.contract import Budget, Problem
from gridpilot.plugins.errors import GridpilotError
from gridpilot.plugins.harness import PlanOutcome
from gridpilot.plugins.kernels.space import endpoint_cells, usable_endpoints
from gridpilot.selector import Selector
from gridpilot.service.planning import load_map, selector_for, time_limit
from gridpilot.service.problems import BatchTooLargeError, problem_of
from gridpilot.service.schemas import BatchRequest, MapRef
from gridpilot.service.state import ServiceState

__all__ = ["plan_batch"]


def _planners(
    state: ServiceState, request: BatchRequest, problems: list[Problem | GridpilotError]
) -> list[str | GridpilotError]:
    """The planner of each checked query (or its error)."""
    if request.planner is not None:
        name = request.planner
        return [p if isinstance(p, GridpilotError) else name for p in problems]
    assert request.priority is not None
    selector: Selector = selector_for(state, request.selector)
    names: list[str | GridpilotError] = []
    for problem in problems:
        if isinstance(problem, GridpilotError):
            names.append(problem)
            continue
        try:
            names.append(selector.select(problem, request.priority).planner)
        except GridpilotError as exc:
            names.append(exc)
    return names


def _measured(outcomes: dict[str, list[PlanOutcome]]) -> dict[str, str]:
    """How each figure was obtained: one text per metric, or one per planner where
    the planners differ (memory of a planner that keeps no account, say)."""
    by_metric: dict[str, dict[str, str]] = {}
    for name, done in outcomes.items():
        if done:
            for metric, how in done[0].measured.items():
                by_metric.setdefault(metric, {})[name] = how
    out: dict[str, str] = {}
    for metric, hows in by_metric.items():
        texts = set(hows.values())
        if len(texts) == 1:
            out[metric] = texts.pop()
        else:
            out[metric] = "; ".join(f"{name}: {how}" for name, how in sorted(hows.items()))
    return out


async def plan_batch(state: ServiceState, map_id: str, request: BatchRequest) -> dict[str, Any]:
    """The reply of ``POST /v1/maps/{map_id}/plans`` (paths still arrays)."""
    started = time.perf_counter_ns()
    limit = state.settings.max_batch_queries
    if len(request.queries) > limit:
        raise BatchTooLargeError(len(request.queries), limit)
    grid, _ = await load_map(state, map_id)
    limit_ms = time_limit(state, request.time_limit_ms)
    deadline_ns = started + int(state.settings.max_time_limit_ms * 1e6)
    movement, heuristic = request.movement, request.heuristic
    queries = [
        Problem(grid, (q.start.x, q.start.y), (q.goal.x, q.goal.y), movement, heuristic)
        for q in request.queries
    ]
    usable = usable_endpoints(grid.blocked, endpoint_cells(queries)).tolist() if queries else []
    problems: list[Problem | GridpilotError] = []
    for problem, ok in zip(queries, usable, strict=True):
        if not ok:  # the typed error of its bad endpoint
            try:
                problem.check()
            except GridpilotError as exc:
                problems.append(exc)
                continue
        problems.append(problem)
    answers: list[PlanOutcome | GridpilotError | None] = [None] * len(problems)
    names = _planners(state, request, problems)
    groups: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        if isinstance(name, GridpilotError):
            answers[i] = name
        else:
            groups.setdefault(name, []).append(i)
    budget = Budget(time_limit_ms=limit_ms, max_expansions=request.max_expansions)
    ran: dict[str, list[PlanOutcome]] = {}
    for name, indices in groups.items():  # one planner, unless a selector chose
        try:
            params = state.registry.get(name).parse_params(request.params)
        except GridpilotError as exc:
            for i in indices:
                answers[i] = exc
            continue
        chosen = [p for p in (problems[i] for i in indices) if isinstance(p, Problem)]
        done = await state.executor.run_batch(
            name, chosen, params, budget, deadline_ns=deadline_ns
        )
        for i, got in zip(indices, done, strict=True):
            answers[i] = got
        ran[name] = [o for o in done if isinstance(o, PlanOutcome)]
    results: list[dict[str, Any]] = []
    counts: Counter[tuple[str, str]] = Counter()
    for name, answer in zip(names, answers, strict=True):
        if not isinstance(answer, PlanOutcome):
            assert answer is not None
            results.append({"status": "error", "problem": problem_of(answer)})
            continue
        assert isinstance(name, str)
        status = str(answer.status)
        counts[name, status] += 1
        results.append(
            {"status": status, "planner": name, "path": answer.path, "metrics": answer.metrics}
        )
    for (name, status), n in counts.items():
        state.telemetry.count_plans(name, status, n)
    return {
        "results": results,
        "measured": _measured(ran),
        "map": MapRef(id=map_id, content_hash=grid.content_hash).model_dump(),
    }

"""``POST /v1/navigate``: a whole navigation episode in the service.

The episode is :func:`~gridpilot.selector.navigation.navigate_problem`, what
``gridpilot navigate`` runs, so the reply is its ``to_json()``: how the planner was
chosen (a name, or the dynamic selector for ``reaction_time``,
``total_planning_time`` or ``path_cost``), the trajectory, every step's
observations, world changes and planning, and the metrics. It runs under the
limits of a plan: the grid limits, and the request's time limit (default and
ceiling as for plans) for the whole episode, in the thread pool off the event loop.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from gridpilot.plugins.contract import Budget, Problem
from gridpilot.selector.navigation import navigate_problem
from gridpilot.service import planning
from gridpilot.service.auth import PlanKey
from gridpilot.service.deps import StateDep
from gridpilot.service.dynamic_schemas import NavigateRequest, NavigateResponse
from gridpilot.service.planning import time_limit
from gridpilot.service.routes.responses import problems
from gridpilot.service.state import ServiceState

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["navigate"])


def _navigate(state: ServiceState, problem: Problem, body: NavigateRequest, ms: float) -> Any:
    report = navigate_problem(
        state.registry,
        problem,
        body.episode,
        planner=body.planner,
        priority=None if body.priority is None else str(body.priority),
        params=body.params,
        budget=Budget(time_limit_ms=ms, max_expansions=body.max_expansions),
        memory=body.measure_memory,
    )
    return report.to_json()


@router.post(
    "/navigate",
    response_model=NavigateResponse,
    summary="Run a whole navigation episode",
    responses=problems(404, 413, 422, 500, 503),
)
async def navigate(body: NavigateRequest, state: StateDep, _caller: PlanKey) -> JSONResponse:
    """The agent walks from start to goal while it discovers the map (``unknown``)
    or the map changes (``changes``, ``events``), replanning as its planner's
    family does; the reply holds the trajectory, every step and the metrics. The
    grid is the true world; the time limit covers the whole episode."""
    ms = time_limit(state, body.time_limit_ms)
    problem, _, ref = await planning.resolve_problem(state, body)
    reply = await run_in_threadpool(_navigate, state, problem, body, ms)
    reply["map"] = ref.model_dump() if ref is not None else None
    # Shaped by the episode's to_json already: skip a second validation of every move.
    return JSONResponse(reply)

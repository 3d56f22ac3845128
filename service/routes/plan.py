"""Planning and selection."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from gridpilot.selector.planning import selection_json
from gridpilot.service import planning
from gridpilot.service.deps import StateDep
from gridpilot.service.encoding import OrjsonResponse
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import PlanRequest, PlanResponse, SelectResponse

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["plan"])


@router.post(
    "/plan",
    response_model=PlanResponse,
    summary="Plan a path",
    responses=problems(404, 413, 422, 500, 503, 504),
)
async def plan(body: PlanRequest, state: StateDep) -> OrjsonResponse:
    """Plan from start to goal with the named planner, or the selector's pick for the
    priority. Unreachable goals are a normal reply with ``status: no_path``. By default
    the planner runs once; ``measured`` says how each figure was obtained."""
    reply = await planning.plan(state, body)
    # Shaped and checked by the service already: skip a second validation pass.
    return OrjsonResponse(reply)


@router.post(
    "/select",
    response_model=SelectResponse,
    summary="Which planner would run, and why",
    responses=problems(404, 413, 422, 503),
)
async def select(body: PlanRequest, state: StateDep) -> dict[str, Any]:
    """A dry run of the selection: the pick, the selector that decided, the rule that
    fired, the features read."""
    problem, _, _ = await planning.resolve_problem(state, body)
    name, decision = planning.select(state, body, problem)
    return {
        "planner": name,
        "installed": name in state.registry.planners,
        "selection": selection_json(decision),
    }

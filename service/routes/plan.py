"""Planning and selection."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request, Response

from gridpilot.selector.planning import selection_json
from gridpilot.service import planning
from gridpilot.service.auth import PlanKey
from gridpilot.service.bodies import body_schema, read_model
from gridpilot.service.deps import StateDep, request_state
from gridpilot.service.replies import encode_reply
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import PlanRequest, PlanResponse, SelectResponse

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["plan"])


@router.post(
    "/plan",
    response_model=PlanResponse,
    summary="Plan a path",
    responses=problems(401, 403, 404, 413, 415, 422, 429, 500, 503, 504),
    # Read by read_model: one pass of pydantic-core over the bytes (service/bodies.py).
    openapi_extra=body_schema(PlanRequest),
)
async def plan(request: Request, caller: PlanKey) -> Response:
    """Plan from start to goal with the named planner, or the selector's pick for the
    priority. Unreachable goals are a normal reply with ``status: no_path``. By default
    the planner runs once; ``measured`` says how each figure was obtained. Each key (or
    keyless address) runs a bounded number of plans at once."""
    state = request_state(request)  # resolved by the key check already
    body = await read_model(request, PlanRequest)
    limit_ms = planning.time_limit(state, body.time_limit_ms)
    async with state.admission.admit(caller):
        reply = await planning.plan(state, body)
    # Shaped and checked by the service already: skip a second validation pass.
    content = await encode_reply(reply, settings=state.settings, limit_ms=limit_ms)
    return Response(content, media_type="application/json")


@router.post(
    "/select",
    response_model=SelectResponse,
    summary="Which planner would run, and why",
    responses=problems(401, 403, 404, 413, 415, 422, 429, 503),
)
async def select(body: PlanRequest, state: StateDep, _caller: PlanKey) -> dict[str, Any]:
    """A dry run of the selection: the pick, the selector that decided, the rule that
    fired, the features read."""
    problem, _, _ = await planning.resolve_problem(state, body)
    name, decision = planning.select(state, body, problem)
    return {
        "planner": name,
        "installed": name in state.registry.planners,
        "selection": selection_json(decision),
    }

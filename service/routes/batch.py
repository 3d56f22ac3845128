"""Batch queries on one stored map."""

from __future__ import annotations

from fastapi import APIRouter

from gridpilot.service import batch
from gridpilot.service.auth import PlanKey
from gridpilot.service.deps import StateDep
from gridpilot.service.encoding import OrjsonResponse
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import BatchRequest, BatchResponse

__all__ = ["router"]

router = APIRouter(prefix="/v1/maps", tags=["plan"])


@router.post(
    "/{map_id}/plans",
    response_model=BatchResponse,
    summary="Plan many queries on one stored map",
    responses=problems(404, 413, 422, 503),
)
async def plan_many(
    map_id: str, body: BatchRequest, state: StateDep, _caller: PlanKey
) -> OrjsonResponse:
    """One result per query, in order, each with its own status, path and metrics; a
    query with a bad endpoint gets ``status: error`` and a problem, and fails alone.
    Each query runs once (``measured`` says how each figure was obtained)."""
    return OrjsonResponse(await batch.plan_batch(state, map_id, body))

"""Dynamic benchmark rows over HTTP: the navigation episodes of the dynamic sweeps,
answered by :func:`gridpilot.benchmarks.db.episodes.list_episodes` like
``python -m gridpilot.benchmarks.dynamic query``."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query
from pydantic import BaseModel, Field

from gridpilot.benchmarks.db.episodes import list_episodes
from gridpilot.service.deps import SessionDep
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import WHOLE

__all__ = ["EpisodePage", "router"]

router = APIRouter(prefix="/v1/benchmarks", tags=["benchmarks"])


class EpisodePage(BaseModel):
    """A page of episode rows (one planner on one navigation case)."""

    total: int = Field(description="Rows matching, before paging.")
    offset: int = Field(description="Index of the first row on this page.")
    limit: int = Field(description="Most rows a page holds.")
    items: list[dict[str, Any]] = Field(description="Episode rows: setting, status, metrics.")


@router.get(
    "/episodes",
    response_model=EpisodePage,
    summary="Dynamic benchmark episodes",
    description="Rows of the dynamic-unknown and dynamic-changes sweeps, oldest first.",
    responses=problems(422, 503),
)
def episodes(
    session: SessionDep,
    preset: Annotated[str | None, Query(max_length=64, description="e.g. dynamic-unknown")] = None,
    planner: Annotated[str | None, Query(max_length=64, description="Planner name.")] = None,
    offset: Annotated[WHOLE, Query(ge=0, le=2**31 - 1, description="First row.")] = 0,
    limit: Annotated[WHOLE, Query(ge=1, le=1000, description="Most rows to return.")] = 100,
) -> dict[str, Any]:
    rows = list_episodes(session, preset=preset, planner=planner)
    page = rows[offset : offset + limit]
    return {"total": len(rows), "offset": offset, "limit": limit, "items": page}

"""Installed planners and broken plugins."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from gridpilot.plugins.errors import UnknownPlannerError
from gridpilot.plugins.registry import PlannerInfo
from gridpilot.service.deps import StateDep
from gridpilot.service.problems import PlannerNotFoundError
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import PlannerOut, PlannersOut

__all__ = ["router"]

router = APIRouter(prefix="/v1/planners", tags=["planners"])


def _describe(info: PlannerInfo, warm: dict[str, str]) -> dict[str, Any]:
    out = info.describe()
    out["warm"] = warm.get(info.name)
    return out


@router.get("", response_model=PlannersOut, summary="List planners")
def list_planners(state: StateDep) -> dict[str, Any]:
    """Every installed planner with its params schema and defaults; broken plugins with errors."""
    return {
        "planners": [_describe(info, state.warm_report) for info in state.registry],
        # The first line says what is wrong; the traceback lines after it (with paths
        # of this machine) stay in `gridpilot planners`, for the server's operator.
        "broken": [
            {**b.describe(), "error": b.error.splitlines()[0]} for b in state.registry.broken
        ],
    }


@router.get("/{name}", response_model=PlannerOut, summary="One planner", responses=problems(404))
def get_planner(name: str, state: StateDep) -> dict[str, Any]:
    """One installed planner; 404 lists the installed ones."""
    try:
        info = state.registry.planners[name]
    except KeyError:
        error = UnknownPlannerError(name, state.registry.names())
        raise PlannerNotFoundError(name, error.installed) from None
    return _describe(info, state.warm_report)

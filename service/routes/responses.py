"""OpenAPI descriptions of the problem responses a route can give."""

from __future__ import annotations

from typing import Any

from gridpilot.service.problems import PROBLEM_MEDIA_TYPE
from gridpilot.service.schemas import Problem

__all__ = ["problems"]

_DESCRIPTIONS = {
    404: "Not found (map_not_found, planner_not_found, session_not_found).",
    410: "The replanning session's search state was lost (session_lost).",
    413: "Body over the size limit (body_too_large).",
    415: "Unsupported content type (unsupported_media_type).",
    422: (
        "Bad input: validation_error, malformed_grid (line, column), grid_too_large, "
        "out_of_bounds, blocked_endpoint, unknown_planner (installed), bad_params (errors), "
        "time_limit_too_large, unsupported_movement (supported)."
    ),
    500: "A planner or plugin is faulty (planner_fault, plugin_load_failed).",
    503: "Not ready, stopping, all workers busy, or a worker died (unavailable, worker_lost).",
    504: "The planner overran its time limit and was stopped (budget_exceeded).",
}


def problems(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """``responses=`` entries for these statuses, as problem+json."""
    return {
        status: {
            "model": Problem,
            "description": _DESCRIPTIONS[status],
            "content": {PROBLEM_MEDIA_TYPE: {"schema": {"$ref": "#/components/schemas/Problem"}}},
        }
        for status in statuses
    }

"""OpenAPI descriptions of the problem responses a route can give."""

from __future__ import annotations

from typing import Any

from gridpilot.service.problems import PROBLEM_MEDIA_TYPE
from gridpilot.service.schemas import Problem

__all__ = ["problems"]

_DESCRIPTIONS = {
    400: "The request could not be read, e.g. a malformed multipart body (http_error).",
    401: "An API key is needed or the one sent is unknown (missing_api_key, invalid_api_key).",
    403: (
        "Not allowed: insufficient_scope, not_owner, cross_origin (a state change from "
        "another origin), quota_exceeded."
    ),
    409: "The map is a benchmark grid that stored results use (map_in_use).",
    429: (
        "Slow down: rate_limited (per key or address), too_many_plans (the key's concurrent "
        "plans); see Retry-After."
    ),
    404: "Not found (map_not_found, planner_not_found).",
    413: "Body over the size limit (body_too_large).",
    415: "Unsupported content type (unsupported_media_type).",
    422: (
        "Bad input: validation_error, malformed_grid (line, column), grid_too_large, "
        "out_of_bounds, blocked_endpoint, unknown_planner (installed), bad_params (errors), "
        "time_limit_too_large, unsupported_movement (supported), reply_too_large."
    ),
    500: (
        "A planner or plugin is faulty (planner_fault, plugin_load_failed), or an unexpected "
        "error (internal_error, with request_id)."
    ),
    503: (
        "Not ready, all workers busy, a worker died, or shutting down (unavailable, "
        "worker_lost, shutting_down)."
    ),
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

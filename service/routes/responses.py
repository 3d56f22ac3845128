"""OpenAPI descriptions of the problem responses a route can give.

Every error a route declares is ``application/problem+json`` with the ``Problem``
schema, and its description names the codes of :data:`gridpilot.service.problems.PROBLEMS`
that can come with that status. FastAPI's own default 422 (``HTTPValidationError``) is
replaced the same way, since the validation handler answers with a problem too, and
every operation with a body declares the 400 an unreadable body gets.
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi

from gridpilot.service.problems import PROBLEM_MEDIA_TYPE
from gridpilot.service.schemas import Problem

__all__ = ["install_problem_schema", "problems"]

_DESCRIPTIONS = {
    400: "The body could not be read (a malformed multipart body, or JSON that is not UTF-8).",
    401: "An API key is needed or the one sent is unknown (missing_api_key, invalid_api_key).",
    403: (
        "Not allowed (access_denied): insufficient_scope, not_owner, cross_origin (a state change "
        "from another origin), quota_exceeded."
    ),
    409: "The map is a benchmark grid that stored results use (map_in_use).",
    429: (
        "Slow down (too_many_requests): rate_limited (per key or address), too_many_plans "
        "(the key's concurrent plans); see Retry-After."
    ),
    404: (
        "Not found (not_found, map_not_found, planner_not_found, sweep_not_found, "
        "instance_not_found, calibration_not_found, session_not_found)."
    ),
    405: "Method not allowed (method_not_allowed).",
    410: "The replanning session's search state was lost (session_lost).",
    413: "Body over the size limit (body_too_large).",
    415: "Unsupported content type (unsupported_media_type).",
    422: (
        "Bad input: validation_error, malformed_grid (line, column), grid_too_large, "
        "out_of_bounds, blocked_endpoint, unknown_planner (installed), bad_params (errors), "
        "time_limit_too_large, unsupported_movement (supported), endpoint_change, "
        "unsupported_change, bad_endpoint, bad_input, bad_query, calibration_input, "
        "unsupported_heuristic, no_instances, unknown_parameter, empty_sweep, "
        "patch_out_of_bounds, session_grid_too_large, bad_episode, reply_too_large, "
        "batch_too_large, bad_preset_file, unknown_preset."
    ),
    500: (
        "A planner, plugin or stored record is faulty (planner_fault, plugin_load_failed, "
        "calibration_unreadable), or an unexpected error (internal_error, naming the request id)."
    ),
    503: (
        "Not ready, stopping, all workers busy, a worker died, every session slot taken, "
        "or a planner still compiling (unavailable, worker_lost, too_many_sessions, "
        "planner_compiling, shutting_down)."
    ),
    504: "The planner overran its time limit and was stopped (budget_exceeded).",
}

_REF = "#/components/schemas/Problem"


def _response(status: int) -> dict[str, Any]:
    return {
        "description": _DESCRIPTIONS[status],
        "content": {PROBLEM_MEDIA_TYPE: {"schema": {"$ref": _REF}}},
    }


def problems(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """``responses=`` entries for these statuses, as problem+json."""
    return {status: _response(status) for status in statuses}


def install_problem_schema(app: FastAPI) -> None:
    """Make ``app.openapi()`` declare every error as problem+json (see the module doc)."""

    def openapi() -> dict[str, Any]:
        if app.openapi_schema:
            return app.openapi_schema
        document = get_openapi(
            title=app.title, version=app.version, description=app.description, routes=app.routes
        )
        schemas = document.setdefault("components", {}).setdefault("schemas", {})
        schemas["Problem"] = Problem.model_json_schema(ref_template="#/components/schemas/{model}")
        schemas.update(schemas["Problem"].pop("$defs", {}))
        for ops in document.get("paths", {}).values():
            for op in ops.values():
                responses = op.get("responses", {})
                if "requestBody" in op:  # a body that is not UTF-8 JSON cannot be read
                    responses.setdefault("400", _response(400))
                if "422" in responses and PROBLEM_MEDIA_TYPE not in responses["422"].get(
                    "content", {}
                ):
                    responses["422"] = _response(422)
        for unused in ("HTTPValidationError", "ValidationError"):
            schemas.pop(unused, None)
        app.openapi_schema = document
        return document

    app.openapi = openapi  # type: ignore[method-assign]

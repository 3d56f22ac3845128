"""Errors -> HTTP, in one table, as RFC 9457 ``application/problem+json``.

Every problem has ``type``, ``title``, ``status``, ``detail`` and a machine
``code``; some add fields a client can act on (``errors`` for field errors,
``installed`` for an unknown planner, ``line``/``column`` for a malformed grid,
``which``/``cell`` for a bad endpoint, ``cells``/``limit`` for a large grid).
A class missing from :data:`PROBLEMS` falls back to its nearest listed base.
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from gridpilot.benchmarks.errors import CalibrationNotFoundError, QueryError, SweepNotFoundError
from gridpilot.plugins.errors import (
    BadEpisodeError,
    BadParametersError,
    BlockedEndpointError,
    BudgetExceededError,
    EndpointChangeError,
    EndpointError,
    GridFormatError,
    GridpilotError,
    GridTooLargeError,
    InputError,
    OutOfBoundsError,
    PatchOutOfBoundsError,
    PlannerFault,
    PluginLoadError,
    UnknownPlannerError,
    UnsupportedChangeError,
    UnsupportedMovementError,
)
from gridpilot.selector.errors import CalibrationFormatError, CalibrationInputError

__all__ = [
    "PROBLEMS",
    "PROBLEM_MEDIA_TYPE",
    "ROUTING_CODES",
    "BodyTooLargeError",
    "MapNotFoundError",
    "PlannerNotFoundError",
    "ServiceUnavailableError",
    "SessionGridTooLargeError",
    "SessionLimitError",
    "SessionLostError",
    "SessionNotFoundError",
    "TimeLimitError",
    "UnsupportedMediaTypeError",
    "WorkerLostError",
    "install_problem_handlers",
    "problem_body",
    "problem_response",
]

PROBLEM_MEDIA_TYPE = "application/problem+json"
TYPE_BASE = "https://gridpilot.dev/problems/"


class BodyTooLargeError(InputError):
    """The request body is over the max-body-bytes setting."""

    def __init__(self, limit: int):
        super().__init__(
            f"request body is over the limit of {limit} bytes; send the grid bit-packed "
            "or upload it once to /v1/maps and plan by map_id"
        )
        self.limit = limit


class TimeLimitError(InputError):
    """The requested time limit is over the server's ceiling."""

    def __init__(self, requested: float, limit: float):
        super().__init__(
            f"time_limit_ms {requested:g} is over the server's ceiling of {limit:g} ms"
        )
        self.limit = limit


class UnsupportedMediaTypeError(InputError):
    """The body's content type is not one the route reads."""


class MapNotFoundError(InputError):
    """No stored map has this id."""

    def __init__(self, map_id: str):
        super().__init__(f"no stored map has id {map_id!r}; upload it with POST /v1/maps")
        self.map_id = map_id


class PlannerNotFoundError(UnknownPlannerError):
    """``GET /v1/planners/{name}`` for a name that is not installed."""


class ServiceUnavailableError(GridpilotError):
    """The service cannot take the request now (starting, stopping, every worker busy)."""


class WorkerLostError(ServiceUnavailableError):
    """The planning worker died while serving the request; it is being replaced."""


class SessionNotFoundError(InputError):
    """No replanning session has this id (never opened, deleted, or idle past its TTL)."""

    def __init__(self, session_id: str):
        super().__init__(
            f"no replanning session has id {session_id!r} (sessions expire when idle); "
            "open one with POST /v1/sessions"
        )


class SessionLostError(GridpilotError):
    """The session's search state is gone (its planner failed mid-replan); never a guess."""

    def __init__(self, session_id: str, why: str):
        super().__init__(
            f"replanning session {session_id!r} was lost ({why}); delete it and open a new one"
        )


class SessionLimitError(ServiceUnavailableError):
    """Every replanning session slot is taken."""

    def __init__(self, limit: int):
        super().__init__(
            f"all {limit} replanning sessions are open; delete one (DELETE /v1/sessions/{{id}}) "
            "or retry when idle ones expire"
        )
        self.limit = limit


class SessionGridTooLargeError(GridTooLargeError):
    """The grid is over the cells-per-session setting."""

    def __init__(self, cells: int, limit: int):
        InputError.__init__(
            self,
            f"grid has {cells} cells, over the limit of {limit} for a replanning session; "
            "plan it with POST /v1/plan or raise the max-session-cells setting",
        )
        self.cells = cells
        self.limit = limit


#: ``{ErrorClass: (status, code)}``; lookup follows the class's MRO.
PROBLEMS: dict[type[BaseException], tuple[int, str]] = {
    GridpilotError: (500, "internal_error"),
    InputError: (422, "bad_input"),
    GridFormatError: (422, "malformed_grid"),
    GridTooLargeError: (422, "grid_too_large"),
    EndpointError: (422, "bad_endpoint"),
    OutOfBoundsError: (422, "out_of_bounds"),
    BlockedEndpointError: (422, "blocked_endpoint"),
    EndpointChangeError: (422, "endpoint_change"),
    BadEpisodeError: (422, "bad_episode"),
    UnsupportedChangeError: (422, "unsupported_change"),
    BadParametersError: (422, "bad_params"),
    UnknownPlannerError: (422, "unknown_planner"),
    UnsupportedMovementError: (422, "unsupported_movement"),
    PluginLoadError: (500, "plugin_load_failed"),
    PlannerFault: (500, "planner_fault"),
    BudgetExceededError: (504, "budget_exceeded"),
    BodyTooLargeError: (413, "body_too_large"),
    TimeLimitError: (422, "time_limit_too_large"),
    UnsupportedMediaTypeError: (415, "unsupported_media_type"),
    MapNotFoundError: (404, "map_not_found"),
    PlannerNotFoundError: (404, "planner_not_found"),
    ServiceUnavailableError: (503, "unavailable"),
    WorkerLostError: (503, "worker_lost"),
    PatchOutOfBoundsError: (422, "patch_out_of_bounds"),
    SessionNotFoundError: (404, "session_not_found"),
    SessionLostError: (410, "session_lost"),
    SessionLimitError: (503, "too_many_sessions"),
    SessionGridTooLargeError: (422, "session_grid_too_large"),
    RequestValidationError: (422, "validation_error"),
    QueryError: (422, "bad_query"),
    SweepNotFoundError: (404, "sweep_not_found"),
    CalibrationNotFoundError: (404, "calibration_not_found"),
    CalibrationInputError: (422, "calibration_input"),
    CalibrationFormatError: (500, "calibration_unreadable"),
}
#: Codes answered without an exception class: routing (no such path or method).
ROUTING_CODES = {404: "not_found", 405: "method_not_allowed"}

_TITLES = {
    400: "Bad request",
    404: "Not found",
    405: "Method not allowed",
    410: "Gone",
    413: "Content too large",
    415: "Unsupported media type",
    422: "Unprocessable content",
    500: "Internal server error",
    503: "Service unavailable",
    504: "Gateway timeout",
}


def lookup(exc: BaseException) -> tuple[int, str]:
    """The ``(status, code)`` row for ``exc``'s class or its nearest listed base."""
    for cls in type(exc).__mro__:
        if cls in PROBLEMS:
            return PROBLEMS[cls]
    return 500, "internal_error"


def problem_body(status: int, code: str, detail: str, **extra: Any) -> dict[str, Any]:
    """The RFC 9457 body."""
    body: dict[str, Any] = {
        "type": TYPE_BASE + code,
        "title": _TITLES.get(status, "Error"),
        "status": status,
        "detail": detail,
        "code": code,
    }
    body.update({k: v for k, v in extra.items() if v is not None})
    return body


def problem_response(
    status: int, code: str, detail: str, headers: dict[str, str] | None = None, **extra: Any
) -> JSONResponse:
    return JSONResponse(
        problem_body(status, code, detail, **extra),
        status_code=status,
        media_type=PROBLEM_MEDIA_TYPE,
        headers=headers,
    )


def _extras(exc: BaseException) -> dict[str, Any]:
    if isinstance(exc, GridFormatError):
        return {"line": exc.line, "column": exc.column}
    if isinstance(exc, GridTooLargeError):
        return {"cells": exc.cells, "limit": exc.limit}
    if isinstance(exc, EndpointError):
        return {"which": exc.which, "cell": {"x": exc.cell[0], "y": exc.cell[1]}}
    if isinstance(exc, BadParametersError):
        return {"errors": _jsonable_errors(exc.errors)}
    if isinstance(exc, UnknownPlannerError):
        return {"installed": exc.installed}
    if isinstance(exc, UnsupportedMovementError):
        return {"supported": exc.supported}
    if isinstance(exc, BodyTooLargeError | TimeLimitError | SessionLimitError):
        return {"limit": exc.limit}
    return {}


def _jsonable_errors(errors: Any) -> list[dict[str, Any]]:
    out = []
    for e in errors:
        out.append(
            {
                "loc": [p if isinstance(p, int | str) else str(p) for p in e.get("loc", ())],
                "msg": str(e.get("msg", "")),
                "type": str(e.get("type", "")),
            }
        )
    return out


def error_response(exc: BaseException) -> JSONResponse:
    status, code = lookup(exc)
    headers = {"Retry-After": "1"} if status == 503 else None
    return problem_response(status, code, str(exc), headers=headers, **_extras(exc))


async def _gridpilot_handler(_request: Request, exc: Exception) -> JSONResponse:
    return error_response(exc)


async def _validation_handler(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    errors = _jsonable_errors(exc.errors())
    where = "; ".join(f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in errors[:5])
    status, code = PROBLEMS[RequestValidationError]
    return problem_response(status, code, f"request does not validate: {where}", errors=errors)


async def _http_handler(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, StarletteHTTPException)
    # Only routing raises these (routes raise typed errors): no such path or method.
    code = ROUTING_CODES.get(exc.status_code, "http_error")
    return problem_response(
        exc.status_code, code, str(exc.detail), headers=dict(exc.headers or {}) or None
    )


def install_problem_handlers(app: FastAPI) -> None:
    """Answer every error as a problem document."""
    app.add_exception_handler(GridpilotError, _gridpilot_handler)
    app.add_exception_handler(RequestValidationError, _validation_handler)
    app.add_exception_handler(StarletteHTTPException, _http_handler)

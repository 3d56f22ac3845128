"""Errors -> HTTP, in one table, as RFC 9457 ``application/problem+json``.

Every problem has ``type``, ``title``, ``status``, ``detail`` and a machine
``code``; some add fields a client can act on (``errors`` for field errors,
``installed`` for an unknown planner, ``line``/``column`` for a malformed grid,
``which``/``cell`` for a bad endpoint, ``cells``/``limit`` for a large grid).
A class missing from :data:`PROBLEMS` falls back to its nearest listed base.
Sharing adds 401/403 (keys, scopes, owners, origins, quotas), 409 (a map benchmark
rows still use), 429 (rate limits, per-key admission) and 503 while shutting down.
"""

from __future__ import annotations

import math
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match

from gridpilot.benchmarks.errors import (
    CalibrationNotFoundError,
    EmptySweepError,
    InstanceNotFoundError,
    NoInstancesError,
    QueryError,
    SweepNotFoundError,
    UnknownPresetError,
)
from gridpilot.benchmarks.preset_files import PresetFileError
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
    UnsupportedHeuristicError,
    UnsupportedMovementError,
    did_you_mean,
)
from gridpilot.selector.errors import CalibrationFormatError, CalibrationInputError

__all__ = [
    "PROBLEMS",
    "PROBLEM_MEDIA_TYPE",
    "ROUTING_CODES",
    "AccessError",
    "BatchTooLargeError",
    "BodyTooLargeError",
    "CrossOriginError",
    "InsufficientScopeError",
    "InvalidKeyError",
    "MapInUseError",
    "MapNotFoundError",
    "MissingKeyError",
    "NotOwnerError",
    "PlannerCompilingError",
    "PlannerNotFoundError",
    "QuotaExceededError",
    "RateLimitedError",
    "ReplyTooLargeError",
    "RetryLaterError",
    "ServiceUnavailableError",
    "SessionGridTooLargeError",
    "SessionLimitError",
    "SessionLostError",
    "SessionNotFoundError",
    "ShuttingDownError",
    "TimeLimitError",
    "TooManyPlansError",
    "UnknownQueryParameterError",
    "UnsupportedMediaTypeError",
    "WorkerLostError",
    "install_problem_handlers",
    "problem_body",
    "problem_of",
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


class UnknownQueryParameterError(InputError):
    """A query parameter the route does not read (a typo would otherwise be ignored)."""

    def __init__(self, name: str, known: list[str]):
        super().__init__(
            f"unknown query parameter {name!r}{did_you_mean(name, known)}; "
            f"this route reads: {', '.join(known)}"
        )
        self.name = name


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


class PlannerCompilingError(ServiceUnavailableError):
    """The planner's kernels are still compiling at start; retry after ``retry_after_s``."""

    def __init__(self, planner: str, pending: int, total: int, retry_after_s: int):
        super().__init__(
            f"planner {planner!r} is still compiling (compiling {pending} of {total} planners, "
            f"first start on this machine); retry in about {retry_after_s} s, or see /readyz"
        )
        self.planner = planner
        self.retry_after_s = retry_after_s


class BatchTooLargeError(InputError):
    """A batch holds more queries than the server's ``max_batch_queries`` setting."""

    def __init__(self, count: int, limit: int):
        super().__init__(
            f"the batch has {count} queries, over the server's limit of {limit}; split it"
        )
        self.limit = limit


class ShuttingDownError(ServiceUnavailableError):
    """The server got SIGTERM: in-flight requests finish, new ones are refused."""


class AccessError(GridpilotError):
    """The caller may not do this (base of the key, scope, owner and origin errors)."""


class MissingKeyError(AccessError):
    """The route needs an API key and the request sent none."""


class InvalidKeyError(AccessError):
    """The request's bearer token is not a configured API key."""


class InsufficientScopeError(AccessError):
    """The key is valid but its scope does not allow this route."""


class NotOwnerError(AccessError):
    """Only the key that stored a map, or an admin key, may delete it."""


class CrossOriginError(AccessError):
    """A state-changing request from an origin that is not allowed."""


class QuotaExceededError(AccessError):
    """The key's map count or stored bytes would go over its quota."""


class MapInUseError(GridpilotError):
    """The map is a benchmark grid that result rows still refer to."""


class RetryLaterError(GridpilotError):
    """Too many requests now; ``retry_after_s`` says when to try again."""

    def __init__(self, message: str, retry_after_s: float):
        super().__init__(message)
        self.retry_after_s = retry_after_s


class RateLimitedError(RetryLaterError):
    """Too many requests from this key or client address in the current window."""


class TooManyPlansError(RetryLaterError):
    """The key already runs its most concurrent plans and none finished in time."""


class ReplyTooLargeError(InputError):
    """The reply would be over the max-reply-bytes setting."""

    def __init__(self, size: int, limit: int):
        super().__init__(
            f"the reply would be {size} bytes, over the limit of {limit}; plan on a smaller "
            "grid, or limit the anytime planner's passes (fewer solutions)"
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
    UnsupportedHeuristicError: (422, "unsupported_heuristic"),
    PluginLoadError: (500, "plugin_load_failed"),
    PlannerFault: (500, "planner_fault"),
    BudgetExceededError: (504, "budget_exceeded"),
    BodyTooLargeError: (413, "body_too_large"),
    TimeLimitError: (422, "time_limit_too_large"),
    UnsupportedMediaTypeError: (415, "unsupported_media_type"),
    MapNotFoundError: (404, "map_not_found"),
    PlannerNotFoundError: (404, "planner_not_found"),
    NoInstancesError: (422, "no_instances"),
    QueryError: (422, "bad_query"),
    SweepNotFoundError: (404, "sweep_not_found"),
    InstanceNotFoundError: (404, "instance_not_found"),
    UnknownQueryParameterError: (422, "unknown_parameter"),
    ServiceUnavailableError: (503, "unavailable"),
    WorkerLostError: (503, "worker_lost"),
    PatchOutOfBoundsError: (422, "patch_out_of_bounds"),
    SessionNotFoundError: (404, "session_not_found"),
    SessionLostError: (410, "session_lost"),
    SessionLimitError: (503, "too_many_sessions"),
    SessionGridTooLargeError: (422, "session_grid_too_large"),
    PlannerCompilingError: (503, "planner_compiling"),
    BatchTooLargeError: (422, "batch_too_large"),
    RequestValidationError: (422, "validation_error"),
    EmptySweepError: (422, "empty_sweep"),
    CalibrationNotFoundError: (404, "calibration_not_found"),
    CalibrationInputError: (422, "calibration_input"),
    CalibrationFormatError: (500, "calibration_unreadable"),
    ShuttingDownError: (503, "shutting_down"),
    AccessError: (403, "access_denied"),
    MissingKeyError: (401, "missing_api_key"),
    InvalidKeyError: (401, "invalid_api_key"),
    InsufficientScopeError: (403, "insufficient_scope"),
    NotOwnerError: (403, "not_owner"),
    CrossOriginError: (403, "cross_origin"),
    QuotaExceededError: (403, "quota_exceeded"),
    MapInUseError: (409, "map_in_use"),
    RetryLaterError: (429, "too_many_requests"),
    RateLimitedError: (429, "rate_limited"),
    TooManyPlansError: (429, "too_many_plans"),
    ReplyTooLargeError: (422, "reply_too_large"),
    PresetFileError: (422, "bad_preset_file"),
    UnknownPresetError: (422, "unknown_preset"),
}
#: Codes answered without an exception class: routing (no such path or method).
ROUTING_CODES = {404: "not_found", 405: "method_not_allowed"}

_TITLES = {
    400: "Bad request",
    401: "Unauthorized",
    403: "Forbidden",
    404: "Not found",
    405: "Method not allowed",
    410: "Gone",
    413: "Content too large",
    409: "Conflict",
    415: "Unsupported media type",
    422: "Unprocessable content",
    429: "Too many requests",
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
    if isinstance(exc, UnsupportedMovementError | UnsupportedHeuristicError):
        return {"supported": exc.supported}
    if isinstance(exc, PlannerCompilingError):
        return {"planner": exc.planner}
    limited = (
        BodyTooLargeError
        | TimeLimitError
        | SessionLimitError
        | BatchTooLargeError
        | ReplyTooLargeError
    )
    if isinstance(exc, limited):
        return {"limit": exc.limit}
    return {}


def _headers(exc: BaseException, status: int) -> dict[str, str] | None:
    if isinstance(exc, PlannerCompilingError):
        return {"Retry-After": str(exc.retry_after_s)}
    if isinstance(exc, RetryLaterError):
        return {"Retry-After": str(max(1, math.ceil(exc.retry_after_s)))}
    if status == 503:
        return {"Retry-After": "1"}
    if status == 401:
        return {"WWW-Authenticate": 'Bearer realm="gridpilot"'}
    return None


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


def problem_of(exc: BaseException) -> dict[str, Any]:
    """The problem document for ``exc`` (as one item of a batch reports it)."""
    status, code = lookup(exc)
    return problem_body(status, code, str(exc), **_extras(exc))


def error_response(exc: BaseException) -> JSONResponse:
    status, code = lookup(exc)
    return problem_response(status, code, str(exc), headers=_headers(exc, status), **_extras(exc))


async def _gridpilot_handler(_request: Request, exc: Exception) -> JSONResponse:
    return error_response(exc)


async def _validation_handler(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    errors = _jsonable_errors(exc.errors())
    where = "; ".join(f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in errors[:5])
    status, code = PROBLEMS[RequestValidationError]
    return problem_response(status, code, f"request does not validate: {where}", errors=errors)


def _allowed_methods(request: Request) -> str:
    # Starlette's 405 names only the first route whose path matched; a path served by
    # several routes (GET and POST /v1/maps) allows the union of their methods.
    allowed = []
    for method in ("DELETE", "GET", "HEAD", "OPTIONS", "PATCH", "POST", "PUT"):
        scope = {**request.scope, "method": method}
        if any(route.matches(scope)[0] is Match.FULL for route in request.app.router.routes):
            allowed.append(method)
    return ", ".join(allowed)


async def _http_handler(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, StarletteHTTPException)
    # Only routing raises these (routes raise typed errors): no such path or method.
    code = ROUTING_CODES.get(exc.status_code, "http_error")
    headers = dict(exc.headers or {})
    if exc.status_code == 405:
        headers["Allow"] = _allowed_methods(request)
    return problem_response(exc.status_code, code, str(exc.detail), headers=headers or None)


def install_problem_handlers(app: FastAPI) -> None:
    """Answer every error as a problem document."""
    app.add_exception_handler(GridpilotError, _gridpilot_handler)
    app.add_exception_handler(RequestValidationError, _validation_handler)
    app.add_exception_handler(StarletteHTTPException, _http_handler)

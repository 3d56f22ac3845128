"""Request and response models of the HTTP API (v1); every field is described."""

from __future__ import annotations

import re
from datetime import datetime
from typing import Annotated, Any, Literal, Self

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    StrictBool,
    StrictFloat,
    StrictInt,
    model_validator,
)

from gridpilot.plugins.grid import Heuristic, Movement
from gridpilot.selector import Priority

__all__ = [
    "WHOLE",
    "BatchQuery",
    "BatchRequest",
    "BatchResponse",
    "BatchResult",
    "BitsGrid",
    "BrokenPluginOut",
    "CapabilitiesOut",
    "Health",
    "MapCreateBits",
    "MapCreateRows",
    "MapOut",
    "MapPage",
    "MapRef",
    "PlanMetrics",
    "PlanRequest",
    "PlanResponse",
    "PlannerOut",
    "PlannersOut",
    "Point",
    "Problem",
    "Readiness",
    "RowsGrid",
    "SelectResponse",
    "Selection",
    "SolutionOut",
]


_DIGITS = re.compile(r"[+-]?[0-9]+")


def _whole(value: object) -> object:
    # Query and path values arrive as text, and pydantic's lax int reads "0.0" as 0:
    # a whole number must be written as one.
    if isinstance(value, str) and not _DIGITS.fullmatch(value):
        raise ValueError(f"{value!r} is not a whole number; write it as digits, e.g. 3")
    return value


#: The type of integer query and path parameters: digits only (``"0.0"`` is refused).
WHOLE = Annotated[int, BeforeValidator(_whole)]

_EXAMPLE_ROWS = ["....#", ".##.#", "....."]
_PLAN_EXAMPLES: list[Any] = [
    {"grid": {"rows": _EXAMPLE_ROWS}, "start": {"x": 0, "y": 0},
     "goal": {"x": 4, "y": 2}, "planner": "astar"},
    {"grid": {"rows": _EXAMPLE_ROWS}, "start": {"x": 0, "y": 0},
     "goal": {"x": 4, "y": 2}, "priority": "solving_time"},
]  # fmt: skip


def _given(name: str) -> dict[str, Any]:
    """JSON schema: the field is present and not null."""
    return {"required": [name], "properties": {name: {"not": {"type": "null"}}}}


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Point(_Model):
    """A cell: ``x`` is the column, ``y`` the row, origin at the top-left."""

    # Strict: "0" is not a coordinate.
    x: StrictInt = Field(description="Column, 0-based from the left.", examples=[0])
    y: StrictInt = Field(description="Row, 0-based from the top.", examples=[0])


class RowsGrid(_Model):
    """A grid as text rows: ``.`` free, ``#`` or ``@`` blocked; every row as wide."""

    rows: list[str] = Field(
        description="Rows top to bottom; row y, character x is cell (x, y).",
        examples=[_EXAMPLE_ROWS],
    )


class BitsGrid(_Model):
    """A grid bit-packed: row-major, most significant bit first, 1 = blocked, base64."""

    width: StrictInt = Field(description="Columns.", examples=[5])
    height: StrictInt = Field(description="Rows.", examples=[3])
    bits: str = Field(
        description="base64 of ceil(width*height/8) bytes (numpy.packbits of the cells).",
        examples=["C0A="],
    )


class PlanRequest(_Model):
    """A plan (or, for ``/v1/select``, a selection) request.

    Give the grid inline (``grid``) or by ``map_id``, and either a ``planner``
    (with optional ``params``) or a ``priority`` for the selector.
    """

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": _PLAN_EXAMPLES,
            # The model validator's rules, stated in the schema too.
            "allOf": [
                {"oneOf": [_given("grid"), _given("map_id")]},
                {"oneOf": [_given("planner"), _given("priority")]},
            ],
        },
    )  # fmt: skip

    grid: RowsGrid | BitsGrid | None = Field(
        None, description="The grid inline (text rows or bit-packed); or give map_id."
    )
    map_id: str | None = Field(
        None,
        max_length=128,
        description="Id (SHA-256 content hash) of a map stored with POST /v1/maps.",
    )
    start: Point = Field(description="Start cell.")
    goal: Point = Field(description="Goal cell.")
    planner: str | None = Field(
        None,
        max_length=64,
        description="Name of an installed planner (GET /v1/planners); or give priority.",
    )
    params: dict[str, Any] | None = Field(
        None, description="The planner's parameters (its params_schema); only with planner."
    )
    priority: Priority | None = Field(
        None, description="Let the selector pick the planner best at this; or give planner."
    )
    movement: Movement = Field(
        Movement.OCTILE,
        description="8-connected, no corner cutting (MovingAI's rule); with it; or 4-connected.",
    )
    heuristic: Heuristic = Field(Heuristic.OCTILE, description="Distance estimate.")
    # Strict scalars: the schema says number, integer, boolean; "100" or 0 are not.
    time_limit_ms: StrictFloat | None = Field(
        None,
        gt=0,
        description="Time limit of the search; default and ceiling are server settings.",
        examples=[1000],
    )
    max_expansions: StrictInt | None = Field(
        None, ge=1, le=2**62, description="Expansion limit of the search (none by default)."
    )
    measure_memory: StrictBool = Field(
        False,
        description="Also measure memory_kb, in one further run of its own (tracemalloc).",
    )
    measure: Literal["once", "paper"] = Field(
        "once",
        description=(
            "once: one run, its wall time (the reply's measured field says how each figure "
            "was obtained); paper: the paper's protocol (warm-up, repeats, a memory run), "
            "all within the time limit."
        ),
    )
    selector: Literal["default", "paper"] = Field(
        "default",
        description=(
            "With priority: default is the active calibration (or the shipped one); "
            "paper is the paper's Algorithm 1, kept as a baseline."
        ),
    )

    @model_validator(mode="after")
    def _one_of_each(self) -> Self:
        if (self.grid is None) == (self.map_id is None):
            raise ValueError("give exactly one of grid or map_id")
        if (self.planner is None) == (self.priority is None):
            raise ValueError("give exactly one of planner or priority")
        if self.params is not None and self.planner is None:
            raise ValueError("params go with an explicit planner, not with priority")
        return self


class SolutionOut(_Model):
    """One solution of an anytime planner."""

    epsilon: float = Field(description="Suboptimality bound of this solution.")
    cost: float = Field(description="Its path cost.")
    elapsed_ms: float = Field(description="When it was found, since the start.")
    expansions: int = Field(description="Expansions up to it.")


class PlanMetrics(_Model):
    """What the measuring harness measured (it trusts none of the planner's claims)."""

    path_cost: float | None = Field(description="Recomputed cost of the path; null without one.")
    path_length: int = Field(description="Cells on the path, endpoints included.")
    solving_time_ms: float = Field(description="Wall time of the plan call.")
    memory_kb: float | None = Field(
        None, description="Peak KB allocated by the planner (own run); null if not measured."
    )
    expansions: int = Field(description="States expanded.")
    generated: int = Field(description="States pushed onto the open list.")
    touched: int = Field(description="Distinct states given a value.")
    peak_open: int = Field(description="Largest open-list size.")
    lookahead_iterations: int = Field(description="Lookahead searches (real-time planners).")
    replans: int = Field(description="Replans (incremental planners).")
    solutions: list[SolutionOut] = Field(description="Anytime planners' improving solutions.")
    extras: dict[str, float] = Field(description="Family-specific figures, e.g. bound.")


class Selection(_Model):
    """How the planner was chosen."""

    method: Literal["explicit", "selector"] = Field(
        description="explicit: named in the request; selector: picked for the priority."
    )
    selector: str | None = Field(None, description="Which selector decided (e.g. paper).")
    priority: Priority | None = Field(None, description="The priority served.")
    rule: str | None = Field(None, description="The rule that fired, in words.")
    features: dict[str, float] = Field(
        default_factory=dict, description="Feature values the rule read."
    )
    thresholds: dict[str, float] = Field(
        default_factory=dict, description="Thresholds the rule compared against."
    )
    alternatives: list[str] = Field(
        default_factory=list, description="The other planners the rule could have picked."
    )


class MapRef(_Model):
    """The stored map a request used."""

    id: str = Field(description="The map's id.")
    content_hash: str = Field(description="SHA-256 content hash of its cells.")


class PlanResponse(_Model):
    """The outcome of a plan."""

    status: Literal["found", "no_path", "budget_exhausted"] = Field(
        description="found; no_path (the goal is unreachable); budget_exhausted (limit hit)."
    )
    planner: str = Field(description="The planner that ran.")
    path: list[tuple[int, int]] = Field(
        description="[x, y] cells from start to goal (a real-time planner's trajectory).",
        examples=[[[0, 0], [1, 0], [2, 0]]],
    )
    metrics: PlanMetrics = Field(description="Measured figures.")
    measured: dict[str, str] = Field(
        description="How each figure was obtained (metric name -> method, in words)."
    )
    selection: Selection = Field(description="How the planner was chosen.")
    map: MapRef | None = Field(None, description="The stored map used, for map_id requests.")


class BatchQuery(_Model):
    """One query of a batch: a start and a goal on the batch's map."""

    start: Point = Field(description="Start cell.")
    goal: Point = Field(description="Goal cell.")


class BatchRequest(_Model):
    """Many queries on one stored map, one planner (named or picked per query)."""

    queries: list[BatchQuery] = Field(
        description="The queries, answered in order; at most the server's max_batch_queries."
    )
    planner: str | None = Field(None, description="Name of an installed planner; or priority.")
    params: dict[str, Any] | None = Field(None, description="The planner's parameters.")
    priority: Priority | None = Field(
        None, description="Let the selector pick the planner for each query; or planner."
    )
    selector: Literal["default", "paper"] = Field("default", description="As in /v1/plan.")
    movement: Movement = Field(Movement.OCTILE, description="As in /v1/plan.")
    heuristic: Heuristic = Field(Heuristic.OCTILE, description="As in /v1/plan.")
    time_limit_ms: float | None = Field(None, gt=0, description="Time limit of each query.")
    max_expansions: int | None = Field(
        None, ge=1, le=2**62, description="Expansion limit of each query."
    )

    @model_validator(mode="after")
    def _one_of(self) -> Self:
        if (self.planner is None) == (self.priority is None):
            raise ValueError("give exactly one of planner or priority")
        if self.params is not None and self.planner is None:
            raise ValueError("params go with an explicit planner, not with priority")
        return self


class BatchResult(_Model):
    """One query's answer: a plan reply, or a problem that concerns this query alone."""

    status: Literal["found", "no_path", "budget_exhausted", "error"] = Field(
        description="As in /v1/plan, or error (see problem)."
    )
    planner: str | None = Field(None, description="The planner that ran.")
    path: list[tuple[int, int]] = Field([], description="[x, y] cells, start first.")
    metrics: PlanMetrics | None = Field(None, description="Measured figures.")
    problem: dict[str, Any] | None = Field(
        None, description="For status error: the problem document (code, detail, ...)."
    )


class BatchResponse(_Model):
    """One result per query, in the order of the request."""

    results: list[BatchResult] = Field(description="One result per query, in order.")
    measured: dict[str, str] = Field(description="How each figure was obtained.")
    map: MapRef = Field(description="The stored map used.")


class SelectResponse(_Model):
    """A selection dry run: the pick and why, without planning."""

    planner: str = Field(description="The planner that would run.")
    installed: bool = Field(description="Whether that planner is installed here.")
    selection: Selection = Field(description="How it was chosen.")


class CapabilitiesOut(_Model):
    """A planner's declared capabilities."""

    movements: list[str] = Field(description="Movement models it handles.")
    heuristics: list[str] = Field(description="Heuristics it handles.")
    session: Literal["none", "fixed-start", "moving-start"] = Field(
        description="Sessions: none, cells may change (fixed-start), or the start may move too."
    )
    execution: Literal["thread", "process"] = Field(
        description="Where the service runs it: a thread (releases the GIL) or a worker process."
    )


class PlannerOut(_Model):
    """An installed planner."""

    name: str = Field(description="Entry-point name, used in plan requests.")
    version: str = Field(description="The planner's own version.")
    family: str = Field(
        description="optimal, bounded-suboptimal, unbounded, anytime, real-time or incremental."
    )
    description: str = Field(description="One line about it.")
    distribution: str = Field(description="The Python distribution that provides it.")
    distribution_version: str = Field(description="That distribution's version.")
    entry_point: str = Field(description="module:Class.")
    params_schema: dict[str, Any] = Field(description="JSON schema of its params.")
    params_defaults: dict[str, Any] = Field(description="Its default params.")
    capabilities: CapabilitiesOut = Field(description="What it declares it can do.")
    param_roles: dict[str, str] = Field(
        description="Role (lookahead, weight, final_epsilon) -> the params field that plays it."
    )
    warm: str | None = Field(None, description="Warm-up outcome at start: ok, or the error.")


class BrokenPluginOut(_Model):
    """A plugin that failed to load, and why."""

    name: str = Field(description="Entry-point name.")
    distribution: str = Field(description="Distribution that registered it.")
    distribution_version: str = Field(description="Its version.")
    entry_point: str = Field(description="module:Class it points at.")
    error: str = Field(description="Why it failed.")


class PlannersOut(_Model):
    """Installed planners and broken plugins."""

    planners: list[PlannerOut] = Field(description="Planners that loaded.")
    broken: list[BrokenPluginOut] = Field(description="Plugins that did not, with errors.")


class MapCreateRows(RowsGrid):
    """Store a grid given as text rows."""

    name: str | None = Field(None, max_length=255, description="Optional label.")


class MapCreateBits(BitsGrid):
    """Store a bit-packed grid."""

    name: str | None = Field(None, max_length=255, description="Optional label.")


class MapOut(_Model):
    """A stored map's metadata (and its cells, when asked for)."""

    id: str = Field(description="Id: the SHA-256 content hash (same content, same id).")
    content_hash: str = Field(description="SHA-256 over the size and the bit-packed cells.")
    width: int = Field(description="Columns.")
    height: int = Field(description="Rows.")
    cells: int = Field(description="width * height.")
    density: float = Field(description="Fraction of blocked cells.")
    name: str | None = Field(None, description="Label given at upload.")
    source: str = Field(description="Where it came from: upload, movingai, generator, ...")
    created_at: datetime = Field(description="When it was first stored.")
    grid: RowsGrid | BitsGrid | None = Field(
        None, description="The cells, with ?grid=rows or ?grid=bits."
    )


class MapPage(_Model):
    """A page of stored maps, oldest first."""

    items: list[MapOut] = Field(description="Maps on this page (without cells).")
    total: int = Field(description="Maps stored in all.")
    offset: int = Field(description="Index of the first item.")
    limit: int = Field(description="Page size asked for.")


class Health(_Model):
    """Liveness."""

    status: Literal["ok"] = Field(description="Always ok when the process answers.")


class Readiness(_Model):
    """Readiness, check by check."""

    status: Literal["ready"] = Field(description="ready: every check passed.")
    checks: dict[str, str] = Field(description="Each check and what it found.")
    ready_planners: list[str] = Field(description="Planners warm and usable now.")
    compiling_planners: list[str] = Field(
        description="Planners still compiling (a plan for one is a 503 with Retry-After)."
    )


class Problem(BaseModel):
    """An error, as RFC 9457 application/problem+json."""

    model_config = ConfigDict(extra="allow")

    type: str = Field(description="URI naming the problem type.")
    title: str = Field(description="Short summary of the HTTP status.")
    status: int = Field(description="HTTP status code.")
    detail: str = Field(description="What went wrong and what to change.")
    code: str = Field(description="Machine-readable code (see the errors table).")
    errors: list[dict[str, Any]] | None = Field(
        None, description="Field errors (validation_error, bad_params)."
    )
    installed: list[str] | None = Field(None, description="Installed planners (unknown_planner).")
    supported: list[str] | None = Field(
        None, description="Movement models the planner handles (unsupported_movement)."
    )
    line: int | None = Field(None, description="1-based row/line of a malformed grid.")
    column: int | None = Field(None, description="1-based column of a malformed grid.")
    which: str | None = Field(None, description="start or goal (endpoint problems).")
    cell: Point | None = Field(None, description="The offending endpoint.")
    cells: int | None = Field(None, description="Cells in the grid (grid_too_large).")
    limit: float | None = Field(None, description="The limit that was exceeded.")
    request_id: str | None = Field(
        None, description="The request's X-Request-ID (internal_error): quote it to the operator."
    )

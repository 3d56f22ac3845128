"""Request and response models of map patches and replanning sessions (v1)."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import ConfigDict, Field, StrictBool, StrictInt

from gridpilot.plugins.dynamic import EpisodeSpec
from gridpilot.selector.dynamic import DynamicPriority
from gridpilot.service.schemas import MapOut, MapRef, PlanRequest, Point, Selection, _Model

__all__ = [
    "CellChangeIn",
    "EpisodeMetricsOut",
    "MapPatchIn",
    "MapPatchOut",
    "MoveOut",
    "NavigateRequest",
    "NavigateResponse",
    "NavigationSelection",
    "ReplanMetrics",
    "ReplanOut",
    "ReplanRequest",
    "SessionInfo",
    "SessionOut",
]

_STATUS = Literal["found", "no_path", "budget_exhausted"]
_STATUS_DOC = "found; no_path (the goal is unreachable); budget_exhausted (limit hit)."


class MapPatchIn(_Model):
    """Cells pasted with their top-left corner at ``(x, y)``, each replacing the map's."""

    x: StrictInt = Field(ge=0, le=2**31 - 1, description="Column of the patch's left edge.")
    y: StrictInt = Field(ge=0, le=2**31 - 1, description="Row of the patch's top edge.")
    rows: list[str] = Field(
        min_length=1,
        description="Rows top to bottom, all as wide: . G S free; # @ O T W blocked.",
        examples=[["..", "@@"]],
    )


class MapPatchOut(_Model):
    """The patched map (a new id: ids are content hashes) and the cells that changed."""

    map: MapOut = Field(description="The map after the patches, stored.")
    parent: str = Field(description="Id of the map the patches were pasted on.")
    changed: list[tuple[int, int, bool]] = Field(
        description="[x, y, blocked] of every cell whose state changed, row-major."
    )
    changed_count: int = Field(description="How many cells changed.")


class CellChangeIn(_Model):
    """Set a cell blocked or free."""

    x: StrictInt = Field(description="Column.")
    y: StrictInt = Field(description="Row.")
    blocked: StrictBool = Field(description="true: blocked; false: free.")


class ReplanRequest(_Model):
    """Cell changes and the agent's new position, for the next plan of a session."""

    changes: list[CellChangeIn] = Field(
        default_factory=list, max_length=1_000_000, description="Cells that changed."
    )
    start: Point | None = Field(None, description="The new start; default: unchanged.")
    time_limit_ms: float | None = Field(
        None, gt=0, description="Time limit of this replan; default and ceiling as for plans."
    )


class ReplanMetrics(_Model):
    """What one (re)plan of a session did; the path is checked on the session's grid."""

    path_cost: float | None = Field(description="Recomputed cost of the path; null without one.")
    path_length: int = Field(description="Cells on the path, endpoints included.")
    solving_time_ms: float = Field(description="Wall time of the repair or of the fresh plan.")
    expansions: int = Field(description="States expanded by this replan.")
    generated: int = Field(description="States pushed onto the open list.")
    touched: int = Field(description="Distinct states given a value.")
    peak_open: int = Field(description="Largest open-list size.")
    reused_state: bool = Field(
        description="true: the planner repaired its kept search; false: planned from scratch."
    )
    changed_cells: int = Field(description="Cells of this request that changed state.")


class _Plan(_Model):
    status: _STATUS = Field(description=_STATUS_DOC)
    planner: str = Field(description="The session's planner.")
    path: list[tuple[int, int]] = Field(description="[x, y] cells from the start to the goal.")
    metrics: ReplanMetrics = Field(description="This plan's figures.")
    replan: int = Field(description="0 for the first plan, then 1, 2, ...")


class SessionOut(_Plan):
    """A new session and its first plan."""

    id: str = Field(description="The session's id, for /v1/sessions/{id}.")
    selection: Selection = Field(description="How the planner was chosen.")
    map: MapRef | None = Field(None, description="The stored map used, for map_id requests.")


class ReplanOut(_Plan):
    """A replan of a session."""

    id: str = Field(description="The session's id.")


class SessionInfo(_Model):
    """A session's state."""

    id: str = Field(description="The session's id.")
    planner: str = Field(description="Its planner.")
    session: Literal["none", "fixed-start", "moving-start"] = Field(
        description="How the planner replans: from scratch, re-rooted when the start moves, "
        "or repairing its search for every change and move."
    )
    width: int = Field(description="Columns of its grid.")
    height: int = Field(description="Rows of its grid.")
    start: Point = Field(description="The current start.")
    goal: Point = Field(description="The goal.")
    blocked_cells: int = Field(description="Blocked cells of its grid now.")
    replans: int = Field(description="Plans made so far, the first included.")
    created_at: datetime = Field(description="When it was opened.")
    idle_s: float = Field(description="Seconds since it was last used.")
    ttl_s: float = Field(description="It closes after this many idle seconds.")


_NAV_EXAMPLES: list[Any] = [
    {"grid": {"rows": ["......", ".####.", "......"]}, "start": {"x": 0, "y": 0},
     "goal": {"x": 5, "y": 2}, "planner": "dstar_lite",
     "episode": {"kind": "unknown", "sensor_radius": 2}},
]  # fmt: skip


class NavigateRequest(PlanRequest):
    """A whole navigation episode: the ``/v1/plan`` body and the ``episode`` settings.

    ``time_limit_ms`` limits the whole episode (default and ceiling as for plans);
    ``max_expansions`` limits each planner call.
    """

    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": _NAV_EXAMPLES})

    # Navigation has its own priorities (reaction_time, total_planning_time, path_cost).
    priority: DynamicPriority | None = Field(  # type: ignore[assignment]
        None, description="Let the dynamic selector pick the planner best at this; or planner."
    )
    episode: EpisodeSpec = Field(
        default_factory=EpisodeSpec,
        description="Kind (unknown, changes, events), sensor, change process and limits.",
    )
    measure_memory: bool = Field(
        False,
        description="Also run the episode again under tracemalloc for peak_memory_kb "
        "(within the same time limit again).",
    )


class MoveOut(_Model):
    """One step of an episode."""

    move: int = Field(description="Step number, 0 first.")
    cell: tuple[int, int] = Field(description="[x, y] where the agent stood at this step.")
    observed: list[tuple[int, int, bool]] = Field(
        description="[x, y, blocked] of the cells whose belief changed when it sensed here."
    )
    world_changes: list[tuple[int, int, bool]] = Field(
        description="[x, y, blocked] of the true-world changes just before this step."
    )
    replanned: bool = Field(description="Whether the planner planned at this step.")
    planning_ms: float = Field(description="Planning time spent at this step.")
    expansions: int = Field(description="States expanded at this step.")


class EpisodeMetricsOut(_Model):
    """An episode's figures; null where a figure does not exist or was not asked for."""

    moves: int = Field(description="Moves taken (waits included).")
    traversed_cost: float = Field(description="Cost of the trajectory.")
    optimal_cost: float | None = Field(description="Omniscient optimum on the initial map.")
    cost_ratio: float | None = Field(description="traversed_cost / optimal_cost, when reached.")
    total_planning_ms: float = Field(description="Planning time over the whole episode.")
    max_move_planning_ms: float = Field(description="Longest planning time of one move.")
    p95_move_planning_ms: float = Field(description="95th percentile of move planning time.")
    replans: int = Field(description="Steps at which the planner planned.")
    expansions: int = Field(description="States expanded over the episode.")
    peak_memory_kb: float | None = Field(description="Peak KB (own run; measure_memory).")


class NavigationSelection(Selection):
    """How the planner of an episode was chosen."""

    priority: DynamicPriority | None = Field(  # type: ignore[assignment]
        None, description="The dynamic priority served."
    )


class NavigateResponse(_Model):
    """A whole episode: how it ended, the trajectory, every step, and the metrics."""

    status: Literal["reached", "unreachable", "gave_up", "budget_exhausted"] = Field(
        description="reached; unreachable (proved, for good); gave_up (waited, world may "
        "change); budget_exhausted (max_moves or the time limit)."
    )
    planner: str = Field(description="The planner the agent used.")
    selection: NavigationSelection = Field(description="How the planner was chosen.")
    trajectory: list[tuple[int, int]] = Field(description="[x, y] one cell a move, start first.")
    moves: list[MoveOut] = Field(description="Every step, in order.")
    metrics: EpisodeMetricsOut = Field(description="The episode's figures.")
    map: MapRef | None = Field(None, description="The stored map used, for map_id requests.")

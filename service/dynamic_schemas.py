"""Request and response models of map patches and replanning sessions (v1)."""

from __future__ import annotations

from datetime import datetime
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from gridpilot.service.schemas import MapOut, MapRef, Point, Selection

__all__ = [
    "CellChangeIn",
    "MapPatchIn",
    "MapPatchOut",
    "ReplanMetrics",
    "ReplanOut",
    "ReplanRequest",
    "SessionInfo",
    "SessionOut",
]

_STATUS = Literal["found", "no_path", "budget_exhausted"]
_STATUS_DOC = "found; no_path (the goal is unreachable); budget_exhausted (limit hit)."


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class MapPatchIn(_Model):
    """Cells pasted with their top-left corner at ``(x, y)``, each replacing the map's."""

    x: int = Field(ge=0, le=2**31 - 1, description="Column of the patch's left edge.")
    y: int = Field(ge=0, le=2**31 - 1, description="Row of the patch's top edge.")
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

    x: int = Field(description="Column.")
    y: int = Field(description="Row.")
    blocked: bool = Field(description="true: blocked; false: free.")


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

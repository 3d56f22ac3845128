"""Selector calibrations over HTTP: list, show, fit from sweeps, activate.

A calibration fitted on planner versions that are no longer installed (or on planners
that are gone) is flagged ``stale``, with the planners that changed; it still works,
but its picks describe planners that no longer exist as measured.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Path, Query, status
from pydantic import BaseModel, Field, StrictBool
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from gridpilot.benchmarks.calibration_store import (
    activate_calibration,
    calibrate,
    calibration_summary,
    get_calibration,
    list_calibrations,
)
from gridpilot.service.auth import ReadKey, WriteKey
from gridpilot.service.deps import StateDep
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import WHOLE
from gridpilot.service.selection import ActiveSelector
from gridpilot.service.state import ServiceState

__all__ = ["CalibrationOut", "CalibrationPage", "CalibrationRequest", "router"]

router = APIRouter(prefix="/v1/calibrations", tags=["calibrations"])

#: Ids are database integers: anything beyond 32 bits cannot name a calibration.
_ID_MAX = 2**31 - 1
CalibrationId = Annotated[WHOLE, Path(ge=1, le=_ID_MAX, description="A calibration's id.")]


class CalibrationOut(BaseModel):
    """A stored calibration and its provenance."""

    id: int = Field(description="The calibration's id.")
    method: str = Field(description="threshold or tree.")
    active: bool = Field(description="Whether priority requests use it now.")
    sweeps: list[int] = Field(description="The sweeps it was fitted from.")
    planner_versions: dict[str, str] = Field(description="Planner versions in its data.")
    created_at: datetime = Field(description="When it was fitted (ISO 8601, UTC).")
    note: str | None = Field(None, description="Free text stored with it.")
    stale: bool = Field(description="Some planner it was fitted on changed or is gone.")
    stale_planners: dict[str, dict[str, str | None]] = Field(
        description="planner -> {fitted, installed} versions, for the ones that differ."
    )
    scores: dict[str, Any] | None = Field(
        None, description="Cross-validated evaluation, when it was evaluated."
    )
    model: dict[str, Any] | None = Field(
        None, description="The fitted rules (JSON), on the single-calibration routes."
    )


class CalibrationRequest(BaseModel):
    """Fit a calibration from benchmark sweeps."""

    sweeps: list[Annotated[int, Field(ge=1, le=_ID_MAX)]] | None = Field(
        None, description="Sweep ids (default: all sweeps)."
    )
    method: Literal["threshold", "tree"] = Field(
        "threshold",
        description="threshold: the paper's rule with D re-fitted; tree: a cost-sensitive tree.",
    )
    activate: StrictBool = Field(False, description="Make it the active calibration.")
    evaluate: StrictBool = Field(False, description="Cross-validate and store the scores.")
    note: str | None = Field(None, max_length=1000, description="Free text stored with it.")


class CalibrationPage(BaseModel):
    """A page of calibrations, newest first."""

    items: list[CalibrationOut] = Field(description="Calibrations on this page.")
    total: int = Field(description="Calibrations stored in all.")
    offset: int = Field(description="Index of the first item.")
    limit: int = Field(description="Page size asked for.")


def _installed(state: ServiceState) -> dict[str, str]:
    return {info.name: str(info.planner.version) for info in state.registry}


def _out(state: ServiceState, record: Any, *, model: bool) -> dict[str, Any]:
    out = calibration_summary(record, installed=_installed(state))
    # One time-zone format everywhere: aware UTC (SQLite hands back naive datetimes).
    created = record.created_at
    out["created_at"] = created if created.tzinfo is not None else created.replace(tzinfo=UTC)
    if not model:
        out["model"] = None
    return out


def _refresh(state: ServiceState) -> None:
    if isinstance(state.selector, ActiveSelector):
        state.selector.invalidate()


@router.get(
    "",
    response_model=CalibrationPage,
    summary="List calibrations",
    responses=problems(401, 403, 429, 503),
)
def calibrations(
    state: StateDep,
    _caller: ReadKey,
    offset: Annotated[WHOLE, Query(ge=0, le=_ID_MAX, description="Index of the first one.")] = 0,
    limit: Annotated[WHOLE, Query(ge=1, le=200, description="Page size.")] = 50,
) -> dict[str, Any]:
    """A page of the stored calibrations, newest first (without the model)."""
    with state.sessions() as session:
        records = list_calibrations(session)
        page = [_out(state, r, model=False) for r in records[offset : offset + limit]]
    return {"items": page, "total": len(records), "offset": offset, "limit": limit}


@router.get(
    "/{calibration_id}",
    response_model=CalibrationOut,
    summary="One calibration",
    responses=problems(401, 403, 404, 429, 503),
)
def calibration(
    calibration_id: CalibrationId, state: StateDep, _caller: ReadKey
) -> dict[str, Any]:
    """A calibration with its fitted rules."""
    with state.sessions() as session:
        # CalibrationNotFoundError -> 404 calibration_not_found (service/problems.py)
        return _out(state, get_calibration(session, calibration_id=calibration_id), model=True)


def _fit(state: ServiceState, body: CalibrationRequest) -> dict[str, Any]:
    session: Session
    with state.sessions.begin() as session:
        fitted = calibrate(
            session,
            sweep_ids=body.sweeps,
            method=body.method,
            evaluate=body.evaluate,
            activate=body.activate,
            note=body.note,
        )
        assert fitted.record is not None  # stored by default
        return _out(state, fitted.record, model=True)


@router.post(
    "",
    response_model=CalibrationOut,
    status_code=status.HTTP_201_CREATED,
    summary="Fit a calibration from sweeps",
    responses=problems(401, 403, 415, 422, 429, 503),
)
async def create(body: CalibrationRequest, state: StateDep, _caller: WriteKey) -> dict[str, Any]:
    """Fit ``method`` on the sweeps' results, store it, and activate it if asked.
    Fitting is CPU work: it runs off the event loop."""
    # No results in those sweeps or too few groups: CalibrationInputError -> 422.
    out = await run_in_threadpool(_fit, state, body)
    _refresh(state)
    return out


@router.post(
    "/{calibration_id}/activate",
    response_model=CalibrationOut,
    summary="Make a calibration the active one",
    responses=problems(401, 403, 404, 429, 503),
)
def activate(calibration_id: CalibrationId, state: StateDep, _caller: WriteKey) -> dict[str, Any]:
    """From now on priority requests use this calibration (one is active at a time)."""
    with state.sessions.begin() as session:
        record = activate_calibration(session, calibration_id=calibration_id)
        out = _out(state, record, model=False)
    _refresh(state)
    return out

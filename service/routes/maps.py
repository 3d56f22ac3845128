"""Stored maps: upload (JSON rows, JSON bit-packed, or a .map / text-rows file),
fetch, list, delete. A map is a row of the content-addressed ``grids`` table."""

from __future__ import annotations

from datetime import UTC
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Query, Request, Response
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import TypeAdapter, ValidationError
from starlette.concurrency import run_in_threadpool
from starlette.datastructures import UploadFile

from gridpilot.benchmarks.db.grids import (
    GridRecord,
    count_grids,
    delete_grid,
    get_grid,
    list_grids,
    put_grid,
    to_grid,
)
from gridpilot.plugins.errors import GridFormatError
from gridpilot.plugins.formats import grid_from_rows, parse_movingai_map
from gridpilot.plugins.grid import Grid
from gridpilot.service.deps import SessionDep, StateDep
from gridpilot.service.planning import decode_grid
from gridpilot.service.problems import MapNotFoundError, UnsupportedMediaTypeError
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import MapCreateBits, MapCreateRows, MapOut, MapPage
from gridpilot.service.state import ServiceState

__all__ = ["router"]

router = APIRouter(prefix="/v1/maps", tags=["maps"])

_CREATE: TypeAdapter[MapCreateRows | MapCreateBits] = TypeAdapter(MapCreateRows | MapCreateBits)

_UPLOAD_BODY = {
    "required": True,
    "content": {
        "application/json": {"schema": {"anyOf": [
            MapCreateRows.model_json_schema(), MapCreateBits.model_json_schema()
        ]}},
        "multipart/form-data": {"schema": {
            "type": "object",
            "required": ["file"],
            "properties": {
                "file": {"type": "string", "format": "binary",
                         "description": "A MovingAI .map file or text rows."},
                "name": {"type": "string", "description": "Optional label."},
            },
        }},
        "text/plain": {"schema": {
            "type": "string", "description": "A MovingAI .map file or text rows."
        }},
    },
}  # fmt: skip


def _out(record: GridRecord, grid: Literal["rows", "bits"] | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {
        "id": record.id,
        "content_hash": record.id,
        "width": record.width,
        "height": record.height,
        "cells": record.cells,
        "density": record.density,
        "name": record.name,
        "source": record.source,
        # SQLite hands back naive datetimes; they were written in UTC.
        "created_at": (
            record.created_at
            if record.created_at.tzinfo is not None
            else record.created_at.replace(tzinfo=UTC)
        ),
    }
    if grid is not None:
        cells = to_grid(record)
        if grid == "rows":
            out["grid"] = {"rows": cells.to_rows()}
        else:
            out["grid"] = {"width": cells.width, "height": cells.height, "bits": cells.to_bits()}
    return out


def _parse_text(text: str, max_cells: int) -> Grid:
    if text.lstrip().startswith(("type ", "height ", "width ")):
        return parse_movingai_map(text, max_cells=max_cells)
    rows = [line for line in text.splitlines() if line.strip()]
    return grid_from_rows(rows, max_cells=max_cells)


def _decode_text(raw: bytes) -> str:
    try:
        return raw.decode("ascii")
    except UnicodeDecodeError as exc:
        raise GridFormatError(f"map text must be ASCII (byte {exc.start} is not)") from None


async def _grid_from_request(request: Request, state: ServiceState) -> tuple[Grid, str | None]:
    max_cells = state.settings.max_cells
    kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if kind == "application/json" or kind.endswith("+json"):
        body = await request.body()
        try:
            spec = _CREATE.validate_json(body)
        except ValidationError as exc:
            raise RequestValidationError(exc.errors(include_url=False)) from None
        grid = await run_in_threadpool(decode_grid, spec, max_cells=max_cells)
        return grid, spec.name
    if kind == "multipart/form-data":
        async with request.form(max_files=1, max_fields=4) as form:
            upload, name = form.get("file"), form.get("name")
            if not isinstance(upload, UploadFile):
                raise GridFormatError("multipart upload needs a 'file' part holding the map")
            text = _decode_text(await upload.read())
            filename = upload.filename
        grid = await run_in_threadpool(_parse_text, text, max_cells)
        return grid, (name if isinstance(name, str) and name else filename)
    if kind in ("text/plain", "application/octet-stream", ""):
        text = _decode_text(await request.body())
        return await run_in_threadpool(_parse_text, text, max_cells), None
    raise UnsupportedMediaTypeError(
        f"content type {kind!r} is not read here; send application/json, "
        "multipart/form-data (a 'file' part) or text/plain"
    )


def _store(state: ServiceState, grid: Grid, name: str | None) -> tuple[dict[str, Any], bool]:
    with state.sessions.begin() as session:
        existed = get_grid(session, grid_id=grid.content_hash) is not None
        record = put_grid(session, grid=grid, name=name, source="upload")
        return _out(record), not existed


@router.post(
    "",
    status_code=201,
    response_model=MapOut,
    summary="Store a map",
    openapi_extra={"requestBody": _UPLOAD_BODY},
    responses={200: {"model": MapOut, "description": "Already stored (same content, same id)."},
               **problems(413, 415, 422)},
)  # fmt: skip
async def create_map(
    request: Request,
    state: StateDep,
    name: Annotated[str | None, Query(max_length=255, description="Optional label.")] = None,
) -> JSONResponse:
    """Store a grid given as JSON (rows or bit-packed), a multipart file upload or
    plain text (a MovingAI .map or text rows); returns its id, the SHA-256 content
    hash. Storing the same content again returns the same id (200)."""
    grid, given_name = await _grid_from_request(request, state)
    out, created = await run_in_threadpool(_store, state, grid, name or given_name)
    body = MapOut.model_validate(out).model_dump(mode="json")
    return JSONResponse(
        body, status_code=201 if created else 200, headers={"Location": f"/v1/maps/{out['id']}"}
    )


@router.get("", response_model=MapPage, summary="List stored maps")
def list_maps(
    session: SessionDep,
    offset: Annotated[int, Query(ge=0, le=2**31 - 1, description="Index of the first map.")] = 0,
    limit: Annotated[int, Query(ge=1, le=1000, description="Page size.")] = 50,
) -> dict[str, Any]:
    """A page of stored maps (metadata only), oldest first."""
    records = list_grids(session, offset=offset, limit=limit)
    return {
        "items": [_out(r) for r in records],
        "total": count_grids(session),
        "offset": offset,
        "limit": limit,
    }


@router.get("/{map_id}", response_model=MapOut, summary="One stored map", responses=problems(404))
def get_map(
    map_id: str,
    session: SessionDep,
    grid: Annotated[
        Literal["rows", "bits"] | None,
        Query(description="Include the cells as text rows or bit-packed."),
    ] = None,
) -> dict[str, Any]:
    """A stored map's metadata, and its cells with ``?grid=rows`` or ``?grid=bits``."""
    record = get_grid(session, grid_id=map_id)
    if record is None:
        raise MapNotFoundError(map_id)
    return _out(record, grid)


@router.delete(
    "/{map_id}", status_code=204, summary="Delete a stored map", responses=problems(404)
)
def delete_map(map_id: str, state: StateDep) -> Response:
    """Delete the map; plans by its id then get 404."""
    with state.sessions.begin() as session:
        if not delete_grid(session, grid_id=map_id):
            raise MapNotFoundError(map_id)
    state.maps.evict(map_id)
    return Response(status_code=204)

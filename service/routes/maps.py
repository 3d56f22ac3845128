"""Stored maps: upload (JSON rows, JSON bit-packed, or a .map / text-rows file as
multipart), fetch, list, delete. A map is a row of the content-addressed ``grids``
table; its upload (owner key, size for the quotas) is a ``map_owners`` row, so that
deleting an upload never breaks benchmark rows that use the same grid."""

from __future__ import annotations

from datetime import UTC
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Query, Request, Response
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import TypeAdapter, ValidationError
from starlette.concurrency import run_in_threadpool
from starlette.datastructures import UploadFile

from gridpilot.benchmarks.db.grids import GridRecord, put_grid, to_grid
from gridpilot.benchmarks.db.owners import (
    count_maps,
    grid_in_use,
    owner_of,
    owner_usage,
    record_owner,
    remove_map,
)
from gridpilot.benchmarks.db.owners import get_map as get_stored_map
from gridpilot.benchmarks.db.owners import list_maps as list_stored_maps
from gridpilot.plugins.errors import GridFormatError
from gridpilot.plugins.formats import grid_from_rows, parse_movingai_map
from gridpilot.plugins.grid import Grid
from gridpilot.service.auth import ReadKey, WriteKey
from gridpilot.service.deps import SessionDep, StateDep
from gridpilot.service.keys import Caller
from gridpilot.service.planning import decode_grid
from gridpilot.service.problems import (
    MapInUseError,
    MapNotFoundError,
    NotOwnerError,
    QuotaExceededError,
    UnsupportedMediaTypeError,
)
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import WHOLE, MapCreateBits, MapCreateRows, MapOut, MapPage
from gridpilot.service.state import ServiceState

__all__ = ["router"]

router = APIRouter(prefix="/v1/maps", tags=["maps"])

_CREATE: TypeAdapter[MapCreateRows | MapCreateBits] = TypeAdapter(MapCreateRows | MapCreateBits)

#: Longest map label (a free-text column: bounded).
_MAX_NAME = 255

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
                "name": {"type": "string", "maxLength": _MAX_NAME,
                         "description": "Optional label."},
            },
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
        if isinstance(name, str) and len(name) > _MAX_NAME:
            raise RequestValidationError(
                [{"type": "string_too_long", "loc": ("body", "name"), "input": None,
                  "msg": f"the 'name' part has {len(name)} characters; at most {_MAX_NAME}"}]
            )  # fmt: skip
        grid = await run_in_threadpool(_parse_text, text, max_cells)
        label = name if isinstance(name, str) and name else filename
        # The file's own name is not a declared field: a long one is cut, not refused.
        return grid, (label[:_MAX_NAME] if label else None)
    # text/plain is what a cross-site page can send without a preflight: not taken.
    raise UnsupportedMediaTypeError(
        f"content type {kind!r} is not read here; send application/json, "
        "or multipart/form-data with a 'file' part holding the map"
    )


def _check_quota(state: ServiceState, session: Any, owner: str, nbytes: int) -> None:
    count, used = owner_usage(session, owner=owner)
    settings = state.settings
    if count + 1 > settings.max_maps_per_key:
        raise QuotaExceededError(
            f"this key already stores {count} maps, its quota; delete some first"
        )
    if used + nbytes > settings.max_map_bytes_per_key:
        raise QuotaExceededError(
            f"this map ({nbytes} packed bytes) would take the key's stored maps to "
            f"{used + nbytes} bytes, over its quota of {settings.max_map_bytes_per_key}"
        )


def store_map(
    state: ServiceState, grid: Grid, name: str | None, caller: Caller
) -> tuple[dict[str, Any], bool]:
    nbytes = (grid.cells + 7) // 8
    with state.sessions.begin() as session:
        visible = get_stored_map(session, grid_id=grid.content_hash) is not None
        uploaded = owner_of(session, grid_id=grid.content_hash) is not None
        if not uploaded:
            _check_quota(state, session, caller.owner, nbytes)
        record = put_grid(session, grid=grid, name=name, source="upload")
        record_owner(session, grid_id=record.id, owner=caller.owner, nbytes=nbytes)
        return _out(record), not visible


@router.post(
    "",
    status_code=201,
    response_model=MapOut,
    summary="Store a map",
    openapi_extra={"requestBody": _UPLOAD_BODY},
    responses={200: {"model": MapOut, "description": "Already stored (same content, same id)."},
               **problems(400, 401, 403, 413, 415, 422, 429)},
)  # fmt: skip
async def create_map(
    request: Request,
    state: StateDep,
    caller: WriteKey,
    name: Annotated[str | None, Query(max_length=_MAX_NAME, description="Optional label.")] = None,
) -> JSONResponse:
    """Store a grid given as JSON (rows or bit-packed) or a multipart file upload (a
    MovingAI .map or text rows); returns its id, the SHA-256 content hash. Storing
    the same content again returns the same id (200). The key that first stored it
    owns it; each key has a quota of maps and bytes."""
    grid, given_name = await _grid_from_request(request, state)
    out, created = await run_in_threadpool(store_map, state, grid, name or given_name, caller)
    body = MapOut.model_validate(out).model_dump(mode="json")
    return JSONResponse(
        body, status_code=201 if created else 200, headers={"Location": f"/v1/maps/{out['id']}"}
    )


@router.get(
    "", response_model=MapPage, summary="List stored maps", responses=problems(401, 403, 429)
)
def list_maps(
    session: SessionDep,
    _caller: ReadKey,
    offset: Annotated[WHOLE, Query(ge=0, le=2**31 - 1, description="Index of the first map.")] = 0,
    limit: Annotated[WHOLE, Query(ge=1, le=1000, description="Page size.")] = 50,
) -> dict[str, Any]:
    """A page of stored maps (metadata only), oldest first."""
    records = list_stored_maps(session, offset=offset, limit=limit)
    return {
        "items": [_out(r) for r in records],
        "total": count_maps(session),
        "offset": offset,
        "limit": limit,
    }


@router.get(
    "/{map_id}",
    response_model=MapOut,
    summary="One stored map",
    responses=problems(401, 403, 404, 429),
)
def get_map(
    map_id: str,
    session: SessionDep,
    _caller: ReadKey,
    grid: Annotated[
        Literal["rows", "bits"] | None,
        Query(description="Include the cells as text rows or bit-packed."),
    ] = None,
) -> dict[str, Any]:
    """A stored map's metadata, and its cells with ``?grid=rows`` or ``?grid=bits``."""
    record = get_stored_map(session, grid_id=map_id)
    if record is None:
        raise MapNotFoundError(map_id)
    return _out(record, grid)


def _delete(state: ServiceState, map_id: str, caller: Caller) -> None:
    with state.sessions.begin() as session:
        if get_stored_map(session, grid_id=map_id) is None:
            raise MapNotFoundError(map_id)
        owner = owner_of(session, grid_id=map_id)
        if owner is None:  # a grid the benchmarks stored, nobody's upload
            if not caller.is_admin:
                raise NotOwnerError("this map is a benchmark grid: only an admin key deletes it")
            if grid_in_use(session, grid_id=map_id):
                raise MapInUseError(
                    f"map {map_id!r} is a grid of benchmark instances whose results are "
                    "stored; delete those sweeps' data first"
                )
        elif owner != caller.owner and not caller.is_admin:
            raise NotOwnerError("only the key that stored this map, or an admin key, deletes it")
        remove_map(session, grid_id=map_id)


@router.delete(
    "/{map_id}",
    status_code=204,
    summary="Delete a stored map",
    responses=problems(401, 403, 404, 409, 429),
)
def delete_map(map_id: str, state: StateDep, caller: WriteKey) -> Response:
    """Delete the map (only its owner key or an admin key may); plans by its id then get
    404, on every instance within a second. A benchmark grid still used by stored
    results is refused with 409 ``map_in_use``."""
    _delete(state, map_id, caller)
    state.maps.evict(map_id)
    return Response(status_code=204)

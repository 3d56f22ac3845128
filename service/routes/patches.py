"""Map patches: ``POST /v1/maps/{id}/patches`` pastes rectangles of cells onto a
stored map. Ids are content hashes and stay immutable, so the patched map is stored
under its own new id; the reply names it and lists the cells that changed. The
patching itself is :func:`~gridpilot.plugins.patches.apply_patches`, the code path
``gridpilot scen`` replays version-2 scenarios with."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from gridpilot.plugins.errors import GridFormatError
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.patches import Patch, Patched, apply_patches, parse_patch_rows
from gridpilot.service.auth import WriteKey
from gridpilot.service.deps import StateDep
from gridpilot.service.dynamic_schemas import MapPatchIn, MapPatchOut
from gridpilot.service.keys import Caller
from gridpilot.service.planning import load_map
from gridpilot.service.routes.maps import store_map
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import MapOut
from gridpilot.service.state import ServiceState

__all__ = ["router"]

router = APIRouter(prefix="/v1/maps", tags=["maps"])


def _patches(body: MapPatchIn | list[MapPatchIn]) -> list[Patch]:
    items = body if isinstance(body, list) else [body]
    if not items:
        raise GridFormatError("send one patch {x, y, rows} or a non-empty list of them")
    out = []
    for i, item in enumerate(items):
        try:
            cells = parse_patch_rows(item.rows)
        except GridFormatError as exc:
            where = f"patch {i}: " if isinstance(body, list) else ""
            raise GridFormatError(f"{where}{exc}", line=exc.line, column=exc.column) from None
        out.append(Patch(item.x, item.y, cells))
    return out


def _patch_and_store(
    state: ServiceState, grid: Grid, patches: list[Patch], caller: Caller
) -> tuple[Patched, dict[str, Any], bool]:
    # Stored as an upload of the caller's (owner, quota), like POST /v1/maps.
    patched = apply_patches(grid, patches)
    out, created = store_map(state, patched.grid, None, caller)
    return patched, out, created


@router.post(
    "/{map_id}/patches",
    status_code=201,
    response_model=MapPatchOut,
    summary="Patch a stored map (yields a new map id)",
    responses={200: {"model": MapPatchOut, "description": "The patched map was stored before."},
               **problems(404, 413, 422)},
)  # fmt: skip
async def patch_map(
    map_id: str,
    body: Annotated[
        MapPatchIn | list[MapPatchIn],
        Body(description="One patch {x, y, rows} or a list, pasted in order."),
    ],
    state: StateDep,
    caller: WriteKey,
) -> JSONResponse:
    """Paste the patches in order, every patch cell replacing the map's; store the
    result under its content hash and return it with the cells that changed. The
    original map stays as it was (ids are content hashes)."""
    patches = _patches(body)
    grid, _ = await load_map(state, map_id)
    patched, out, created = await run_in_threadpool(_patch_and_store, state, grid, patches, caller)
    reply = {
        "map": MapOut.model_validate(out).model_dump(mode="json"),
        "parent": map_id,
        "changed": patched.to_json(),
        "changed_count": len(patched.cells),
    }
    return JSONResponse(
        reply, status_code=201 if created else 200, headers={"Location": f"/v1/maps/{out['id']}"}
    )

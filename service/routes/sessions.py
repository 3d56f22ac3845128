"""Replanning sessions, for clients that run their own loop (a robot): open one with
a plan request, then send cell changes and the agent's new position and get the new
path. Every planner works behind it, the way its declared session kind allows (see
:mod:`gridpilot.plugins.replanner`); ``reused_state`` says which way each replan went.

Replans run in a thread pool, off the event loop, one at a time per session, with
the request's time limit; sessions live in ``state.replanning`` (a
:class:`~gridpilot.service.sessions.SessionStore`).
"""

from __future__ import annotations

import math
from typing import Any

from fastapi import APIRouter, Response
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from gridpilot.plugins.contract import Budget, CellChange
from gridpilot.plugins.replanner import Replan, Replanner
from gridpilot.selector.planning import selection_json
from gridpilot.service import planning
from gridpilot.service.auth import PlanKey
from gridpilot.service.deps import StateDep
from gridpilot.service.dynamic_schemas import ReplanOut, ReplanRequest, SessionInfo, SessionOut
from gridpilot.service.planning import time_limit
from gridpilot.service.problems import SessionGridTooLargeError
from gridpilot.service.routes.responses import problems
from gridpilot.service.schemas import PlanRequest
from gridpilot.service.sessions import OpenSession

__all__ = ["router"]

router = APIRouter(prefix="/v1/sessions", tags=["sessions"])


def _plan_json(session: OpenSession, replan: Replan, changed: int) -> dict[str, Any]:
    r = replan.result
    cost = None if math.isnan(replan.path_cost) else replan.path_cost
    return {
        "id": session.id,
        "status": str(r.status),
        "planner": session.replanner.planner.name,
        "path": r.path.tolist(),
        "replan": session.replanner.replans - 1,
        "metrics": {
            "path_cost": cost,
            "path_length": len(r.path),
            "solving_time_ms": replan.solving_time_ms,
            "expansions": r.expansions,
            "generated": r.generated,
            "touched": r.touched,
            "peak_open": r.peak_open,
            "reused_state": replan.reused_state,
            "changed_cells": changed,
        },
    }


def _replan(
    session: OpenSession, changes: list[CellChange], start: tuple[int, int] | None, ms: float
) -> tuple[Replan, int]:
    with session.lock:
        before = session.replanner.problem.grid.blocked
        budget = Budget(time_limit_ms=ms, max_expansions=session.max_expansions)
        replan = session.replanner.replan(changes, start, budget)
        changed = int((replan.problem.grid.blocked != before).sum())
        return replan, changed


@router.post(
    "",
    status_code=201,
    response_model=SessionOut,
    summary="Open a replanning session and make its first plan",
    responses=problems(404, 413, 422, 500, 503),
)
async def open_session(body: PlanRequest, state: StateDep, _caller: PlanKey) -> JSONResponse:
    """Takes the ``/v1/plan`` body; answers 201 with the session ``id`` and the first
    plan. ``max_expansions`` holds for every replan of the session; memory is not
    measured (``measure_memory`` is ignored). Sessions close when deleted or idle past
    the server's TTL."""
    ms = time_limit(state, body.time_limit_ms)
    problem, _, ref = await planning.resolve_problem(state, body)
    if problem.grid.cells > state.settings.max_session_cells:
        raise SessionGridTooLargeError(problem.grid.cells, state.settings.max_session_cells)
    name, decision = planning.select(state, body, problem)
    planner = state.registry.get(name)
    params = planner.parse_params(body.params)
    session = OpenSession(Replanner(planner, problem, params), decision, ref, body.max_expansions)
    state.replanning.add(session)  # refuses (503) before any search when every slot is taken
    try:
        replan, _ = await run_in_threadpool(_replan, session, [], None, ms)
    except BaseException:
        state.replanning.remove(session.id)
        raise
    reply = _plan_json(session, replan, 0)
    reply["selection"] = selection_json(decision)
    reply["map"] = ref.model_dump() if ref is not None else None
    return JSONResponse(
        SessionOut.model_validate(reply).model_dump(mode="json"),
        status_code=201,
        headers={"Location": f"/v1/sessions/{session.id}"},
    )


@router.post(
    "/{session_id}/replan",
    response_model=ReplanOut,
    summary="Apply cell changes and a moved start, and replan",
    responses=problems(404, 410, 422, 500),
)
async def replan(
    session_id: str, body: ReplanRequest, state: StateDep, _caller: PlanKey
) -> dict[str, Any]:
    """The new path from the (moved) start after the changes, and this replan's
    metrics; ``reused_state`` is true when the planner repaired its search, false when
    it planned from scratch. Input errors (a change on the start or goal, a blocked
    start, a cell outside the grid) change nothing."""
    ms = time_limit(state, body.time_limit_ms)
    session = state.replanning.get(session_id)
    changes = [CellChange((c.x, c.y), c.blocked) for c in body.changes]
    start = (body.start.x, body.start.y) if body.start is not None else None
    result, changed = await run_in_threadpool(_replan, session, changes, start, ms)
    return _plan_json(session, result, changed)


@router.get(
    "/{session_id}",
    response_model=SessionInfo,
    summary="A replanning session's state",
    responses=problems(404, 410),
)
async def get_session(session_id: str, state: StateDep, _caller: PlanKey) -> dict[str, Any]:
    """Its planner, grid size, current start, goal and use so far."""
    session = state.replanning.get(session_id, touch=False)
    r = session.replanner
    p = r.problem
    return {
        "id": session.id,
        "planner": r.planner.name,
        "session": str(r.kind),
        "width": p.grid.width,
        "height": p.grid.height,
        "start": {"x": p.start[0], "y": p.start[1]},
        "goal": {"x": p.goal[0], "y": p.goal[1]},
        "blocked_cells": int(p.grid.blocked.sum()),
        "replans": r.replans,
        "created_at": session.created_at,
        "idle_s": state.replanning.idle_s(session),
        "ttl_s": state.settings.session_ttl_s,
    }


@router.delete(
    "/{session_id}", status_code=204, summary="Close a replanning session", responses=problems(404)
)
async def delete_session(session_id: str, state: StateDep, _caller: PlanKey) -> Response:
    """Close it and free its search state (a lost session too)."""
    state.replanning.remove(session_id)
    return Response(status_code=204)

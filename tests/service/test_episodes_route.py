"""GET /v1/benchmarks/episodes: the dynamic sweep's rows, filtered and paged."""

from __future__ import annotations

import asyncio
from pathlib import Path
from types import SimpleNamespace

import httpx
from fastapi import FastAPI

from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.benchmarks.db.episodes import insert_episode
from gridpilot.benchmarks.db.migrate import upgrade
from gridpilot.benchmarks.dynamic import cases, episode_row
from gridpilot.plugins.registry import default_registry
from gridpilot.service.routes import episodes


def test_episodes_route(tmp_path: Path) -> None:
    engine = make_engine(f"sqlite:///{tmp_path / 'e.sqlite3'}")
    upgrade(engine)
    factory = make_session_factory(engine)
    case = next(c for c in cases("dynamic-changes", movingai=None, reduced=True)
                if c.setting["size"] == 128)  # fmt: skip
    registry = default_registry()
    with factory() as session:
        for planner in ("dstar_lite", "astar"):
            insert_episode(session, values=episode_row("dynamic-changes", case, planner, registry))
        session.commit()
    app = FastAPI()
    app.include_router(episodes.router)
    app.state.gridpilot = SimpleNamespace(sessions=factory)

    async def get(params: dict[str, object]) -> httpx.Response:
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://test") as c:
            return await c.get("/v1/benchmarks/episodes", params=params)

    r = asyncio.run(get({"preset": "dynamic-changes"}))
    assert r.status_code == 200 and r.json()["total"] == 2
    r = asyncio.run(get({"planner": "astar", "limit": 1}))
    [row] = r.json()["items"]
    assert row["planner"] == "astar" and row["setting"]["k"] == 1
    assert asyncio.run(get({"limit": 0})).status_code == 422
    engine.dispose()

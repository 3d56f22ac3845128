"""Calibrations through the service: fit, list, show, activate; priority requests follow
the active calibration, and a new app on the same database keeps it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from service_helpers import InProcess, make_settings
from testkit.calibration_data import add_sweep

from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.benchmarks.db.migrate import upgrade
from gridpilot.service.app import create_app

PLAN = {
    "grid": {"rows": ["........", "..##....", "........", "........"]},
    "start": {"x": 0, "y": 0},
    "goal": {"x": 7, "y": 3},
    "priority": "solving_time",
}


@pytest.fixture
def sweeps(tmp_path: Path) -> tuple[Path, int, int]:
    """A database with one sweep where astar is fastest and one where dijkstra is."""
    engine = make_engine(f"sqlite:///{tmp_path / 'service.sqlite3'}")
    upgrade(engine)
    with make_session_factory(engine).begin() as session:
        astar = add_sweep(session, times={"astar": 1.0, "dijkstra": 2.0})
        dijkstra = add_sweep(
            session, times={"astar": 3.0, "dijkstra": 2.0}, versions={"dijkstra": "0.0-old"}
        )
    engine.dispose()
    return tmp_path, astar, dijkstra


def pick(client: InProcess) -> dict[str, Any]:
    reply = client.post("/v1/plan", json=PLAN)
    assert reply.status_code == 200, reply.text
    body: dict[str, Any] = reply.json()
    return body


def test_pick_follows_the_active_calibration_and_survives_restart(
    sweeps: tuple[Path, int, int],
) -> None:
    tmp, astar_sweep, dijkstra_sweep = sweeps
    client = InProcess(create_app(make_settings(tmp)))
    try:
        assert client.get("/v1/calibrations").json()["items"] == []
        assert pick(client)["selection"]["selector"] == "shipped-default"

        made = client.post(
            "/v1/calibrations", json={"sweeps": [astar_sweep], "activate": True, "evaluate": True}
        )
        assert made.status_code == 201, made.text
        first = made.json()
        assert first["active"] and first["sweeps"] == [astar_sweep]
        assert first["scores"]["cross_validation"] and first["model"]["method"] == "threshold"
        reply = pick(client)
        assert reply["planner"] == "astar"
        assert reply["selection"]["selector"] == f"calibration:{first['id']}"
        assert "astar" in reply["selection"]["rule"]

        second = client.post(
            "/v1/calibrations", json={"sweeps": [dijkstra_sweep], "method": "tree"}
        ).json()
        assert not second["active"] and pick(client)["planner"] == "astar"
        # The dijkstra rows came from version 0.0-old, which is not installed.
        assert second["stale"] and second["stale_planners"]["dijkstra"]["fitted"] == "0.0-old"

        activated = client.post(f"/v1/calibrations/{second['id']}/activate")
        assert activated.status_code == 200 and activated.json()["active"]
        reply = pick(client)
        assert reply["planner"] == "dijkstra"
        assert reply["selection"]["selector"] == f"calibration:{second['id']}"
        selected = client.post("/v1/select", json=PLAN).json()
        assert selected["planner"] == "dijkstra" and selected["selection"]["rule"]
        listed = client.get("/v1/calibrations").json()
        assert [c["active"] for c in listed["items"]] == [True, False]
        assert listed["total"] == 2
        page = client.get("/v1/calibrations", params={"offset": 1, "limit": 1}).json()
        assert [c["id"] for c in page["items"]] == [listed["items"][1]["id"]]
        assert client.get(f"/v1/calibrations/{first['id']}").json()["model"]["rules"]
    finally:
        client.close()

    restarted = InProcess(create_app(make_settings(tmp)))
    try:
        reply = pick(restarted)
        assert reply["planner"] == "dijkstra"
        assert reply["selection"]["selector"] == f"calibration:{second['id']}"
    finally:
        restarted.close()


def test_unknown_calibration_and_empty_sweeps(sweeps: tuple[Path, int, int]) -> None:
    tmp, _, _ = sweeps
    client = InProcess(create_app(make_settings(tmp)))
    try:
        missing = client.get("/v1/calibrations/77")
        assert missing.status_code == 404
        assert missing.headers["content-type"].startswith("application/problem+json")
        assert client.post("/v1/calibrations/77/activate").status_code == 404
        empty = client.post("/v1/calibrations", json={"sweeps": [99]})
        assert empty.status_code == 422 and "no benchmark results" in empty.text
    finally:
        client.close()

"""Sweeps over HTTP: a background job finishes, and one interrupted by a server
restart resumes to the rows an uninterrupted run writes."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pytest
from service_helpers import InProcess, make_settings
from sqlalchemy import select

from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.benchmarks.db.results import ResultRecord
from gridpilot.service.app import create_app

pytestmark = pytest.mark.slow

#: A preset file's content: 2 settings x 3 instances x 2 planners, quick per run.
SPEC: dict[str, Any] = {
    "name": "http-sweep",
    "varied": "size",
    "instances_per_setting": 3,
    "repeats": 2,
    "planners": ["astar", "dijkstra"],
    "references": [],
    "settings": [
        {"label": f"N={n}", "value": n, "generator": "random", "size": n, "density": 0.2,
         "distance": n / 2}
        for n in (24, 32)
    ],
}  # fmt: skip


#: The same with more and longer runs, so a restart catches it midway.
LONG_SPEC = {**SPEC, "instances_per_setting": 6, "repeats": 300}
LONG_RUNS = 24


def _wait(served: InProcess, sweep_id: int, until: Any, timeout: float = 300.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        body: dict[str, Any] = served.get(f"/v1/benchmarks/sweeps/{sweep_id}").json()
        if until(body):
            return body
        time.sleep(0.2)
    raise AssertionError(f"sweep {sweep_id} did not get there in {timeout} s: {body}")


def _rows(url: str, sweep_id: int) -> list[tuple[Any, ...]]:
    engine = make_engine(url)
    try:
        with make_session_factory(engine)() as s:
            stmt = select(
                ResultRecord.instance_id, ResultRecord.planner, ResultRecord.status,
                ResultRecord.path_cost,
            ).where(ResultRecord.sweep_id == sweep_id)  # fmt: skip
            return sorted(tuple(r) for r in s.execute(stmt))
    finally:
        engine.dispose()


def test_a_sweep_started_over_http_finishes(tmp_path: Path) -> None:
    settings = make_settings(tmp_path)
    served = InProcess(create_app(settings))
    try:
        r = served.post("/v1/benchmarks/sweeps", json={"preset_spec": SPEC})
        assert r.status_code == 202, r.text
        started = r.json()
        assert started["planned"] == 12 and started["job_running"] is True
        busy = served.post("/v1/benchmarks/sweeps", json={"preset": "smoke"})
        assert busy.status_code == 503  # one job at a time
        done = _wait(served, started["id"], lambda b: b["status"] == "finished")
        assert done["done"] == 12 and done["eta_s"] is None
        bad = served.post("/v1/benchmarks/sweeps", json={"preset": "smoke", "colour": 1})
        assert bad.status_code == 422
    finally:
        served.close()
    assert len(_rows(settings.database_url, started["id"])) == 12


def test_a_sweep_interrupted_by_a_restart_resumes_to_the_same_rows(tmp_path: Path) -> None:
    settings = make_settings(tmp_path)
    served = InProcess(create_app(settings))
    try:
        sweep_id = served.post("/v1/benchmarks/sweeps", json={"preset_spec": LONG_SPEC}).json()[
            "id"
        ]
        partial = _wait(served, sweep_id, lambda b: b["done"] >= 1)
    finally:
        served.close()  # the restart: the job is stopped mid-sweep
    if partial["done"] == LONG_RUNS:
        pytest.skip("the sweep finished before the restart; nothing to resume")
    served = InProcess(create_app(settings))
    try:
        done = _wait(served, sweep_id, lambda b: b["status"] == "finished")
        assert done["done"] == LONG_RUNS
    finally:
        served.close()
    resumed = _rows(settings.database_url, sweep_id)
    # The same sweep run uninterrupted in a fresh database writes the same rows.
    fresh = make_settings(tmp_path / "fresh")
    (tmp_path / "fresh").mkdir()
    served = InProcess(create_app(fresh))
    try:
        other = served.post("/v1/benchmarks/sweeps", json={"preset_spec": LONG_SPEC}).json()["id"]
        _wait(served, other, lambda b: b["status"] == "finished")
    finally:
        served.close()
    assert [r[:3] for r in resumed] == [r[:3] for r in _rows(fresh.database_url, other)]
    assert len(resumed) == LONG_RUNS and len({r[:2] for r in resumed}) == LONG_RUNS

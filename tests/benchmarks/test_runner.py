"""The sweep runner end to end: rows written, grouped queries, resume after SIGKILL,
Dask against local, and every failure recorded as a row."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from sqlalchemy import func, select
from testkit.sweeps import sweep_into

from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.benchmarks.db.results import ResultRecord, SweepRecord
from gridpilot.benchmarks.executors import LocalExecutor, Task, run_task
from gridpilot.benchmarks.generators import personalised_instance
from gridpilot.plugins.grid import Grid
from gridpilot.service.cli import main

SMOKE_ROWS = 4 * 2  # two settings x two instances, astar and dijkstra

pytest_plugins = ["db_fixtures"]


def _rows(url: str, sweep_id: int) -> list[tuple[Any, ...]]:
    engine = make_engine(url)
    try:
        with make_session_factory(engine)() as s:
            stmt = select(
                ResultRecord.instance_id,
                ResultRecord.planner,
                ResultRecord.params_hash,
                ResultRecord.status,
                ResultRecord.path_cost,
                ResultRecord.expansions,
                ResultRecord.repeats,
            ).where(ResultRecord.sweep_id == sweep_id)
            return sorted(tuple(r) for r in s.execute(stmt))
    finally:
        engine.dispose()


def _sweep(url: str, sweep_id: int) -> SweepRecord:
    engine = make_engine(url)
    try:
        with make_session_factory(engine)() as s:
            rec = s.get(SweepRecord, sweep_id)
            assert rec is not None
            return rec
    finally:
        engine.dispose()


def test_smoke_writes_expected_rows_and_groups(
    database_url: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["bench", "run", "--preset", "smoke", "--db", database_url, "--workers", "2"]) == 0
    out = capsys.readouterr().out
    assert f"{SMOKE_ROWS} runs planned, 0 already done, {SMOKE_ROWS} written" in out
    rows = _rows(database_url, 1)
    assert len(rows) == SMOKE_ROWS
    assert {r[3] for r in rows} == {"found"}
    sweep = _sweep(database_url, 1)
    assert sweep.status == "finished" and sweep.planned == SMOKE_ROWS
    prov = sweep.provenance
    for key in (
        "gridpilot_version",
        "python",
        "numpy",
        "numba",
        "cpu_model",
        "cpu_count",
        "started_at",
        "finished_at",
        "preset",
        "planners",
    ):
        assert key in prov, key
    assert prov["planners"]["astar"]["version"]

    args = [
        "bench",
        "results",
        "--db",
        database_url,
        "--group-by",
        "planner,size",
        "--format",
        "json",
    ]
    assert main(args) == 0
    groups = json.loads(capsys.readouterr().out)
    assert [(g["planner"], g["width"], g["n"]) for g in groups] == [
        ("astar", 16, 2),
        ("astar", 24, 2),
        ("dijkstra", 16, 2),
        ("dijkstra", 24, 2),
    ]
    assert all(g["metric"] == "solving_time_ms" and g["mean"] > 0 for g in groups)

    args = [
        "bench",
        "results",
        "--db",
        database_url,
        "--group-by",
        "planner",
        "--metric",
        "path_cost",
        "--where",
        "size>=20",
        "--format",
        "json",
    ]
    assert main(args) == 0
    groups = json.loads(capsys.readouterr().out)
    assert [g["n"] for g in groups] == [2, 2]
    # Both planners are optimal: the same mean path cost on the same instances.
    assert groups[0]["mean"] == pytest.approx(groups[1]["mean"])

    assert (
        main(
            [
                "bench",
                "results",
                "--db",
                database_url,
                "--where",
                "planner=astar",
                "--format",
                "csv",
            ]
        )
        == 0
    )
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("sweep_id,") and len(lines) == 1 + 4

    assert main(["bench", "sweeps", "--db", database_url, "--format", "json"]) == 0
    sweeps = json.loads(capsys.readouterr().out)
    assert [(s["id"], s["done"], s["planned"], s["status"]) for s in sweeps] == [
        (1, 8, 8, "finished")
    ]


def test_resume_skips_what_is_done(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'r.sqlite3'}"
    first = sweep_into(url, LocalExecutor(1), preset="smoke", planners=["astar"])
    assert (first.planned, first.written) == (4, 4)
    again = sweep_into(url, LocalExecutor(1), resume=first.sweep_id)
    assert (again.sweep_id, again.already_done, again.written) == (first.sweep_id, 4, 0)
    assert len(_rows(url, first.sweep_id)) == 4


def _gridpilot(*args: str) -> list[str]:
    exe = Path(sys.executable).with_name("gridpilot")
    return (
        [str(exe), *args]
        if exe.exists()
        else [sys.executable, "-m", "gridpilot.service.cli", *args]
    )


def _count(url: str) -> int:
    engine = make_engine(url)
    try:
        with make_session_factory(engine)() as s:
            return int(s.scalar(select(func.count()).select_from(ResultRecord)) or 0)
    except Exception:  # the schema may not exist yet
        return 0
    finally:
        engine.dispose()


@pytest.mark.slow
def test_sigkill_then_resume_matches_uninterrupted_run(tmp_path: Path) -> None:
    # Enough repeats that each run takes a noticeable time, so the kill lands mid-sweep.
    cmd = [
        "bench",
        "run",
        "--preset",
        "paper-walls",
        "--planners",
        "dijkstra,astar",
        "--repeats",
        "400",
        "--workers",
        "1",
    ]
    killed = f"sqlite:///{tmp_path / 'killed.sqlite3'}"
    total = 6 * 2
    proc = subprocess.Popen(
        _gridpilot(*cmd, "--db", killed),
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 120
        while _count(killed) < 1:
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline, "no rows appeared"
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the runner and its worker process
        proc.wait()
    at_kill = _count(killed)
    assert 1 <= at_kill < total
    assert _sweep(killed, 1).status == "running"  # it never got to say it finished

    # Re-running the same command resumes the unfinished sweep.
    subprocess.run(_gridpilot(*cmd, "--db", killed), check=True, capture_output=True)
    clean = f"sqlite:///{tmp_path / 'clean.sqlite3'}"
    subprocess.run(_gridpilot(*cmd, "--db", clean), check=True, capture_output=True)

    resumed, uninterrupted = _rows(killed, 1), _rows(clean, 1)
    assert len(resumed) == len(uninterrupted) == total
    assert len({r[:3] for r in resumed}) == total  # no duplicate keys
    # Identical keys and identical outcomes (timings aside).
    assert resumed == uninterrupted
    assert _sweep(killed, 1).status == "finished"
    engine = make_engine(killed)
    try:
        with make_session_factory(engine)() as s:
            assert s.scalar(select(func.count()).select_from(SweepRecord)) == 1
    finally:
        engine.dispose()


@pytest.mark.slow
def test_dask_local_cluster_gives_the_local_rows(tmp_path: Path) -> None:
    local = f"sqlite:///{tmp_path / 'local.sqlite3'}"
    dask = f"sqlite:///{tmp_path / 'dask.sqlite3'}"
    assert main(["bench", "run", "--preset", "smoke", "--db", local, "--workers", "2"]) == 0
    assert (
        main(
            [
                "bench",
                "run",
                "--preset",
                "smoke",
                "--db",
                dask,
                "--executor",
                "dask",
                "--workers",
                "2",
            ]
        )
        == 0
    )
    a, b = _rows(local, 1), _rows(dask, 1)
    assert len(a) == SMOKE_ROWS and a == b
    assert _sweep(dask, 1).provenance["executor"]["executor"] == "dask"


def _task(
    planner: str, grid: Grid, start: tuple[int, int], goal: tuple[int, int], **kw: Any
) -> Task:
    fields: dict[str, Any] = {
        "instance_id": "x",
        "setting": "s",
        "planner": planner,
        "params": {},
        "params_hash": "h",
        "width": grid.width,
        "height": grid.height,
        "bits": grid.to_bits(),
        "start": start,
        "goal": goal,
        "movement": "8-connected",
        "heuristic": "euclidean",
        "repeats": 2,
        "time_limit_ms": None,
        "optimal_cost": None,
    }
    fields.update(kw)
    return Task(**fields)


def test_outcomes_cover_no_path_and_errors() -> None:
    walled = np.zeros((5, 5), dtype=bool)
    walled[2, :] = True
    grid = Grid(walled)
    out = run_task(_task("astar", grid, (0, 0), (4, 4)))
    assert out["status"] == "no_path" and out["path_cost"] is None and out["error"] is None
    out = run_task(_task("no-such-planner", grid, (0, 0), (4, 4)))
    assert out["status"] == "error" and "no-such-planner" in out["error"]
    out = run_task(_task("astar", grid, (0, 0), (2, 2)))  # goal on a wall
    assert out["status"] == "error" and "BlockedEndpointError" in out["error"]
    out = run_task(_task("astar", grid, (0, 0), (1, 0), params={"bogus": 1}))
    assert out["status"] == "error" and "BadParametersError" in out["error"]


def test_local_executor_kills_overrunning_runs_and_records_them() -> None:
    inst = personalised_instance(6, 16, with_optimal=False)
    slow = _task("dijkstra", inst.grid, inst.start, inst.goal, repeats=200_000, hard_timeout=1.0)
    fast = _task("astar", inst.grid, inst.start, inst.goal, instance_id="y")
    seen: list[tuple[str, str]] = []
    LocalExecutor(1).run([slow, fast], lambda t, o: seen.append((t.instance_id, o["status"])))
    # The overrun becomes a timeout row and a fresh worker carries on with the next task.
    assert seen == [("x", "timeout"), ("y", "found")]


def test_params_reach_the_field_declared_for_their_role() -> None:
    from gridpilot.benchmarks.runner import resolve_params
    from gridpilot.plugins.registry import default_registry

    registry = default_registry()
    params, notes = resolve_params(registry, "arastar", {"initial_epsilon": 3.0})
    assert params["initial_epsilon"] == 3.0 and not notes
    params, notes = resolve_params(registry, "lrtastar", {"lookahead": 40})
    assert params["lookahead"] == 40 and not notes
    _, notes = resolve_params(registry, "astar", {"lookahead": 40})
    assert notes and "no parameter for lookahead=40" in notes[0]


def test_movingai_preset_on_an_empty_folder_fails_and_records_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    empty = tmp_path / "maps"
    empty.mkdir()
    monkeypatch.setenv("GRIDPILOT_MOVINGAI_DIR", str(empty))
    url = f"sqlite:///{tmp_path / 'e.sqlite3'}"
    assert main(["bench", "run", "--preset", "movingai", "--db", url, "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert str(empty) in err and "no sweep was recorded" in err
    engine = make_engine(url)
    try:
        with make_session_factory(engine)() as s:
            assert s.scalar(select(func.count()).select_from(SweepRecord)) == 0
    finally:
        engine.dispose()

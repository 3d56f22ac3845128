"""The audit's reproductions (issue 14), each failing before its fix: a plain-text 500
on deleting a benchmark grid, an ARA* schedule that never ends, stale caches across
instances, a dead idle worker, unbounded free text, contract slips, and a
BrokenPipeError traceback from the CLI."""

from __future__ import annotations

import asyncio
import logging
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from service_helpers import InProcess, assert_problem, make_settings
from sqlalchemy import text
from testkit.calibration_data import add_sweep, instances

from gridpilot.benchmarks.db import make_engine, make_session_factory
from gridpilot.benchmarks.db.migrate import upgrade
from gridpilot.benchmarks.db.results import put_instance
from gridpilot.plugins.builtin.arastar import MAX_PASSES, ARAStarPlanner
from gridpilot.plugins.errors import BudgetExceededError
from gridpilot.plugins.grid import Grid
from gridpilot.service.app import create_app
from gridpilot.service.pool import WorkerPool
from gridpilot.service.replies import encode_reply, trim_solutions

ROWS = ["....#", ".##.#", "....."]
PLAN = {"grid": {"rows": ROWS}, "start": {"x": 0, "y": 0}, "goal": {"x": 4, "y": 2}}


def within(seconds: float, check: Callable[[], bool], every: float = 0.05) -> float:
    """When (seconds from now) the first passing ``check()`` began; fails past ``seconds``.
    Timing when the check was sent measures staleness, not one slow reply."""
    origin = time.monotonic()
    while True:
        sent = time.monotonic() - origin
        if check():
            return sent
        assert sent < seconds, f"not within {seconds} s"
        time.sleep(every)


@pytest.fixture
def benchmark_db(tmp_path: Path) -> Path:
    """A database holding a finished sweep (its grids are referenced by instances)."""
    engine = make_engine(f"sqlite:///{tmp_path / 'service.sqlite3'}")
    upgrade(engine)
    with make_session_factory(engine).begin() as session:
        add_sweep(session, times={"astar": 1.0, "dijkstra": 2.0})
    engine.dispose()
    return tmp_path


@pytest.fixture
def client(benchmark_db: Path) -> Iterator[InProcess]:
    wrapper = InProcess(create_app(make_settings(benchmark_db, warm=False)))
    yield wrapper
    wrapper.close()


# -- 1. plain-text 500s --------------------------------------------------------------


def test_deleting_a_benchmark_grid_is_409_and_an_equal_upload_stays_deletable(
    client: InProcess, benchmark_db: Path
) -> None:
    grid = instances(1)[0].grid
    refused = client.delete(f"/v1/maps/{grid.content_hash}")
    assert "benchmark" in assert_problem(refused, 409, "map_in_use")["detail"]
    # The user's upload of the very same cells is theirs to delete; the benchmark keeps
    # its grid (and its rows).
    upload = client.post("/v1/maps", json={"rows": grid.to_rows()})
    assert upload.status_code == 200 and upload.json()["id"] == grid.content_hash
    assert client.delete(f"/v1/maps/{grid.content_hash}").status_code == 204
    assert client.get(f"/v1/maps/{grid.content_hash}").json()["source"] == "generator"


def test_an_upload_later_used_by_a_benchmark_is_deleted_for_its_user(
    client: InProcess, benchmark_db: Path
) -> None:
    instance = instances(12)[-1]  # not among the sweep's 8 instances
    stored = client.post("/v1/maps", json={"rows": instance.grid.to_rows()})
    assert stored.status_code == 201
    engine = make_engine(f"sqlite:///{benchmark_db / 'service.sqlite3'}")
    with make_session_factory(engine).begin() as session:
        put_instance(session, instance=instance)
    assert client.delete(f"/v1/maps/{stored.json()['id']}").status_code == 204
    assert_problem(client.get(f"/v1/maps/{stored.json()['id']}"), 404, "map_not_found")
    with engine.connect() as conn:  # the benchmark's instance and grid are intact
        assert conn.execute(text("SELECT count(*) FROM instances")).scalar() == 9
    engine.dispose()


def test_unexpected_exceptions_are_problems_with_a_logged_request_id(
    client: InProcess, caplog: pytest.LogCaptureFixture
) -> None:
    def boom() -> None:
        raise RuntimeError("secret internals")

    client.app.add_api_route("/v1/boom-for-test", boom)
    with caplog.at_level(logging.ERROR, logger="gridpilot.service"):
        reply = client.get("/v1/boom-for-test", headers={"X-Request-ID": "audit-42"})
    body = assert_problem(reply, 500, "internal_error")
    assert body["request_id"] == "audit-42" == reply.headers["x-request-id"]
    assert "secret internals" not in reply.text and "audit-42" in body["detail"]
    logged = [r for r in caplog.records if "audit-42" in r.getMessage()]
    assert logged and logged[0].exc_info is not None
    fresh = client.get("/healthz").headers["x-request-id"]
    assert len(fresh) == 32 and fresh != "audit-42"


# -- 2. ARA* that never finishes -------------------------------------------------------


def test_arastar_schedules_that_cannot_progress_are_refused(client: InProcess) -> None:
    stuck = {**PLAN, "planner": "arastar", "time_limit_ms": 20_000,
             "params": {"initial_epsilon": 1000, "epsilon_decrement": 1e-300}}  # fmt: skip
    started = time.monotonic()
    body = assert_problem(client.post("/v1/plan", json=stuck), 422, "bad_params")
    assert time.monotonic() - started < 5 and "epsilon_decrement" in body["detail"]
    slow = {"initial_epsilon": 1000, "epsilon_decrement": 0.5, "final_epsilon": 1.0}
    assert_problem(
        client.post("/v1/plan", json={**PLAN, "planner": "arastar", "params": slow}),
        422,
        "bad_params",
    )
    ARAStarPlanner.Params(
        initial_epsilon=1.0 + (MAX_PASSES - 1) * 0.5, epsilon_decrement=0.5, final_epsilon=1.0
    )


def test_replies_keep_the_last_solutions_and_stay_within_bounds(tmp_path: Path) -> None:
    reply: dict[str, Any] = {
        "path": [],
        "metrics": {
            "solutions": [{"epsilon": float(i)} for i in range(250)],
            "extras": {},
            "solving_time_ms": 1950.0,
        },
    }
    trim_solutions(reply, 100)
    assert [s["epsilon"] for s in reply["metrics"]["solutions"]] == list(range(150, 250))
    assert reply["metrics"]["extras"]["solutions_omitted"] == 150
    settings = make_settings(tmp_path, kill_grace_ms=100)
    asyncio.run(encode_reply(reply, settings=settings, limit_ms=1900))  # within 1900 + 100
    with pytest.raises(BudgetExceededError, match="over the time limit"):
        asyncio.run(encode_reply(reply, settings=settings, limit_ms=1800))


def test_reply_size_is_capped(tmp_path: Path) -> None:
    client = InProcess(create_app(make_settings(tmp_path, max_reply_bytes=2048, warm=False)))
    try:
        corridor = {"grid": {"rows": ["." * 400]}, "start": {"x": 0, "y": 0},
                    "goal": {"x": 399, "y": 0}, "planner": "astar"}  # fmt: skip
        body = {**corridor, "measure_memory": False}
        assert_problem(client.post("/v1/plan", json=body), 422, "reply_too_large")
        assert client.post("/v1/plan", json={**PLAN, "planner": "astar"}).status_code == 200
    finally:
        client.close()


# -- 3. stale caches across instances ---------------------------------------------------


def test_a_map_deleted_on_one_instance_is_refused_on_another_within_1s(
    client: InProcess, benchmark_db: Path
) -> None:
    other = InProcess(create_app(make_settings(benchmark_db, warm=False)))
    try:
        grid = Grid.from_bits(5, 3, "C0A=")
        map_id = client.post("/v1/maps", json={"rows": grid.to_rows()}).json()["id"]
        by_id = {"map_id": map_id, **{k: v for k, v in PLAN.items() if k != "grid"},
                 "planner": "astar", "measure_memory": False}  # fmt: skip
        for _ in range(3):  # cached on the other instance
            assert other.post("/v1/plan", json=by_id).status_code == 200
        assert client.delete(f"/v1/maps/{map_id}").status_code == 204
        took = within(1.0, lambda: other.post("/v1/plan", json=by_id).status_code == 404)
        assert took < 1.0
    finally:
        other.close()


def test_a_calibration_activated_on_one_instance_is_used_by_another_within_1s(
    tmp_path: Path,
) -> None:
    engine = make_engine(f"sqlite:///{tmp_path / 'service.sqlite3'}")
    upgrade(engine)
    with make_session_factory(engine).begin() as session:
        sweep = add_sweep(session, times={"astar": 3.0, "dijkstra": 2.0})
    engine.dispose()
    one = InProcess(create_app(make_settings(tmp_path, warm=False)))
    two = InProcess(create_app(make_settings(tmp_path, warm=False)))
    select = {**PLAN, "priority": "solving_time"}
    try:
        before = two.post("/v1/select", json=select).json()["selection"]["selector"]
        assert before == "shipped-default"  # no calibration active: the shipped one
        made = one.post("/v1/calibrations", json={"sweeps": [sweep], "activate": True})
        assert made.status_code == 201, made.text
        name = f"calibration:{made.json()['id']}"
        within(
            1.0,
            lambda: two.post("/v1/select", json=select).json()["selection"]["selector"] == name,
        )
    finally:
        one.close()
        two.close()


# -- 4. a dead idle worker ---------------------------------------------------------------


def test_a_dead_idle_worker_is_retired_within_1s_and_requests_still_succeed(
    tmp_path: Path,
) -> None:
    client = InProcess(create_app(make_settings(tmp_path, workers=2, warm=False)))
    try:
        pool = client.app.state.gridpilot.pool
        assert pool.spares == 1 and pool.spares_ready == 1  # the default: one warm spare
        victim, spare = pool.pids[0], pool.spare_pids[0]
        os.kill(victim, signal.SIGKILL)
        # The supervisor retires the dead worker and the spare takes its place.
        within(1.0, lambda: victim not in pool.pids and pool.alive == 2)
        assert spare in pool.pids and pool.restarts == 1
        workers = client.get("/readyz").json()["checks"]["workers"]
        assert workers.startswith("2 of 2 alive;"), workers
        for _ in range(4):  # none of them meets the dead worker
            reply = client.post("/v1/plan", json={**PLAN, "planner": "astar"})
            assert reply.status_code == 200, reply.text
        # A new spare is started in the background.
        within(120.0, lambda: pool.spares_ready == 1, every=0.2)
        assert spare not in pool.spare_pids
        ready = client.get("/readyz").json()["checks"]["workers"]
        assert ready == "2 of 2 alive; 1 of 1 spare ready", ready
        assert "gridpilot_workers_spare 1.0" in client.get("/metrics").text
    finally:
        client.close()


def test_no_spare_is_spawned_until_the_pool_is_told_it_is_quiet() -> None:
    # The service's quiet() waits for the kernel warm-up: no process is spawned while
    # its threads compile (see service/pool.py).
    quiet = threading.Event()
    pool = WorkerPool(1, spares=1, warm=False, quiet=quiet.wait)
    try:
        pool.start()
        time.sleep(0.5)
        assert pool.spare_pids == []  # the first spare, too, waits for quiet
        quiet.set()
        within(120.0, lambda: pool.spares_ready == 1, every=0.2)
        quiet.clear()
        victim, spare = pool.pids[0], pool.spare_pids[0]
        os.kill(victim, signal.SIGKILL)
        # What the supervisor does a few times a second: the spare is swapped in at once.
        within(1.0, lambda: pool.replace_dead() == 1 or pool.pids == [spare])
        assert pool.pids == [spare] and pool.alive == 1
        time.sleep(0.5)
        assert pool.spare_pids == []  # the new spare waits for quiet
        quiet.set()
        within(120.0, lambda: pool.spares_ready == 1, every=0.2)
    finally:
        pool.close()


def test_worker_lost_detail_reads_plainly(tmp_path: Path) -> None:
    settings = make_settings(
        tmp_path, workers=1, warm=False, extra_planners=("stalling_planner:StallingPlanner",)
    )
    client = InProcess(create_app(settings))
    try:
        pool = client.app.state.gridpilot.pool
        stall = {**PLAN, "planner": "stalling", "params": {"stall_s": 5}, "measure_memory": False}
        future = client.request_later("POST", "/v1/plan", json=stall)
        time.sleep(1.0)
        os.kill(pool.pids[0], signal.SIGKILL)
        body = assert_problem(future.result(60), 503, "worker_lost")
        assert "()" not in body["detail"] and "died before it replied" in body["detail"]
    finally:
        client.close()


# -- 5. unbounded storage ------------------------------------------------------------------


def test_free_text_is_capped(client: InProcess) -> None:
    note = client.post("/v1/calibrations", json={"note": "x" * 5000})
    assert_problem(note, 422, "validation_error")
    planner = client.post("/v1/plan", json={**PLAN, "planner": "p" * 65})
    assert_problem(planner, 422, "validation_error")
    long_name = "n" * 1000 + ".map"
    upload = client.post("/v1/maps", files={"file": (long_name, "\n".join(ROWS))})
    assert upload.status_code in (200, 201) and len(upload.json()["name"]) == 255
    # The 'name' part is a declared field (maxLength 255): a longer one is refused, not cut.
    named = client.post("/v1/maps", files={"file": ("m.map", "\n".join(ROWS))},
                        data={"name": "x" * 256})  # fmt: skip
    body = assert_problem(named, 422, "validation_error")
    assert "256 characters; at most 255" in str(body)
    fits = client.post("/v1/maps", files={"file": ("m.map", "\n".join(ROWS))},
                       data={"name": "x" * 255})  # fmt: skip
    assert fits.status_code in (200, 201)  # the same cells: the map stored above


def test_integer_query_and_path_values_are_written_as_digits(client: InProcess) -> None:
    # pydantic's lax int read "0.0" as 0 (schemathesis found it at random).
    for url in ("/v1/benchmarks/results?sweep=0.0", "/v1/maps?limit=5.0",
                "/v1/calibrations/1.0", "/v1/benchmarks/sweeps/1e0"):  # fmt: skip
        body = assert_problem(client.get(url), 422, "validation_error")
        assert "whole number" in str(body), url
    assert client.get("/v1/maps?limit=5").status_code == 200


# -- 6. contract polish ----------------------------------------------------------------------


def test_405_lists_every_method_and_head_healthz(client: InProcess) -> None:
    put = client.request("PUT", "/v1/maps")
    assert_problem(put, 405, "method_not_allowed")
    assert put.headers["allow"] == "GET, POST"
    assert client.request("PATCH", "/v1/maps/abc").headers["allow"] == "DELETE, GET"
    head = client.request("HEAD", "/healthz")
    assert head.status_code == 200 and head.content == b""


def test_openapi_examples_one_of_rules_and_problem_422s(client: InProcess) -> None:
    document = client.get("/openapi.json").json()
    schemas = document["components"]["schemas"]
    example = schemas["BitsGrid"]["properties"]["bits"]["examples"][0]
    assert Grid.from_bits(5, 3, example).to_rows() == ROWS
    rules = schemas["PlanRequest"]["allOf"]
    assert [sorted(b["required"][0] for b in r["oneOf"]) for r in rules] == [
        ["grid", "map_id"],
        ["planner", "priority"],
    ]
    for path, operations in document["paths"].items():
        for method, operation in operations.items():
            for status, response in operation["responses"].items():
                if status[0] in "45":
                    assert list(response["content"]) == ["application/problem+json"], (
                        method,
                        path,
                        status,
                    )
    assert "400" in document["paths"]["/v1/maps"]["post"]["responses"]


def test_created_at_has_one_format_and_coordinates_are_strict(
    client: InProcess, benchmark_db: Path
) -> None:
    stored = client.post("/v1/maps", json={"rows": ROWS}).json()
    made = client.post("/v1/calibrations", json={})
    assert made.status_code == 201, made.text
    listed = client.get("/v1/calibrations").json()["items"][0]
    for stamp in (stored["created_at"], made.json()["created_at"], listed["created_at"]):
        assert stamp.endswith("Z") and "+" not in stamp, stamp
    text_x = {**PLAN, "planner": "astar", "start": {"x": "0", "y": 0}}
    assert_problem(client.post("/v1/plan", json=text_x), 422, "validation_error")


def test_metrics_method_label_is_bounded(client: InProcess) -> None:
    for method in ("FOO", "BAR", "PROPFIND"):
        client.request(method, "/v1/maps")
    text = client.get("/metrics").text
    assert 'method="other"' in text
    assert 'method="FOO"' not in text and 'method="PROPFIND"' not in text


# -- 7. the CLI into a closed pipe -------------------------------------------------------------


def test_cli_into_a_closed_pipe_prints_no_traceback() -> None:
    script = (
        "import os, sys\n"
        "r, w = os.pipe(); os.close(r); os.dup2(w, 1)\n"
        "from gridpilot.service.cli import main\n"
        "sys.exit(main(['planners', '--json']))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert "Traceback" not in done.stderr and "BrokenPipeError" not in done.stderr, done.stderr
    assert done.returncode == 141


def test_every_service_error_class_has_a_row() -> None:
    from gridpilot.service import problems

    classes = [
        obj
        for name in problems.__all__
        if isinstance(obj := getattr(problems, name), type) and issubclass(obj, Exception)
    ]
    assert len(classes) > 10
    assert [c.__name__ for c in classes if c not in problems.PROBLEMS] == []

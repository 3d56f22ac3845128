"""Graceful shutdown of a real ``gridpilot serve``: on SIGTERM a running plan and a
running upload finish, new connections are refused, the process exits cleanly."""

from __future__ import annotations

import json
import os
import signal
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import numpy as np
import pytest

from gridpilot.plugins.grid import Grid

# Named fixture module, not a conftest.py (see service_fixtures).
pytest_plugins = ["service_fixtures"]

HERE = Path(__file__).resolve().parent


@pytest.mark.slow
def test_sigterm_lets_running_requests_finish(tmp_path: Path) -> None:
    from service_fixtures import start_server  # after pytest_plugins registered it

    env = {
        "GRIDPILOT_EXTRA_PLANNERS": json.dumps(["stalling_planner:StallingPlanner"]),
        "GRIDPILOT_SHUTDOWN_GRACE_S": "20",
        "GRIDPILOT_WARM": "false",
        "PYTHONPATH": os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]),
    }
    process, url = start_server(tmp_path, workers=1, env=env)
    stall = {"grid": {"rows": ["...."]}, "start": {"x": 0, "y": 0}, "goal": {"x": 3, "y": 0},
             "planner": "stalling", "params": {"stall_s": 3}, "measure_memory": False}  # fmt: skip
    rows = Grid(np.random.default_rng(3).random((300, 300)) < 0.2).to_rows()
    try:
        with ThreadPoolExecutor(2) as threads:
            plan = threads.submit(httpx.post, url + "/v1/plan", json=stall, timeout=60)
            upload = threads.submit(httpx.post, url + "/v1/maps", json={"rows": rows}, timeout=60)
            time.sleep(1.0)
            process.send_signal(signal.SIGTERM)
            time.sleep(0.5)
            with pytest.raises(httpx.TransportError):
                httpx.get(url + "/healthz", timeout=5)
            assert plan.result().status_code == 200, plan.result().text
            assert upload.result().status_code == 201, upload.result().text
        # uvicorn re-raises the signal once it has shut down cleanly.
        assert process.wait(timeout=30) in (0, -signal.SIGTERM)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    # The upload was committed whole: a new server on the same database lists it.
    process, url = start_server(tmp_path, workers=1, env=env)
    try:
        listed = httpx.get(url + "/v1/maps", timeout=30).json()
        assert [m["width"] for m in listed["items"]] == [300]
    finally:
        process.terminate()
        process.wait(timeout=30)

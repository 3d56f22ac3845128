"""Service fixtures: the app in process (lifespan run on a loop thread, httpx over
ASGI) and a real ``gridpilot serve`` process on a free loopback port.

A named module loaded with ``pytest_plugins`` rather than a ``conftest.py``: a second
module called ``conftest`` would shadow the root one that other tests import from."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from service_helpers import MAX_BODY_BYTES, MAX_CELLS, InProcess, make_settings

from gridpilot.service.app import create_app


@pytest.fixture(scope="session")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[InProcess]:
    """The app in process, one worker, a fresh SQLite file."""
    app = create_app(make_settings(tmp_path_factory.mktemp("inproc")))
    wrapper = InProcess(app)
    yield wrapper
    wrapper.close()


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_server(
    workdir: Path, *, workers: int = 1, env: dict[str, str] | None = None
) -> tuple[subprocess.Popen[bytes], str]:
    """``gridpilot serve`` in ``workdir`` (default SQLite file there), ready to plan."""
    port = free_port()
    full_env = dict(os.environ)
    full_env.pop("GRIDPILOT_DATABASE_URL", None)
    full_env.update(
        {
            "GRIDPILOT_MAX_CELLS": str(MAX_CELLS),
            "GRIDPILOT_MAX_BODY_BYTES": str(MAX_BODY_BYTES),
        }
    )
    full_env.update(env or {})
    log = (workdir / "serve.log").open("wb")
    process = subprocess.Popen(
        [sys.executable, "-m", "gridpilot.service.cli", "serve", "--port", str(port),
         "--workers", str(workers), "--log-level", "warning"],
        cwd=workdir,
        env=full_env,
        stdout=log,
        stderr=subprocess.STDOUT,
    )  # fmt: skip
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline:
        if process.poll() is not None:
            log.close()
            out = (workdir / "serve.log").read_text()
            raise RuntimeError(f"gridpilot serve exited with {process.returncode}:\n{out}")
        try:
            if httpx.get(url + "/readyz", timeout=2).status_code == 200:
                log.close()  # the child keeps its own descriptor
                return process, url
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    process.kill()
    raise RuntimeError("gridpilot serve did not become ready")


def stop_server(process: subprocess.Popen[bytes]) -> None:
    process.terminate()
    try:
        process.wait(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


@pytest.fixture(scope="session")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """Base URL of a real ``gridpilot serve`` (two workers) on a loopback port."""
    workdir = tmp_path_factory.mktemp("served")
    process, url = start_server(workdir, workers=2)
    yield url
    stop_server(process)
    assert (workdir / "gridpilot.sqlite3").exists(), "the default SQLite file was not created"

"""Browser fixtures: Debian's Chromium driven by Playwright, against a real
``gridpilot serve`` whose database holds one benchmark sweep.

Browser downloads are impossible here, so Playwright launches the system Chromium
(``GRIDPILOT_CHROMIUM``, default ``/usr/bin/chromium``). Without it the tests skip
with the reason, unless ``GRIDPILOT_REQUIRE_BROWSER=1`` (set by ``.ci/run``) makes
that a failure. Screenshots go to ``GRIDPILOT_SCREENSHOTS`` or a pytest temp folder.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from browser_helpers import Tab

CHROMIUM = os.environ.get("GRIDPILOT_CHROMIUM", "/usr/bin/chromium")


def _unavailable(reason: str) -> None:
    if os.environ.get("GRIDPILOT_REQUIRE_BROWSER") == "1":
        pytest.fail(f"{reason} (GRIDPILOT_REQUIRE_BROWSER=1)")
    pytest.skip(reason)


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """A headless Chromium, for one test module.

    Not for the session: Playwright's sync API runs an event loop in the main thread
    (in a greenlet) while it is open, and later tests that call ``asyncio.run`` or
    parse Python would then fail.
    """
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("playwright is not installed (pip install -e '.[dev]')")
    if not Path(CHROMIUM).exists():
        _unavailable(
            f"no Chromium at {CHROMIUM} (apt-get install chromium, or GRIDPILOT_CHROMIUM)"
        )
    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=CHROMIUM)
        yield chromium
        chromium.close()


@pytest.fixture(scope="session")
def web(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """Base URL of ``gridpilot serve`` on a loopback port, a smoke sweep in its database."""
    from service_fixtures import start_server, stop_server

    workdir = tmp_path_factory.mktemp("web-served")
    env = {k: v for k, v in os.environ.items() if k != "GRIDPILOT_DATABASE_URL"}
    bench = subprocess.run(
        [sys.executable, "-m", "gridpilot.service.cli", "bench", "run", "--preset", "smoke"],
        cwd=workdir, env=env, capture_output=True, text=True,
    )  # fmt: skip
    assert bench.returncode == 0, f"gridpilot bench run failed:\n{bench.stdout}{bench.stderr}"
    process, url = start_server(workdir, workers=2)
    yield url
    stop_server(process)


@pytest.fixture(scope="session")
def shots(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Where screenshots go (printed at the end of each test that takes one)."""
    chosen = os.environ.get("GRIDPILOT_SCREENSHOTS")
    folder = Path(chosen) if chosen else tmp_path_factory.mktemp("screenshots")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


@pytest.fixture
def tab(browser: Any, web: str) -> Iterator[Tab]:
    """A fresh 1280x800 page; the test fails on any console error or outside request."""
    context = browser.new_context(viewport={"width": 1280, "height": 800})
    page = context.new_page()
    tab = Tab(page, web)
    page.on("console", lambda m: m.type == "error" and tab.errors.append(m.text))
    page.on("pageerror", lambda e: tab.errors.append(f"page error: {e}"))

    def guard(route: Any) -> None:
        # Nothing may leave the machine: record and refuse any other host.
        if route.request.url.startswith(web):
            route.continue_()
        else:
            tab.external.append(route.request.url)
            route.abort()

    page.route("**/*", guard)
    yield tab
    context.close()
    assert tab.external == [], f"the page asked for outside resources: {tab.external}"
    assert tab.errors == [], f"console errors: {tab.errors}"

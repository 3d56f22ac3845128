"""Shared fixtures. MovingAI data is read from ``GRIDPILOT_MOVINGAI_DIR`` (default
``../shared/data/movingai`` beside the repository); tests that need it skip where it
is absent, unless ``GRIDPILOT_REQUIRE_MOVINGAI=1`` (set by ``.ci/run``) makes that a
failure."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from testkit.movingai import movingai_dir, movingai_maps


@pytest.fixture(scope="session")
def movingai() -> Path:
    """The MovingAI data folder; skips (or fails in CI) when it is missing."""
    root = movingai_dir()
    if not movingai_maps():
        message = f"MovingAI sample maps not found in {root} (set GRIDPILOT_MOVINGAI_DIR)"
        if os.environ.get("GRIDPILOT_REQUIRE_MOVINGAI") == "1":
            pytest.fail(message)
        pytest.skip(message)
    return root

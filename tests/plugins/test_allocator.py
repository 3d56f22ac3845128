"""The allocator held steady: set once per process, on glibc Linux."""

from __future__ import annotations

import sys

import pytest

from gridpilot.plugins import allocator
from gridpilot.plugins.contract import Problem
from gridpilot.plugins.grid import Grid
from gridpilot.plugins.harness import measure
from gridpilot.plugins.registry import load_registry


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_measuring_holds_the_allocator_steady() -> None:
    problem = Problem(Grid.empty(8, 8), (0, 0), (7, 7))
    measure(load_registry().get("astar"), problem, repeats=1, memory=False)
    assert allocator.is_steady()
    assert allocator.hold_steady()  # a second call is a no-op that still says so

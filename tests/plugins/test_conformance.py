"""Every registered planner runs the conformance suite (planners added later included)."""

from __future__ import annotations

from gridpilot.plugins.conformance import Check, parametrize_with_checks
from gridpilot.plugins.contract import Planner
from gridpilot.plugins.registry import load_registry


@parametrize_with_checks([info.planner for info in load_registry()])
def test_conformance(planner: Planner, check: Check) -> None:
    check(planner)

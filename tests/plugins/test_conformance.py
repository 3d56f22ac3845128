"""Every registered planner runs the conformance suite (planners added later included)."""

from __future__ import annotations

from plugins.conformance import Check, parametrize_with_checks
from plugins.contract import Planner
from plugins.registry import load_registry


@parametrize_with_checks([info.planner for info in load_registry()])
def test_conformance(planner: Planner, check: Check) -> None:
    check(planner)

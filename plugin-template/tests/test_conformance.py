"""The plugin passes gridpilot's conformance suite: every check is its own test."""

from gridpilot.plugins.conformance import Check, parametrize_with_checks

from gridpilot_template.planner import WeightedAStarPlanner


@parametrize_with_checks([WeightedAStarPlanner])
def test_conformance(planner: WeightedAStarPlanner, check: Check) -> None:
    check(planner)

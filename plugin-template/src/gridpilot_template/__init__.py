"""A template gridpilot plugin: one planner, registered through an entry point."""

from gridpilot_template.planner import WeightedAStarPlanner

__all__ = ["WeightedAStarPlanner"]

"""A template gridpilot plugin: one planner, registered through an entry point.

The entry point names ``gridpilot_template.planner:WeightedAStarPlanner`` directly;
this package exports the planner and its Params model for users and type checkers.
"""

from gridpilot_template.planner import WeightedAStarParams, WeightedAStarPlanner

__all__ = ["WeightedAStarParams", "WeightedAStarPlanner"]

"""One router module per resource."""

from gridpilot.service.routes import benchmarks, calibrations, health, maps, plan, planners

__all__ = ["benchmarks", "calibrations", "health", "maps", "plan", "planners"]

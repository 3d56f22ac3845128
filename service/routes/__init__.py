"""One router module per resource."""

from service.routes import benchmarks, calibrations, health, maps, plan, planners

__all__ = ["benchmarks", "calibrations", "health", "maps", "plan", "planners"]

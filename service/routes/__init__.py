"""One router module per resource."""

from service.routes import benchmarks, health, maps, plan, planners

__all__ = ["benchmarks", "health", "maps", "plan", "planners"]

"""One router module per resource."""

from service.routes import health, maps, plan, planners

__all__ = ["health", "maps", "plan", "planners"]

"""One router module per resource."""

from gridpilot.service.routes import batch, benchmarks, calibrations, health, maps, plan, planners

__all__ = ["batch", "benchmarks", "calibrations", "health", "maps", "plan", "planners"]

"""One router module per resource."""

from gridpilot.service.routes import (
    benchmarks,
    calibrations,
    episodes,
    health,
    maps,
    plan,
    planners,
)

__all__ = ["benchmarks", "calibrations", "episodes", "health", "maps", "plan", "planners"]

"""One router module per resource."""

from gridpilot.service.routes import (
    batch,
    benchmarks,
    calibrations,
    episodes,
    health,
    maps,
    navigate,
    patches,
    plan,
    planners,
    sessions,
)

__all__ = [
    "batch",
    "benchmarks",
    "calibrations",
    "episodes",
    "health",
    "maps",
    "navigate",
    "patches",
    "plan",
    "planners",
    "sessions",
]

"""One router module per resource."""

from gridpilot.service.routes import (
    benchmarks,
    calibrations,
    health,
    maps,
    navigate,
    patches,
    plan,
    planners,
    sessions,
)

__all__ = [
    "benchmarks",
    "calibrations",
    "health",
    "maps",
    "navigate",
    "patches",
    "plan",
    "planners",
    "sessions",
]

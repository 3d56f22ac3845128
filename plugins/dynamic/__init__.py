"""Navigation in unknown and changing terrain: truth and belief, sensors, change
processes, the episode loop that any installed planner drives, and its metrics.

No HTTP and no SQL here: the CLI (``gridpilot navigate``), the service and the
benchmarks all run episodes through :func:`run_episode`.
"""

from gridpilot.plugins.dynamic.episode import (
    EpisodeMetrics,
    EpisodeResult,
    EpisodeStatus,
    MoveRecord,
    run_episode,
)
from gridpilot.plugins.dynamic.spec import (
    ChangeRate,
    EpisodeKind,
    EpisodeSpec,
    Event,
    Sensor,
    parse_events,
)
from gridpilot.plugins.dynamic.world import Belief, World

__all__ = [
    "Belief",
    "ChangeRate",
    "EpisodeKind",
    "EpisodeMetrics",
    "EpisodeResult",
    "EpisodeSpec",
    "EpisodeStatus",
    "Event",
    "MoveRecord",
    "Sensor",
    "World",
    "parse_events",
    "run_episode",
]

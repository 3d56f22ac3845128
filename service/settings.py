"""Service settings, read from ``GRIDPILOT_*`` environment variables."""

from __future__ import annotations

import os

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from gridpilot.benchmarks.db.base import default_database_url

__all__ = ["Settings"]


def _default_workers() -> int:
    return max(1, min(4, os.cpu_count() or 1))


class Settings(BaseSettings):
    """Limits and wiring of the plan service (``GRIDPILOT_`` environment prefix)."""

    model_config = SettingsConfigDict(env_prefix="GRIDPILOT_", extra="ignore", frozen=True)

    host: str = Field("127.0.0.1", description="Address to listen on.")
    port: int = Field(8000, ge=0, le=65535, description="TCP port to listen on.")
    database_url: str = Field(
        default_factory=default_database_url,
        description="SQLAlchemy URL; default: SQLite file gridpilot.sqlite3 in the working dir.",
    )
    migrate: bool = Field(
        True, description="Apply the migrations at start (else only check they are at head)."
    )
    workers: int = Field(
        default_factory=_default_workers, ge=1, le=64, description="Planning worker processes."
    )
    max_cells: int = Field(4_194_304, ge=1, description="Largest grid accepted, in cells.")
    max_body_bytes: int = Field(
        16 * 1024 * 1024, ge=1024, description="Largest request body accepted, in bytes."
    )
    default_time_limit_ms: float = Field(
        10_000.0, gt=0, description="Time limit of a plan request that names none."
    )
    max_time_limit_ms: float = Field(
        60_000.0, gt=0, description="Largest time limit a request may ask for."
    )
    kill_grace_ms: float = Field(
        2_000.0,
        ge=0,
        description="A worker still busy this long after the time limit is killed and replaced.",
    )
    queue_timeout_ms: float = Field(
        30_000.0, gt=0, description="How long a request waits for a free worker before a 503."
    )
    warm: bool = Field(True, description="Warm every planner's compiled kernels at start.")
    map_cache_size: int = Field(
        32, ge=0, description="Stored maps kept decoded in memory (ids are content hashes)."
    )
    max_sessions: int = Field(64, ge=0, description="Replanning sessions open at once.")
    session_ttl_s: float = Field(
        600.0, gt=0, description="A replanning session idle this long is closed (seconds)."
    )
    max_session_cells: int = Field(
        1_048_576, ge=1, description="Largest grid a replanning session accepts, in cells."
    )
    extra_planners: tuple[str, ...] = Field(
        (),
        description=(
            "Planner classes as 'module:Class' loaded besides the entry points "
            "(for plugin development; JSON list in the environment)."
        ),
    )

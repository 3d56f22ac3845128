"""Service settings, read from ``GRIDPILOT_*`` environment variables."""

from __future__ import annotations

import os
from pathlib import Path

from pydantic import Field, SecretStr
from pydantic_settings import BaseSettings, SettingsConfigDict

from gridpilot.benchmarks.database_url import default_database_url

__all__ = ["Settings"]


def _default_workers() -> int:
    return max(1, min(4, os.cpu_count() or 1))


def _default_threads() -> int:
    # Threaded kernels release the GIL: one thread a core keeps every core busy; more
    # would only queue on the cores and starve the event loop (/healthz) of the GIL.
    return max(2, min(16, os.cpu_count() or 1))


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
        default_factory=_default_workers,
        ge=1,
        le=64,
        description="Worker processes for planners that declare Execution.PROCESS.",
    )
    spare_workers: int = Field(
        1,
        ge=0,
        le=16,
        description=(
            "Warm worker processes kept ready beside WORKERS: one that dies or is killed "
            "is replaced by a spare at once (a new process takes seconds to start)."
        ),
    )
    plan_threads: int = Field(
        default_factory=_default_threads,
        ge=1,
        le=256,
        description="Threads for planners that declare Execution.THREAD (in-process).",
    )
    loop_plan_cells: int = Field(
        16_384,
        ge=0,
        description=(
            "A plan on a grid of at most this many cells, by a planner that declares "
            "Execution.THREAD, runs on the event loop: the hop to a thread costs more than "
            "such a search (0: always a thread)."
        ),
    )
    loop_plan_ms: float = Field(
        2.0,
        gt=0,
        description=(
            "How long a plan on the event loop may search; one that needs longer is run "
            "again on a planning thread with the rest of its time limit."
        ),
    )
    max_batch_queries: int = Field(
        10_000, ge=1, description="Most queries one POST /v1/maps/{id}/plans may hold."
    )
    paper_repeats: int = Field(
        5, ge=1, le=100, description='Timed runs of a request with "measure": "paper".'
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

    # -- sharing: keys, origins, limits, fairness, shutdown (see service/auth.py) ------
    api_keys: SecretStr = Field(
        SecretStr(""), description="API keys with scopes: 'KEY:admin,KEY2:write,KEY3:read'."
    )
    api_keys_file: Path | None = Field(None, description="A file of KEY:scope entries.")
    open_planning: bool = Field(True, description="Plan and select without a key.")
    open_reads: bool = Field(True, description="Read maps, planners, results without a key.")
    insecure: bool = Field(
        False, description="Allow a non-loopback host with no API keys (everyone may write)."
    )
    allowed_origins: tuple[str, ...] = Field(
        (),
        description=(
            "Origins (scheme://host[:port]) whose browser pages may change state; the "
            "server's own origin always may (JSON list in the environment)."
        ),
    )
    cors: bool = Field(
        False, description="Answer CORS preflights for allowed_origins (off by default)."
    )
    rate_limit_key: str = Field(
        "300/second", description="Requests per key ('N/second|minute|hour'; empty: none)."
    )
    rate_limit_address: str = Field(
        "600/second", description="Requests per client address (empty: none)."
    )
    max_plans_per_key: int = Field(
        0,
        ge=0,
        description=(
            "Concurrent plans per key or keyless address (0: all workers but one when keys "
            "are set or insecure, else all workers)."
        ),
    )
    admission_wait_ms: float = Field(
        30_000.0, ge=0, description="How long a plan waits for its key's turn before a 429."
    )
    max_maps_per_key: int = Field(1_000, ge=1, description="Stored maps per key (quota).")
    max_map_bytes_per_key: int = Field(
        256 * 1024 * 1024, ge=1, description="Packed bytes of stored maps per key (quota)."
    )
    max_reply_bytes: int = Field(
        64 * 1024 * 1024, ge=1024, description="Largest plan reply, in bytes."
    )
    max_solutions: int = Field(
        100, ge=1, description="Anytime solutions a reply lists (the last ones are kept)."
    )
    shutdown_grace_s: float = Field(
        30.0, ge=0, description="On SIGTERM, how long running requests may take to finish."
    )

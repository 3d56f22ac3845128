"""Run a sweep into a database URL the way the CLI does: migrate, run, dispose."""

from __future__ import annotations

from typing import Any

from gridpilot.benchmarks.db import make_engine
from gridpilot.benchmarks.db.migrate import upgrade
from gridpilot.benchmarks.executors import Executor
from gridpilot.benchmarks.runner import SweepRequest, SweepSummary, run_sweep


def sweep_into(url: str, executor: Executor, **request: Any) -> SweepSummary:
    """``run_sweep(SweepRequest(**request))`` on a migrated engine for ``url``."""
    engine = make_engine(url)
    try:
        upgrade(engine)
        return run_sweep(SweepRequest(**request), engine=engine, executor=executor)
    finally:
        engine.dispose()

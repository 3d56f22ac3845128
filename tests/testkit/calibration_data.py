"""Benchmark databases with synthetic sweeps whose best planner is known.

Instances are real (random grids from the generator, stored with their grids);
the result rows are written directly so that a test can say which planner is
fastest in which sweep without timing anything.
"""

from __future__ import annotations

from collections.abc import Mapping

from sqlalchemy.orm import Session

from gridpilot.benchmarks.db.results import SweepRecord, insert_result, put_instance
from gridpilot.benchmarks.generators import Instance, random_instance


def instances(count: int = 8) -> list[Instance]:
    out = []
    for i in range(count):
        size = 16 + 4 * (i % 4)
        inst = random_instance(size, 0.15, size / 2, seed=100 + i, group=f"family-{i % 4}")
        assert isinstance(inst, Instance)
        out.append(inst)
    return out


def add_sweep(
    session: Session,
    *,
    times: Mapping[str, float],
    versions: Mapping[str, str] | None = None,
    count: int = 8,
) -> int:
    """A finished sweep: every planner in ``times`` on every instance, all ``found``,
    equal path cost and memory, solving time ``times[planner]`` (plus the instance
    index, so rows differ)."""
    sweep = SweepRecord(
        preset="synthetic",
        config={"planners": sorted(times)},
        config_hash="synthetic",
        provenance={},
        status="finished",
        planned=count * len(times),
    )
    session.add(sweep)
    session.flush()
    for i, inst in enumerate(instances(count)):
        instance_id = put_instance(session, instance=inst)
        for planner, t in times.items():
            insert_result(
                session,
                values={
                    "sweep_id": sweep.id,
                    "instance_id": instance_id,
                    "setting": "synthetic",
                    "planner": planner,
                    "planner_version": (versions or {}).get(planner, "?"),
                    "params": {},
                    "params_hash": "p",
                    "heuristic": "euclidean",
                    "status": "found",
                    "repeats": 1,
                    "solving_time_ms": t + 0.01 * i,
                    "memory_kb": 10.0,
                    "path_cost": 10.0,
                },
            )
    session.flush()
    return sweep.id

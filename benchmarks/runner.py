"""The sweep runner: preset -> instances -> tasks -> executor -> one writer -> database.

Crash safety comes from three things: every result row is keyed by
``(sweep, instance, planner, params_hash)`` (a unique constraint); the runner process
is the only writer and commits each result in its own transaction as it arrives;
and resuming recomputes the preset's task list (instances are deterministic by
seed) and skips every key already stored. A sweep killed with SIGKILL loses at most
the runs in flight, which the resume redoes.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib import metadata
from typing import Any, TextIO

from sqlalchemy import select
from sqlalchemy.engine import Engine
from sqlalchemy.orm import Session

from gridpilot.benchmarks.db.base import make_engine, make_session_factory
from gridpilot.benchmarks.db.migrate import upgrade
from gridpilot.benchmarks.db.results import (
    RESULT_METRICS,
    SweepRecord,
    done_keys,
    insert_result,
    put_instance,
)
from gridpilot.benchmarks.errors import SweepNotFoundError
from gridpilot.benchmarks.executors import DaskExecutor, Executor, LocalExecutor, Outcome, Task
from gridpilot.benchmarks.generators import GenerationFailure, Instance
from gridpilot.benchmarks.presets import PAPER_PRESETS, Preset, get_preset
from gridpilot.plugins.errors import UnknownPlannerError
from gridpilot.plugins.registry import Registry, default_registry

__all__ = [
    "SweepSummary",
    "make_executor",
    "provenance",
    "resolve_params",
    "run_preset",
    "run_sweep",
]

log = logging.getLogger(__name__)

#: Alternative field names by meaning, so a preset's "lookahead 250" reaches whatever
#: the installed planner calls it.
_ALIASES: dict[str, tuple[str, ...]] = {
    "lookahead": (
        "lookahead",
        "lookahead_expansions",
        "expansions_per_lookahead",
        "expansions_per_step",
    ),
    "weight": ("weight", "initial_weight", "epsilon", "initial_epsilon", "w", "epsilon_start"),
}


@dataclass
class SweepSummary:
    """What one ``run_sweep`` did."""

    sweep_id: int
    preset: str
    planned: int
    already_done: int
    written: int = 0
    statuses: dict[str, int] = field(default_factory=dict)
    failures: list[dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0


def _hash(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()


def resolve_params(
    registry: Registry, planner: str, wanted: dict[str, Any]
) -> tuple[dict[str, Any], list[str]]:
    """The planner's full parameter dict with the preset's wishes applied by meaning.

    Returns the parameters (validated, defaults filled in) and notes about wishes
    that matched no field (so provenance says when a paper setting could not apply).
    """
    p = registry.get(planner)
    fields = set(p.Params.model_fields)
    raw: dict[str, Any] = {}
    notes = []
    for meaning, value in wanted.items():
        for name in _ALIASES.get(meaning, (meaning,)):
            if name in fields:
                raw[name] = value
                break
        else:
            notes.append(
                f"{planner}: no parameter for {meaning}={value!r} (fields: {sorted(fields)})"
            )
    return p.parse_params(raw).model_dump(mode="json"), notes


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "?"


def provenance(registry: Registry, planners: Sequence[str]) -> dict[str, Any]:
    """Versions and machine facts a sweep is recorded with."""
    import numba
    import numpy

    return {
        "gridpilot_version": _version("gridpilot"),
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "numba": numba.__version__,
        "platform": platform.platform(),
        "cpu_model": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "planners": {
            n: {
                "version": registry.planners[n].planner.version,
                "distribution": registry.planners[n].distribution,
                "distribution_version": registry.planners[n].distribution_version,
            }
            for n in planners
        },
    }


def make_executor(
    kind: str, *, workers: int | None = None, scheduler: str | None = None
) -> Executor:
    """``local`` or ``dask``."""
    if kind == "local":
        return LocalExecutor(workers)
    if kind == "dask":
        return DaskExecutor(scheduler, workers)
    raise ValueError(f"unknown executor {kind!r}; choose local or dask")


def _sweep_config(
    preset: Preset,
    registry: Registry,
    planners: Sequence[str] | None,
    instances: int | None,
    repeats: int | None,
) -> tuple[dict[str, Any], list[str]]:
    if planners:
        missing = [p for p in planners if p not in registry.planners]
        if missing:
            raise UnknownPlannerError(missing[0], registry.names())
        chosen = list(planners)
    else:
        chosen = [p for p in (*preset.planners, *preset.references) if p in registry.planners]
    notes = [
        f"{p}: not installed, skipped" for p in preset.planners if p not in chosen and not planners
    ]
    params: dict[str, dict[str, Any]] = {}
    for name in chosen:
        params[name], more = resolve_params(
            registry, name, dict(preset.planner_settings.get(name, {}))
        )
        notes.extend(more)
    config = {
        "preset": preset.name,
        "planners": chosen,
        "params": params,
        "instances_per_setting": preset.instances_per_setting if instances is None else instances,
        "repeats": preset.repeats if repeats is None else repeats,
        "heuristic": str(preset.heuristic),
        "time_limit_ms": preset.time_limit_ms,
        "varied": preset.varied,
        # x-axis value of each setting, so reports need not consult the (changeable) preset
        "settings": {s.label: s.value for s in preset.settings},
    }
    return config, notes


def _tasks(instances: list[tuple[str, Instance]], config: dict[str, Any]) -> list[Task]:
    out = []
    for setting, inst in instances:
        bits = inst.grid.to_bits()
        for planner in config["planners"]:
            params = config["params"][planner]
            out.append(
                Task(
                    instance_id=inst.key,
                    setting=setting,
                    planner=planner,
                    params=params,
                    params_hash=_hash({"params": params, "heuristic": config["heuristic"]}),
                    width=inst.grid.width,
                    height=inst.grid.height,
                    bits=bits,
                    start=inst.start,
                    goal=inst.goal,
                    movement=str(inst.movement),
                    heuristic=config["heuristic"],
                    repeats=config["repeats"],
                    time_limit_ms=config["time_limit_ms"],
                    optimal_cost=inst.optimal_cost,
                )
            )
    return out


class _Progress:
    """tqdm on a terminal, a plain line every few seconds otherwise."""

    def __init__(self, total: int, initial: int, label: str, stream: TextIO) -> None:
        self.total, self.done, self.label, self.stream = total, initial, label, stream
        self.initial = initial
        self.t0 = time.monotonic()
        self.last = 0.0
        self.bar: Any = None
        if stream.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=initial, desc=label, unit="run", file=stream)

    def update(self, status: str) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(status, refresh=False)
            return
        now = time.monotonic()
        if now - self.last >= 5.0 or self.done == self.total:
            self.last = now
            elapsed = now - self.t0
            new = self.done - self.initial
            left = self.total - self.done
            eta = f", ETA {elapsed / new * left:.0f} s" if new and left else ""
            print(
                f"[{self.label}] {self.done}/{self.total} runs ({elapsed:.0f} s{eta})",
                file=self.stream,
                flush=True,
            )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_sweep(
    preset_name: str | None = None,
    *,
    db_url: str | None = None,
    engine: Engine | None = None,
    planners: Sequence[str] | None = None,
    instances: int | None = None,
    repeats: int | None = None,
    executor: Executor | None = None,
    resume: int | None = None,
    new: bool = False,
    registry: Registry | None = None,
    stream: TextIO = sys.stderr,
    on_written: Callable[[int], None] | None = None,
) -> SweepSummary:
    """Run (or resume) one sweep of a preset and return what it did.

    Without ``resume``, an unfinished sweep with the same configuration is resumed
    (``new=True`` starts a fresh one instead); ``resume`` names the sweep to continue,
    whose stored configuration wins over the other arguments.
    """
    registry = registry or default_registry()
    own_engine = engine is None
    engine = engine or make_engine(db_url)
    upgrade(engine)
    factory = make_session_factory(engine)
    executor = executor or LocalExecutor()
    t0 = time.monotonic()
    try:
        with factory.begin() as session:
            sweep = _open_sweep(
                session, preset_name, registry, planners, instances, repeats, resume, new
            )
            sweep_id, config = sweep.id, dict(sweep.config)
        preset = get_preset(config["preset"])
        made: list[tuple[str, Instance]] = []
        failures: list[dict[str, Any]] = []
        for setting, inst in preset.instances(config["instances_per_setting"]):
            if isinstance(inst, GenerationFailure):
                failures.append(
                    {
                        "setting": setting.label,
                        "generator": inst.generator,
                        "params": inst.params,
                        "seed": inst.seed,
                        "reason": inst.reason,
                    }
                )
                log.warning("instance not made: %s (%s)", inst.reason, setting.label)
                continue
            made.append((setting.label, inst))
        with factory.begin() as session:
            for _, inst in made:
                put_instance(session, instance=inst)
            record = session.get(SweepRecord, sweep_id)
            assert record is not None
            tasks = _tasks(made, config)
            prov = dict(record.provenance)
            prov["generation_failures"] = failures
            prov.setdefault("resumes", [])
            record.planned = len(tasks)
            done = done_keys(session, sweep_id=sweep_id)
            if done:
                prov["resumes"] = [*prov["resumes"], datetime.now(UTC).isoformat()]
            prov["executor"] = executor.describe()
            record.provenance = prov
            record.status = "running"
        todo = [t for t in tasks if t.key not in done]
        summary = SweepSummary(
            sweep_id, preset.name, len(tasks), len(tasks) - len(todo), failures=failures
        )
        progress = _Progress(
            len(tasks), summary.already_done, f"sweep {sweep_id} {preset.name}", stream
        )

        def write(task: Task, outcome: Outcome) -> None:
            values = _row(sweep_id, task, outcome)
            with factory.begin() as s:
                written = insert_result(s, values=values)
            summary.written += int(written)
            summary.statuses[values["status"]] = summary.statuses.get(values["status"], 0) + 1
            progress.update(values["status"])
            if on_written is not None:
                on_written(summary.written)

        try:
            executor.run(todo, write)
        finally:
            progress.close()
        with factory.begin() as session:
            record = session.get(SweepRecord, sweep_id)
            assert record is not None
            complete = len(done_keys(session, sweep_id=sweep_id)) >= len(tasks)
            record.status = "finished" if complete else "incomplete"
            record.finished_at = datetime.now(UTC)
            prov = dict(record.provenance)
            prov["finished_at"] = record.finished_at.isoformat()
            record.provenance = prov
        summary.seconds = time.monotonic() - t0
        return summary
    finally:
        if own_engine:
            engine.dispose()


def _open_sweep(
    session: Session,
    preset_name: str | None,
    registry: Registry,
    planners: Sequence[str] | None,
    instances: int | None,
    repeats: int | None,
    resume: int | None,
    new: bool,
) -> SweepRecord:
    if resume is not None:
        found = session.get(SweepRecord, resume)
        if found is None:
            raise SweepNotFoundError(resume)
        return found
    if preset_name is None:
        raise ValueError("name a preset or a sweep to resume")
    preset = get_preset(preset_name)
    config, notes = _sweep_config(preset, registry, planners, instances, repeats)
    config_hash = _hash(config)
    if not new:
        stmt = (
            select(SweepRecord)
            .where(SweepRecord.config_hash == config_hash, SweepRecord.status != "finished")
            .order_by(SweepRecord.id.desc())
        )
        existing = session.scalars(stmt).first()
        if existing is not None:
            log.info("resuming unfinished sweep %s with the same configuration", existing.id)
            return existing
    prov = provenance(registry, config["planners"])
    prov.update(
        {
            "started_at": datetime.now(UTC).isoformat(),
            "preset": preset.describe(),
            "notes": notes,
        }
    )
    record = SweepRecord(
        preset=preset.name,
        config=config,
        config_hash=config_hash,
        provenance=prov,
        status="running",
    )
    session.add(record)
    session.flush()
    return record


def _row(sweep_id: int, task: Task, outcome: Outcome) -> dict[str, Any]:
    keep = ("status", "error", "repeats", *RESULT_METRICS, "solutions", "extras", "wall_time_s")
    row = {k: outcome.get(k) for k in keep}
    row.update(
        sweep_id=sweep_id,
        instance_id=task.instance_id,
        setting=task.setting,
        planner=task.planner,
        planner_version=str(outcome.get("planner_version", "?")),
        params=task.params,
        params_hash=task.params_hash,
        heuristic=task.heuristic,
        optimal_cost=task.optimal_cost,
    )
    return row


def run_preset(name: str, *, stream: TextIO = sys.stderr, **kwargs: Any) -> list[SweepSummary]:
    """Run a preset, or every paper preset for ``name == "paper"`` (one sweep each)."""
    names = (
        PAPER_PRESETS
        if name == "paper"
        else tuple(n.strip() for n in name.split(",") if n.strip())
    )
    return [run_sweep(n, stream=stream, **kwargs) for n in names]
